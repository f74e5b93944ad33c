#include "dashboard/bus_feed.hpp"

#include <vector>

#include <zmq.hpp>

#include "bus/curve.hpp"
#include "bus/protocol.hpp"
#include "bus/socket.hpp"
#include "dashboard/results_folder.hpp"
#include "util/errors.hpp"

namespace demlab::dash {

BusFeed::BusFeed(FeedOptions opt, LiveRun& run) : opt_(std::move(opt)), run_(run) {
  bus::check_endpoint(opt_.data, "demlab dashboard --connect-data");
  if (!opt_.chains.empty()) bus::check_endpoint(opt_.chains, "demlab dashboard --connect-chains");
  if (!opt_.curve_keys.empty() && opt_.curve_server_key.empty())
    throw InputError("demlab dashboard: --curve-keys needs --curve-server-key");
  if (!opt_.curve_keys.empty()) {
    bus::read_keypair(opt_.curve_keys);  // a bad key file is an error now, not a silent thread
    bus::resolve_server_key(opt_.curve_server_key);
  }
  seed_from_results();
  thread_ = std::thread([this] { loop(); });
}

BusFeed::~BusFeed() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void BusFeed::seed_from_results() {
  if (opt_.results_dir.empty()) return;
  std::lock_guard<std::mutex> lock(run_.mu);
  for (const StepPoint& p : read_load_steps(opt_.results_dir)) run_.history.seed_step(p);
  run_.history.observe_verdict(read_verdict(opt_.results_dir));
}

void BusFeed::tick() {
  std::lock_guard<std::mutex> lock(run_.mu);
  if (!opt_.results_dir.empty()) run_.send_locked(run_.history.observe_verdict(read_verdict(opt_.results_dir)));
  run_.send_locked(run_.history.status_update(wall_ms()));
}

void BusFeed::handle(const std::string& topic, const void* data, std::size_t size, bool from_analyzer) {
  bus::pb::Envelope e;
  if (!bus::decode(data, size, e).ok) {
    ++rejected_;
    return;
  }
  ++received_;
  const std::int64_t now = wall_ms();
  std::lock_guard<std::mutex> lock(run_.mu);
  RunHistory& h = run_.history;
  if (e.has_progress()) run_.send_locked(h.observe_progress(e, now));
  else if (e.has_heartbeat()) run_.send_locked(h.observe_heartbeat(e, from_analyzer, now));
  else if (e.has_event()) run_.send_locked(h.observe_event(e, now));
  else if (e.has_particles()) run_.send_locked(h.observe_frame(e, now));
  else if (e.has_chains()) run_.send_locked(h.observe_chains(e, now));
  (void)topic;
}

void BusFeed::loop() {
  zmq::context_t ctx(1);
  zmq::socket_t sub(ctx, zmq::socket_type::sub), csub(ctx, zmq::socket_type::sub);
  bus::SocketOptions so;
  so.rcvhwm = opt_.rcvhwm;
  so.linger_ms = 0;
  bus::configure(sub, so);
  bus::configure(csub, so);
  if (!opt_.curve_keys.empty()) {
    const bus::KeyPair k = bus::read_keypair(opt_.curve_keys);
    const std::string server = bus::resolve_server_key(opt_.curve_server_key);
    bus::make_curve_client(sub, k, server);
    bus::make_curve_client(csub, k, server);
  }
  for (const char* t : {"progress", "heartbeat", "event", "snapshot"}) sub.set(zmq::sockopt::subscribe, t);
  sub.connect(opt_.data);
  if (!opt_.chains.empty()) {
    for (const char* t : {"chains", "heartbeat"}) csub.set(zmq::sockopt::subscribe, t);
    csub.connect(opt_.chains);
  }
  std::int64_t last_tick = 0;
  std::vector<zmq::message_t> parts;
  while (!stop_) {
    const auto ready = bus::poll_in({&sub, &csub}, std::chrono::milliseconds(200));
    for (int s = 0; s < 2; ++s) {
      if (!ready[s]) continue;
      zmq::socket_t& sock = s == 0 ? sub : csub;
      // drain what is queued, then look at the clock again
      for (int n = 0; n < 256 && bus::recv_frames(sock, parts, true); ++n) {
        if (parts.size() < 2) {
          ++rejected_;
          continue;
        }
        // a snapshot is [topic, ParticleFrame, ContactChunk...]: the frame is all the page draws
        handle(parts[0].to_string(), parts[1].data(), parts[1].size(), s == 1);
      }
    }
    const std::int64_t now = bus::now_ms();
    if (now - last_tick >= 1000) {
      last_tick = now;
      tick();
    }
  }
}

}  // namespace demlab::dash
