#include "dashboard/http_server.hpp"

#include <algorithm>
#include <memory>
#include <vector>

#include "dashboard/web_assets.hpp"
#include "util/json.hpp"

namespace demlab::dash {

namespace {

void json_error(httplib::Response& res, int status, const std::string& text) {
  JsonWriter w;
  w.pretty(false);  // one line: an SSE data field ends at a newline
  w.begin_object().field("error", text).field("status", status).end_object();
  res.status = status;
  res.set_content(w.str() + "\n", "application/json");
}

// The host part of a Host header: "127.0.0.1:8765" -> "127.0.0.1", "[::1]:8765" -> "::1".
std::string host_of(const std::string& h) {
  if (!h.empty() && h[0] == '[') {
    const auto e = h.find(']');
    return e == std::string::npos ? h : h.substr(1, e - 1);
  }
  return h.substr(0, h.find(':'));
}

// Query parameters an endpoint accepts; anything else is a 400 naming it (a typo such as ?tokn= must
// not read as "no token").
bool params_ok(const httplib::Request& req, httplib::Response& res, const std::vector<std::string>& allowed) {
  for (const auto& [k, v] : req.params) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || k == a;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      json_error(res, 400, req.path + ": unknown query parameter '" + k + "'; allowed: " + (list.empty() ? "none" : list));
      return false;
    }
  }
  return true;
}

void serve_stream(LiveRun& run, const HttpOptions& opt, httplib::Response& res) {
  const long id = run.fanout.subscribe();
  if (id < 0) {
    json_error(res, 503, "/api/events: too many browsers connected; close one and reload");
    return;
  }
  res.set_header("Cache-Control", "no-store");
  res.set_header("X-Accel-Buffering", "no");
  auto started = std::make_shared<bool>(false);
  auto idle_ms = std::make_shared<int>(0);
  res.set_chunked_content_provider(
      "text/event-stream",
      [&run, &opt, id, started, idle_ms](std::size_t, httplib::DataSink& sink) {
        if (!*started) {
          // reconnect after 1 s when the dashboard goes away; the page reloads the state on reopen
          const std::string hello = "retry: 1000\n: demlab dashboard stream\n\n";
          *started = true;
          return sink.write(hello.data(), hello.size());
        }
        std::vector<StreamMessage> msgs;
        if (!run.fanout.next(id, msgs, std::chrono::milliseconds(500))) {
          sink.done();
          return false;
        }
        std::string out;
        for (const auto& m : msgs) {
          std::string one = m.json;
          std::replace(one.begin(), one.end(), '\n', ' ');  // a newline would end the SSE data field
          out += "id: " + std::to_string(m.seq) + "\ndata: " + one + "\n\n";
        }
        if (out.empty()) {
          *idle_ms += 500;
          if (*idle_ms < opt.keepalive_ms) return true;
          out = ": keepalive\n\n";  // a write is how a browser that went away is noticed
        }
        *idle_ms = 0;
        return sink.write(out.data(), out.size());
      },
      [&run, id](bool) { run.fanout.unsubscribe(id); });
}

}  // namespace

void install_routes(httplib::Server& server, LiveRun& run, const AccessPolicy& access, const HttpOptions& opt) {
  server.new_task_queue = [n = opt.threads] { return new httplib::ThreadPool(static_cast<std::size_t>(n)); };
  // SO_REUSEADDR only: a restarted dashboard takes its port back at once, but (unlike httplib's default,
  // which adds SO_REUSEPORT) a second dashboard on a port in use fails instead of sharing it
  server.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, reinterpret_cast<void*>(&yes), sizeof yes);
  });
  server.set_payload_max_length(64 * 1024);
  server.set_read_timeout(10, 0);
  server.set_keep_alive_timeout(5);
  server.set_pre_routing_handler([&access, opt](const httplib::Request& req, httplib::Response& res) {
    using R = httplib::Server::HandlerResponse;
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Content-Security-Policy", "default-src 'self'; img-src 'self' data:");
    res.set_header("Referrer-Policy", "no-referrer");
    if (req.method != "GET" && req.method != "HEAD") {
      res.set_header("Allow", "GET, HEAD");
      json_error(res, 405, req.method + " " + req.path + ": the dashboard is read-only; use GET");
      return R::Handled;
    }
    if (opt.loopback) {
      const std::string host = host_of(req.get_header_value("Host"));
      if (!host.empty() && host != "127.0.0.1" && host != "localhost" && host != "::1") {
        json_error(res, 421, "Host '" + host + "' is not this dashboard; open it as http://127.0.0.1:PORT/ (or localhost through an ssh tunnel)");
        return R::Handled;
      }
    }
    if (req.path.rfind("/api/", 0) == 0) {
      const int code = access.check(req.get_header_value("Authorization"), req.get_param_value("token"));
      if (code == 401) {
        res.set_header("WWW-Authenticate", "Bearer realm=\"demlab dashboard\"");
        json_error(res, 401, req.path + ": this dashboard needs its token (printed when it started): ?token=TOKEN or Authorization: Bearer TOKEN");
        return R::Handled;
      }
      if (code == 403) {
        json_error(res, 403, req.path + ": wrong token");
        return R::Handled;
      }
    }
    return R::Unhandled;
  });
  server.Get("/api/state", [&run](const httplib::Request& req, httplib::Response& res) {
    if (!params_ok(req, res, {"token"})) return;
    res.set_header("Cache-Control", "no-store");
    res.set_content(run.state_json(), "application/json");
  });
  server.Get("/api/events", [&run, &opt](const httplib::Request& req, httplib::Response& res) {
    if (!params_ok(req, res, {"token"})) return;
    serve_stream(run, opt, res);
  });
  server.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& res) { res.status = 204; });
  server.Get(R"(/[A-Za-z0-9_.\-]*)", [](const httplib::Request& req, httplib::Response& res) {
    const WebAsset* a = find_asset(req.path);
    if (!a) {
      json_error(res, 404, req.path + ": no such page; the dashboard serves /, /api/state and /api/events");
      return;
    }
    if (!params_ok(req, res, {"token"})) return;
    res.set_header("Cache-Control", "no-cache");
    res.set_content(std::string(a->body), std::string(a->content_type));
  });
  // anything the routes above do not match (and httplib's own 400s) keeps a body naming the path
  server.set_error_handler([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    const int st = res.status;
    json_error(res, st, req.path + ": " + (st == 404 ? "no such page; the dashboard serves /, /api/state and /api/events"
                                           : st == 414 ? "request line too long"
                                           : st == 413 ? "request too large (the dashboard takes no bodies)"
                                                       : "malformed request (HTTP status " + std::to_string(st) + ")"));
  });
}

}  // namespace demlab::dash
