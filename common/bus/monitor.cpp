#include "bus/monitor.hpp"

#include <cstdio>
#include <string>

#include <unistd.h>

#include "bus/curve.hpp"
#include "bus/protocol.hpp"
#include "bus/socket.hpp"
#include "util/errors.hpp"

namespace demlab::bus {


int run_monitor(const MonitorOptions& o) {
  const std::string ep = o.ep;
  const std::string chains = o.chains;
  const long count = o.count;
  const long timeout_s = o.timeout_s;
  const std::string curve_keys = o.curve_keys;
  const std::string curve_server = o.curve_server;
  bus::check_endpoint(ep, "demlab monitor ENDPOINT");
  if (!chains.empty()) bus::check_endpoint(chains, "demlab monitor --chains");
  zmq::context_t ctx(1);
  zmq::socket_t sub(ctx, zmq::socket_type::sub), csub(ctx, zmq::socket_type::sub);
  bus::SocketOptions so;
  so.rcvhwm = 64;
  bus::configure(sub, so);
  bus::configure(csub, so);
  if (!curve_keys.empty()) {
    if (curve_server.empty()) throw InputError("demlab monitor: --curve-keys needs --curve-server-key");
    const bus::KeyPair k = bus::read_keypair(curve_keys);
    const std::string server = bus::resolve_server_key(curve_server);
    bus::make_curve_client(sub, k, server);
    bus::make_curve_client(csub, k, server);
  }
  for (const char* t : {"progress", "heartbeat", "event"}) sub.set(zmq::sockopt::subscribe, t);
  sub.connect(ep);
  if (!chains.empty()) {
    csub.set(zmq::sockopt::subscribe, "chains");
    csub.connect(chains);
  }
  const bool tty = isatty(1);
  bus::GapCounter gaps;
  long progress = 0, rejected = 0;
  std::string run_id;
  const std::int64_t t0 = bus::now_ms();
  std::int64_t last_seen = 0;
  for (;;) {
    if (timeout_s > 0 && bus::now_ms() - t0 > 1000 * timeout_s) {
      std::printf("%sdemlab monitor: %ld progress messages, %llu missed, %ld rejected in %ld s\n", tty ? "\n" : "", progress,
                  static_cast<unsigned long long>(gaps.missed()), rejected, timeout_s);
      return progress > 0 ? 0 : 3;
    }
    const auto ready = bus::poll_in({&sub, &csub}, std::chrono::milliseconds(250));
    if (last_seen > 0 && bus::now_ms() - last_seen > 5000) {
      std::printf("%sdemlab monitor: nothing from %s for %lld s (solver gone or idle)\n", tty ? "\n" : "", ep.c_str(),
                  static_cast<long long>((bus::now_ms() - last_seen) / 1000));
      last_seen = bus::now_ms();
    }
    std::vector<zmq::message_t> parts;
    if (ready[1] && bus::recv_frames(csub, parts, true) && parts.size() == 2) {
      bus::pb::Envelope e;
      if (bus::decode(parts[1].data(), parts[1].size(), e).ok && e.has_chains()) {
        const auto& c = e.chains();
        std::printf("%schains at load step %d (%.3f kPa): %d chains, mean length %.2f, bulb depth %.1f mm, %.0f %% of the load, analysed in %.1f ms\n",
                    tty ? "\n" : "", c.load_index(), c.load_kpa(), c.chains(), c.mean_length(), 1e3 * c.bulb_depth_m(),
                    100 * c.load_share(), c.analysis_ms());
      }
    }
    if (!ready[0]) continue;
    while (bus::recv_frames(sub, parts, true)) {
      if (parts.size() < 2) {
        ++rejected;
        continue;
      }
      bus::pb::Envelope e;
      if (!bus::decode(parts[1].data(), parts[1].size(), e).ok) {
        ++rejected;
        continue;
      }
      last_seen = bus::now_ms();
      if (e.run_id() != run_id) {
        run_id = e.run_id();
        std::printf("%sdemlab monitor: run %s at step %llu\n", tty ? "\n" : "", run_id.c_str(), static_cast<unsigned long long>(e.step()));
      }
      gaps.observe(e);
      if (e.has_event()) std::printf("%s[%s] %s\n", tty ? "\n" : "", e.event().level().c_str(), e.event().text().c_str());
      if (!e.has_progress()) continue;
      ++progress;
      const auto& p = e.progress();
      char line[256];
      std::snprintf(line, sizeof line, "%-9s step %9llu  t %.4f s  load %2d %8.3f kPa  drop %6.3f mm  KE %.2e J  UFR %.3f  contacts %6d  %.2e steps/s  missed %llu",
                    p.phase().c_str(), static_cast<unsigned long long>(e.step()), e.sim_time(), p.load_index(), p.load_kpa(),
                    1e3 * p.settlement_m(), p.kinetic_energy_j(), p.unbalanced_ratio(), p.contacts(), p.steps_per_s(),
                    static_cast<unsigned long long>(gaps.missed()));
      if (tty)
        std::printf("\r%-170s", line);
      else
        std::printf("%s\n", line);
      std::fflush(stdout);
      if (count > 0 && progress >= count) {
        if (tty) std::printf("\n");
        return 0;
      }
    }
  }
}

}  // namespace demlab::bus
