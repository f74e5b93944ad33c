// The page's static files (dashboard/web/), compiled into the program by embed_assets.cmake, so the
// dashboard needs no install step and no network: one binary serves everything the browser loads.
#pragma once

#include <string_view>

namespace demlab::dash {

struct WebAsset {
  std::string_view path;          // URL path, "/app.js"
  std::string_view content_type;  // "text/javascript; charset=utf-8"
  std::string_view body;
};

// The asset served at `path` ("/" is index.html), or nullptr.
const WebAsset* find_asset(std::string_view path);

}  // namespace demlab::dash
