// The dashboard's HTTP side (cpp-httplib): the page, the state, the stream.
//   GET /, /index.html, /app.js, /style.css   the page (no data in it; served without the token)
//   GET /api/state                             the run so far (RunHistory::state_json), JSON
//   GET /api/events                            Server-Sent Events: one "message" per update, "id:" = seq
// /api/ requests pass the AccessPolicy (401 without a token, 403 with a wrong one). Anything else is a
// 4xx naming the path or parameter at fault: 404 unknown path, 405 a method other than GET/HEAD,
// 400 an unknown query parameter, 421 a Host header naming another host on a loopback bind (a web
// page from elsewhere reaching 127.0.0.1 through DNS rebinding), 503 when the browsers' limit is
// reached. Requests carry no body; httplib itself answers 400/413/414 to broken or oversized ones.
#pragma once

#include <string>

#include <httplib.h>

#include "dashboard/access.hpp"
#include "dashboard/live_run.hpp"

namespace demlab::dash {

struct HttpOptions {
  bool loopback = true;        // bound to 127.0.0.1/::1/localhost: check the Host header
  int threads = 48;            // httplib workers: one per open stream plus the short requests
  int keepalive_ms = 5000;     // a stream writes a comment this often when idle (detects gone browsers)
};

// Installs the routes on `server`. `run` and `access` must outlive it.
void install_routes(httplib::Server& server, LiveRun& run, const AccessPolicy& access, const HttpOptions& opt);

}  // namespace demlab::dash
