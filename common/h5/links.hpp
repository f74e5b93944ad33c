// Internal to demlab_h5 (includes hdf5.h): what the results file's writer and the reader share.
#pragma once

#include <sstream>
#include <string>

#include <hdf5.h>

namespace demlab::h5::detail {

// Whether every component of a path like "/a/b/c" exists (H5Lexists fails on a missing intermediate).
inline bool link_exists(hid_t file, const std::string& name) {
  std::string cur;
  std::stringstream ss(name);
  for (std::string part; std::getline(ss, part, '/');) {
    if (part.empty()) continue;
    cur += "/" + part;
    if (H5Lexists(file, cur.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

}  // namespace demlab::h5::detail
