#include "service/analyzer_service.hpp"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "bus/curve.hpp"
#include "bus/protocol.hpp"
#include "bus/socket.hpp"
#include "core/chains.hpp"
#include "util/errors.hpp"

namespace demlab::ana {

namespace {

namespace pb = bus::pb;

Frame to_frame(const pb::ParticleFrame& p, const std::vector<pb::ContactChunk>& chunks, std::string& error) {
  Frame f;
  f.n = p.n();
  f.id.assign(p.id().begin(), p.id().end());
  f.radius.assign(p.radius().begin(), p.radius().end());
  f.position.assign(p.position().begin(), p.position().end());
  f.foundation_z = p.foundation_z_m();
  f.foundation_x_center = p.foundation_x_center_m();
  for (const auto& c : chunks) {
    for (int k = 0; k < c.i_size(); ++k) {
      if (c.i(k) >= f.n || c.j(k) >= f.n) {
        error = "contacts: index " + std::to_string(std::max(c.i(k), c.j(k))) + " is not below n = " + std::to_string(f.n);
        return f;
      }
    }
    f.ci.insert(f.ci.end(), c.i().begin(), c.i().end());
    f.cj.insert(f.cj.end(), c.j().begin(), c.j().end());
    f.force.insert(f.force.end(), c.force().begin(), c.force().end());
    f.point.insert(f.point.end(), c.point().begin(), c.point().end());
    f.normal_force.insert(f.normal_force.end(), c.normal_force().begin(), c.normal_force().end());
  }
  return f;
}

}  // namespace

int run_analyzer(const AnalyzerOptions& opt) {
  bus::set_log_name("analyzer");
  bus::check_endpoint(opt.connect_data, "--connect-data");
  bus::check_endpoint(opt.bind, "--bind");
  zmq::context_t ctx(1);
  std::unique_ptr<bus::ZapHandler> zap;
  zmq::socket_t sub(ctx, zmq::socket_type::sub), pub(ctx, zmq::socket_type::pub);
  if (!opt.curve_keys.empty()) {
    if (opt.curve_allow.empty() || opt.curve_server_key.empty())
      throw InputError("analyzer: --curve-keys needs --curve-allow and --curve-server-key");
    const bus::KeyPair k = bus::read_keypair(opt.curve_keys);
    zap = std::make_unique<bus::ZapHandler>(ctx, bus::read_allow_list(opt.curve_allow));
    bus::make_curve_server(pub, k);
    bus::make_curve_client(sub, k, bus::resolve_server_key(opt.curve_server_key));
  }
  bus::SocketOptions so;
  so.rcvhwm = 4;  // keep at most a few snapshots queued: a slow analyzer skips, it does not hoard memory
  bus::configure(sub, so);
  bus::configure(pub);
  sub.set(zmq::sockopt::subscribe, "snapshot");
  sub.set(zmq::sockopt::subscribe, "heartbeat");
  sub.connect(opt.connect_data);
  try {
    pub.bind(opt.bind);
  } catch (const zmq::error_t& e) {
    throw InputError("analyzer: cannot bind " + opt.bind + ": " + e.what());
  }
  const std::string ep = bus::last_endpoint(pub);
  if (!opt.endpoints_file.empty()) {
    const std::string tmp = opt.endpoints_file + ".tmp";
    std::ofstream(tmp) << "chains " << ep << "\n";
    std::filesystem::rename(tmp, opt.endpoints_file);
  }
  bus::log_info("snapshots from " + opt.connect_data + ", chain reports on " + ep);
  bus::Stamper stamp("analyzer", "");
  ChainOptions co;
  co.alpha_deg = opt.alpha_deg;
  co.stress_filter = opt.stress_filter;
  std::uint64_t last_frame = 0, skipped = 0, rejected = 0, analyzed = 0;
  std::string run_id;
  std::vector<std::vector<int>> previous;
  std::int64_t last_msg = bus::now_ms(), last_beat = 0;
  for (;;) {
    const bool ready = bus::poll_in({&sub}, std::chrono::milliseconds(200))[0];
    const std::int64_t now = bus::now_ms();
    if (now - last_beat >= opt.heartbeat_ms) {
      last_beat = now;
      pb::Envelope hb;
      hb.mutable_heartbeat()->set_state("alive");
      stamp.stamp(hb);
      bus::send_frames(pub, {"heartbeat", bus::encode(hb)}, true);
    }
    if (!ready) {
      if (opt.idle_exit_ms > 0 && now - last_msg > opt.idle_exit_ms) {
        bus::log_info("no solver message for " + std::to_string(opt.idle_exit_ms / 1000) + " s; exiting after " +
                      std::to_string(analyzed) + " snapshots");
        return 0;
      }
      continue;
    }
    std::vector<zmq::message_t> parts;
    if (!bus::recv_frames(sub, parts, true)) continue;
    last_msg = now;
    // live analysis: when snapshots queued up while the last one was analysed, only the newest is
    // worth analysing; the older ones are checked (bad ones rejected and logged) and skipped (counted
    // from the frame ids)
    std::vector<std::vector<zmq::message_t>> pending;
    pending.push_back(std::move(parts));
    for (std::vector<zmq::message_t> more; bus::recv_frames(sub, more, true);) pending.push_back(std::move(more));
    int newest = -1;
    for (int k = 0; k < static_cast<int>(pending.size()); ++k)
      if (pending[k].size() >= 2 && pending[k][0].to_string() == "snapshot") newest = k;
    for (int k = 0; k < static_cast<int>(pending.size()); ++k) {
      if (k == newest) continue;
      const auto& m = pending[k];
      pb::Envelope e;
      const auto dk = m.size() >= 2 ? bus::decode(m[1].data(), m[1].size(), e) : bus::DecodeResult{false, "a message of 1 part"};
      if (!dk.ok) {
        ++rejected;
        bus::log_warn("rejected a frame: " + dk.error);
      }
    }
    if (newest < 0) continue;
    parts = std::move(pending[newest]);
    if (parts.size() < 2) {
      ++rejected;
      bus::log_warn("rejected a message of " + std::to_string(parts.size()) + " part(s)");
      continue;
    }
    const std::string topic = parts[0].to_string();
    pb::Envelope pe;
    const auto d = bus::decode(parts[1].data(), parts[1].size(), pe);
    if (!d.ok) {
      ++rejected;
      bus::log_warn("rejected a " + topic + " frame: " + d.error);
      continue;
    }
    if (topic != "snapshot") continue;
    if (!pe.has_particles()) {
      ++rejected;
      bus::log_warn("rejected a snapshot without a particle frame");
      continue;
    }
    std::vector<pb::ContactChunk> chunks;
    std::string err;
    for (std::size_t k = 2; k < parts.size() && err.empty(); ++k) {
      pb::Envelope ce;
      const auto dc = bus::decode(parts[k].data(), parts[k].size(), ce);
      if (!dc.ok || !ce.has_contacts() || ce.contacts().frame_id() != pe.particles().frame_id()) {
        err = dc.ok ? "a contact chunk of another frame" : dc.error;
        break;
      }
      chunks.push_back(ce.contacts());
    }
    if (err.empty() && chunks.size() != pe.particles().contact_chunks())
      err = "snapshot with " + std::to_string(chunks.size()) + " contact chunks, frame announces " +
            std::to_string(pe.particles().contact_chunks());
    Frame f;
    if (err.empty()) f = to_frame(pe.particles(), chunks, err);
    if (!err.empty()) {
      ++rejected;
      bus::log_warn("rejected snapshot: " + err);
      continue;
    }
    if (pe.run_id() != run_id) {
      if (!run_id.empty()) bus::log_info("new run id " + pe.run_id() + " (was " + run_id + ")");
      run_id = pe.run_id();
      stamp.set_run_id(run_id);
      previous.clear();
      last_frame = 0;
    }
    const std::uint64_t fid = pe.particles().frame_id();
    if (last_frame > 0 && fid > last_frame + 1) {
      skipped += fid - last_frame - 1;
      bus::log_warn("skipped " + std::to_string(fid - last_frame - 1) + " snapshot(s) before frame " + std::to_string(fid));
    } else if (last_frame == 0 && fid > 1) {
      skipped += fid - 1;  // joined late (or restarted): the frames before were never seen
      bus::log_warn("joined at frame " + std::to_string(fid) + ": skipped the " + std::to_string(fid - 1) +
                    " earlier snapshot(s), never seen by this analyzer");
    }
    last_frame = fid;
    const auto t0 = std::chrono::steady_clock::now();
    const ChainAnalysis a = analyze_chains(f, co);
    std::vector<std::vector<int>> current;
    for (const auto& ch : a.chains) {
      std::vector<int> ids;
      for (int p : ch.members) ids.push_back(f.id[p]);
      current.push_back(std::move(ids));
    }
    const Evolution ev = compare_chains(previous, current);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    pb::Envelope re;
    pb::ChainReport* r = re.mutable_chains();
    r->set_frame_id(fid);
    r->set_load_index(pe.particles().load_index());
    r->set_load_kpa(pe.particles().load_kpa());
    r->set_stress_filter(co.stress_filter);
    r->set_alpha_deg(co.alpha_deg);
    r->set_chains(static_cast<int>(a.chains.size()));
    for (int h : a.length_histogram) r->add_length_histogram(h);
    r->set_mean_length(a.mean_length);
    r->set_max_length(a.max_length);
    r->set_mean_orientation_deg(a.mean_orientation_deg);
    r->set_branching(a.branching);
    r->set_load_share(a.load_share);
    r->set_strong_contacts(a.strong_fraction);
    r->set_strong_load_share(a.strong_load_share);
    r->set_bulb_depth_m(a.bulb_depth);
    r->set_bulb_half_width_m(a.bulb_half_width);
    r->set_chains_created(ev.created);
    r->set_chains_broken(ev.broken);
    r->set_chains_persisting(ev.persisting);
    r->set_frames_skipped(skipped);
    r->set_analysis_ms(ms);
    r->set_particles_in_chains(a.particles_in_chains);
    r->set_mean_normal_force_n(a.mean_normal_force);
    r->set_contacts(a.grain_contacts);
    r->add_chain_offsets(0);
    for (const auto& ids : current) {
      for (int id : ids) r->add_chain_ids(id);
      r->add_chain_offsets(r->chain_ids_size());
    }
    stamp.stamp(re, pe.step(), pe.sim_time());
    bus::send_frames(pub, {"chains", bus::encode(re)}, true);
    ++analyzed;
    previous = std::move(current);
    if (opt.delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(opt.delay_ms));
  }
}

}  // namespace demlab::ana
