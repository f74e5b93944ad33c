#include "service/controller_service.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <unistd.h>

#include "bus/curve.hpp"
#include "bus/protocol.hpp"
#include "bus/socket.hpp"
#include "core/loading.hpp"
#include "core/physics.hpp"
#include "h5/results_file.hpp"
#include "scenario/scenario.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json_read.hpp"
#include "util/json.hpp"
#include "util/version.hpp"

namespace demlab::ctl {

namespace {

namespace pb = bus::pb;
namespace fs = std::filesystem;

std::string hostname() {
  char b[256] = {0};
  gethostname(b, sizeof b - 1);
  return b;
}

class SolverLost : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Controller {
 public:
  explicit Controller(const ControllerOptions& o)
      : opt_(o), ctx_(1), control_(ctx_, zmq::socket_type::dealer), data_(ctx_, zmq::socket_type::sub),
        chains_(ctx_, zmq::socket_type::sub), stamp_("load-controller", "") {
    sc_ = scn::load_scenario(o.scenario_path);
    bus::check_endpoint(o.control, "--connect-control");
    bus::check_endpoint(o.data, "--connect-data");
    if (!o.chains.empty()) bus::check_endpoint(o.chains, "--connect-chains");
    ladder_ = scn::load_ladder(sc_);
    FailureCriterion fc;
    fc.increment_factor = sc_.failure.increment_factor;
    fc.min_trend_steps = sc_.failure.min_trend_steps;
    fc.force_ratio_min = sc_.failure.force_ratio_min;
    fc.post_failure_steps = sc_.failure.post_failure_steps;
    stop_settlement_ = sc_.hold.stop_settlement > 0 ? sc_.hold.stop_settlement : 0.5 * sc_.foundation.width;
    fc.stop_settlement_m = stop_settlement_;
    record_ = LoadRecord(fc);
    if (!sc_.foundation.enabled) throw InputError(o.scenario_path + ": [foundation] is disabled; there is nothing to load");
    bus::configure(control_);
    bus::configure(data_);
    bus::configure(chains_);
    if (!o.curve_keys.empty()) {
      if (o.curve_server_key.empty()) throw InputError("load-controller: --curve-keys needs --curve-server-key");
      const bus::KeyPair k = bus::read_keypair(o.curve_keys);
      const std::string server = bus::resolve_server_key(o.curve_server_key);
      for (zmq::socket_t* s : {&control_, &data_, &chains_}) bus::make_curve_client(*s, k, server);
    }
    control_.connect(o.control);
    data_.set(zmq::sockopt::subscribe, "heartbeat");
    data_.set(zmq::sockopt::subscribe, "progress");
    data_.set(zmq::sockopt::subscribe, "event");
    data_.connect(o.data);
    if (!o.chains.empty()) {
      chains_.set(zmq::sockopt::subscribe, "chains");
      chains_.connect(o.chains);
    }
  }

  int run() {
    const auto t0 = std::chrono::steady_clock::now();
    fs::create_directories(fs::path(opt_.out_dir) / "checkpoints");
    handshake();
    open_results();
    pb::Envelope r = request([&](pb::Command& c) {
      auto* cf = c.mutable_configure();
      cf->set_scenario_text(sc_.text);
      cf->set_scenario_path(opt_.scenario_path);
      cf->set_threads(opt_.threads);
      cf->set_snapshot_every_steps(opt_.snapshot_every_steps);
    }, "configure");
    grains_ = r.reply().configured().grains();
    for (const auto& w : r.reply().configured().warnings()) bus::log_warn("scenario: " + w);
    std::size_t first = 0;
    if (opt_.resume) {
      first = resume();
    } else {
      r = request([&](pb::Command& c) { c.mutable_prepare(); }, "prepare");
      const pb::Prepared& p = r.reply().prepared();
      prepared_ = p;
      bus::log_info("prepared " + std::to_string(p.grains()) + " grains: surface " + std::to_string(p.surface_height_m()) +
                    " m, porosity " + std::to_string(p.porosity_bulk()));
      h5_->set_attr("/packing", "surface_height_m", p.surface_height_m());
      h5_->set_attr("/packing", "porosity_bulk", p.porosity_bulk());
      h5_->set_attr("/packing", "porosity_interior", p.porosity_interior());
      h5_->set_attr("/packing", "coordination", p.coordination());
      h5_->set_attr("/packing", "foundation_z_m", p.foundation_z_m());
      h5_->set_attr("/packing", "settled", static_cast<long long>(p.settled()));
      h5_->flush();
    }
    for (std::size_t k = first; k < ladder_.size() && !record_.finished(); ++k) load_step(k);
    finish(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() + resumed_wall_);
    request([&](pb::Command& c) { c.mutable_shutdown(); }, "shutdown");
    return 0;
  }

  void report_lost(const std::string& why) {
    bus::log_error(why);
    try {
      if (h5_) {
        h5_->set_attr("/provenance", "ended", std::string("solver lost: ") + why);
        h5_->flush();
      }
      write_summary(false, why);
    } catch (const std::exception& e) {
      bus::log_error(std::string("while saving after the loss: ") + e.what());
    }
  }

 private:
  // ------------------------------------------------------------ protocol
  void send(pb::Envelope& e) {
    stamp_.stamp(e);
    bus::send_frames(control_, {bus::encode(e)});
  }

  void handshake() {
    const std::int64_t t_end = bus::now_ms() + opt_.connect_timeout_ms;
    while (bus::now_ms() < t_end) {
      pb::Envelope h;
      h.mutable_hello()->set_role("load-controller");
      h.mutable_hello()->set_schema_version(bus::kSchemaVersion);
      h.mutable_hello()->set_software_version(DEMLAB_VERSION);
      send(h);
      const std::int64_t t_try = bus::now_ms() + 1000;
      while (bus::now_ms() < t_try) {
        if (!bus::poll_in({&control_}, std::chrono::milliseconds(100))[0]) continue;
        std::vector<zmq::message_t> parts;
        if (!bus::recv_frames(control_, parts, true)) continue;
        pb::Envelope in;
        const auto d = bus::decode(parts[0].data(), parts[0].size(), in);
        if (in.has_hello_reply() && !in.hello_reply().accepted())
          throw InputError("dem-solver refused the connection: " + in.hello_reply().reason());
        if (!d.ok) throw InputError("dem-solver at " + opt_.control + " answered with a bad frame: " + d.error);
        if (!in.has_hello_reply()) continue;
        stamp_.set_run_id(in.run_id());
        run_id_ = in.run_id();
        solver_version_ = in.hello_reply().software_version();
        last_alive_ = bus::now_ms();
        bus::log_info("connected to dem-solver " + solver_version_ + " (run " + run_id_ + ")");
        return;
      }
    }
    throw SolverLost("no dem-solver answered at " + opt_.control + " within " + std::to_string(opt_.connect_timeout_ms / 1000) + " s");
  }

  // Sends a command and waits for its reply while watching the solver's heartbeats and collecting
  // chain reports. Extra frames of the reply (snapshots) are returned in `extra`.
  template <class Fill>
  pb::Envelope request(Fill fill, const std::string& what, std::vector<zmq::message_t>* extra = nullptr) {
    pb::Envelope e;
    pb::Command* c = e.mutable_command();
    c->set_request_id(++request_id_);
    fill(*c);
    const std::uint64_t id = request_id_;
    send(e);
    std::int64_t last_beat_sent = bus::now_ms();
    last_alive_ = bus::now_ms();
    for (;;) {
      const auto ready = bus::poll_in({&control_, &data_, &chains_}, std::chrono::milliseconds(200));
      const std::int64_t now = bus::now_ms();
      if (now - last_beat_sent >= 1000) {
        pb::Envelope hb;
        hb.mutable_heartbeat()->set_state("alive");
        send(hb);
        last_beat_sent = now;
      }
      if (ready[1]) drain_data();
      if (ready[2]) drain_chains();
      if (ready[0]) {
        std::vector<zmq::message_t> parts;
        if (!bus::recv_frames(control_, parts, true)) continue;
        pb::Envelope in;
        const auto d = bus::decode(parts[0].data(), parts[0].size(), in);
        if (!d.ok) {
          bus::log_warn("control: rejected a frame from the solver: " + d.error);
          continue;
        }
        last_alive_ = now;
        if (!in.has_reply() || in.reply().request_id() != id) continue;  // a stale reply of a retried request
        if (!in.reply().ok()) throw InputError("dem-solver: " + what + ": " + in.reply().error());
        if (extra) {
          extra->clear();
          for (std::size_t k = 1; k < parts.size(); ++k) extra->push_back(std::move(parts[k]));
        }
        return in;
      }
      if (now - last_alive_ > opt_.solver_timeout_ms)
        throw SolverLost("dem-solver silent for " + std::to_string((now - last_alive_) / 1000) + " s during " + what);
    }
  }

  void drain_data() {
    std::vector<zmq::message_t> parts;
    while (bus::recv_frames(data_, parts, true)) {
      if (parts.size() != 2) continue;
      pb::Envelope in;
      if (!bus::decode(parts[1].data(), parts[1].size(), in).ok) continue;
      if (in.run_id() != run_id_) continue;
      last_alive_ = bus::now_ms();
      if (in.has_event() && in.event().level() != "info") bus::log_warn("dem-solver: " + in.event().text());
    }
  }

  void drain_chains() {
    std::vector<zmq::message_t> parts;
    while (bus::recv_frames(chains_, parts, true)) {
      if (parts.size() != 2) continue;
      pb::Envelope in;
      const auto d = bus::decode(parts[1].data(), parts[1].size(), in);
      if (!d.ok) {
        bus::log_warn("chains: rejected a frame from the analyzer: " + d.error);
        continue;
      }
      if (!in.has_chains() || in.run_id() != run_id_) continue;
      store_chains(in.chains());
    }
  }

  // ------------------------------------------------------------ results
  void open_results() {
    const fs::path h5p = fs::path(opt_.out_dir) / "results.h5";
    if (opt_.resume) {
      h5_ = std::make_unique<h5::ResultsFile>(h5p.string(), h5::ResultsFile::Mode::kAppend);
      return;
    }
    write_atomic(fs::path(opt_.out_dir) / "scenario.toml", sc_.text);
    h5_ = std::make_unique<h5::ResultsFile>(h5p.string(), h5::ResultsFile::Mode::kCreate);
    h5_->write_text("/scenario", sc_.text);
    h5_->set_attr("/provenance", "software_version", std::string(DEMLAB_VERSION));
    h5_->set_attr("/provenance", "physics", dem::physics_fingerprint());
    h5_->set_attr("/provenance", "commit", std::string(demlab::git_commit()));
    h5_->set_attr("/provenance", "solver_version", solver_version_);
    h5_->set_attr("/provenance", "seed", static_cast<long long>(sc_.seed));
    h5_->set_attr("/provenance", "host", hostname());
    h5_->set_attr("/provenance", "started_utc", utc_now());
    h5_->set_attr("/provenance", "run_id", run_id_);
    h5_->set_attr("/provenance", "scenario_file", opt_.scenario_path);
    h5_->set_attr("/provenance", "command", opt_.command_line);
    h5_->flush();
  }

  void load_step(std::size_t k) {
    const double p = ladder_[k];
    in_flight_ = "load step " + std::to_string(k) + " (" + std::to_string(p) + " kPa)";
    pb::Envelope r = request([&](pb::Command& c) {
      auto* a = c.mutable_apply_load();
      a->set_index(static_cast<std::uint32_t>(k));
      a->set_load_kpa(p);
      a->set_loads_total(static_cast<std::uint32_t>(ladder_.size()));
      auto* h = a->mutable_hold();
      h->set_chunk_steps(static_cast<std::uint32_t>(sc_.hold.chunk_steps));
      h->set_min_chunks(static_cast<std::uint32_t>(sc_.hold.min_chunks));
      h->set_max_chunks(static_cast<std::uint32_t>(sc_.hold.max_chunks));
      h->set_tolerance_m(sc_.hold.tolerance);
      h->set_relative_tolerance(sc_.hold.relative_tolerance);
      h->set_stop_settlement_m(stop_settlement_);
      if (sc_.loading.rate_kPa_per_s > 0 && k > 0) {
        // loading_rate: the step's increment is ramped at the rate, then held by the rule. The first
        // step, which seats the footing on the bed, is applied at once.
        h->set_ramp_time_s((p - ladder_[k - 1]) / sc_.loading.rate_kPa_per_s);
      }
    }, in_flight_);
    record_result(r.reply().load_result(), true);
    fetch_snapshot(k, p);
    checkpoint(k);
    in_flight_.clear();
  }

  void record_result(const pb::LoadResult& lr, bool write) {
    StepRecord s;
    s.index = static_cast<int>(lr.index());
    s.load_kPa = lr.load_kpa();
    s.converged = lr.converged();
    s.stopped = lr.stopped();
    s.chunks = static_cast<int>(lr.chunks());
    s.steps = static_cast<long>(lr.steps());
    s.settlement_m = lr.settlement_m();
    s.force_ratio = lr.force_ratio();
    s.last_chunk_move_m = lr.last_chunk_move_m();
    s.first_chunk_move_m = lr.first_chunk_move_m();
    s.half_settle_chunks = lr.half_settle_chunks();
    s.kinetic_energy_J = lr.kinetic_energy_j();
    s.unbalanced_ratio = lr.unbalanced_ratio();
    s.contacts = lr.contacts();
    s.wall_time_s = lr.wall_time_s();
    s.sim_time_s = lr.sim_time_end();
    s.step_end = static_cast<long>(lr.step_end());
    const bool was_failed = record_.verdict().detected;
    record_.add(s);
    const std::size_t k = record_.steps().size() - 1;
    if (write) {
      h5_->append_row("/load_steps", {{"index", s.index},
                                      {"load_kPa", s.load_kPa},
                                      {"settlement_mm", record_.relative_settlement_mm(k)},
                                      {"settlement_from_placement_mm", 1e3 * s.settlement_m},
                                      {"converged", s.converged ? 1.0 : 0.0},
                                      {"stopped", s.stopped ? 1.0 : 0.0},
                                      {"chunks", static_cast<double>(s.chunks)},
                                      {"steps", static_cast<double>(s.steps)},
                                      {"force_ratio", s.force_ratio},
                                      {"last_chunk_move_m", s.last_chunk_move_m},
                                      {"first_chunk_move_m", s.first_chunk_move_m},
                                      {"half_settle_chunks", s.half_settle_chunks},
                                      {"kinetic_energy_J", s.kinetic_energy_J},
                                      {"unbalanced_ratio", s.unbalanced_ratio},
                                      {"contacts", static_cast<double>(s.contacts)},
                                      {"sim_time_s", s.sim_time_s},
                                      {"wall_time_s", s.wall_time_s}});
      // the hold's time course, one row per chunk
      for (int c = 0; c < lr.drop_m_size(); ++c)
        h5_->append_row("/hold_course", {{"index", s.index},
                                         {"chunk", static_cast<double>(c + 1)},
                                         {"time_s", (c + 1) * lr.chunk_time_s()},
                                         {"drop_mm", 1e3 * lr.drop_m(c)}});
      write_csv();
    }
    char line[256];
    std::snprintf(line, sizeof line, "load step %d: %.3f kPa, settlement %.3f mm, %s in %d chunks, force ratio %.3f",
                  s.index, s.load_kPa, record_.relative_settlement_mm(k), s.converged ? "converged" : (s.stopped ? "STOPPED" : "not converged"),
                  s.chunks, s.force_ratio);
    bus::log_info(line);
    if (!was_failed && record_.verdict().detected) {
      const auto& v = record_.verdict();
      std::snprintf(line, sizeof line, "bearing failure between %.3f and %.3f kPa: ", v.load_before_kPa, v.load_after_kPa);
      bus::log_info(line + v.reason);
    }
  }

  void write_csv() {
    std::string t = csv_header();
    for (std::size_t k = 0; k < record_.steps().size(); ++k) t += csv_row(record_, k);
    write_atomic(fs::path(opt_.out_dir) / "load_settlement.csv", t);
  }

  void fetch_snapshot(std::size_t k, double p) {
    std::vector<zmq::message_t> frames;
    pb::Envelope r = request([&](pb::Command& c) { c.mutable_snapshot()->set_tag("load_step"); }, "snapshot", &frames);
    if (frames.empty()) throw InputError("dem-solver: snapshot reply without a frame");
    pb::Envelope pe;
    auto d = bus::decode(frames[0].data(), frames[0].size(), pe);
    if (!d.ok || !pe.has_particles()) throw InputError("dem-solver: bad snapshot frame: " + d.error);
    const pb::ParticleFrame& f = pe.particles();
    std::vector<pb::ContactChunk> chunks;
    for (std::size_t q = 1; q < frames.size(); ++q) {
      pb::Envelope ce;
      d = bus::decode(frames[q].data(), frames[q].size(), ce);
      if (!d.ok || !ce.has_contacts()) throw InputError("dem-solver: bad contact chunk: " + d.error);
      chunks.push_back(ce.contacts());
    }
    char name[64];
    std::snprintf(name, sizeof name, "/snapshots/frame_%06zu", k);
    const std::string g = name;
    write_frame(g, f, chunks, pe.sim_time(), pe.step(), static_cast<int>(k), p);
    frame_of_step_[static_cast<int>(k)] = g;
    h5_->flush();
  }

  void write_frame(const std::string& g, const pb::ParticleFrame& f, const std::vector<pb::ContactChunk>& chunks, double t,
                   std::uint64_t step, int k, double p) {
    const long long n = f.n();
    h5_->remove(g);
    h5_->write_array(g + "/id", f.id().data(), n, 1);
    h5_->write_array(g + "/material", f.material().data(), n, 1);
    h5_->write_array(g + "/radius", f.radius().data(), n, 1);
    h5_->write_array(g + "/position", f.position().data(), n, 3);
    h5_->write_array(g + "/velocity", f.velocity().data(), n, 3);
    std::vector<double> disp(f.displacement().begin(), f.displacement().end());
    if (disp.empty()) disp.assign(3 * n, 0.0);
    h5_->write_array(g + "/displacement", disp.data(), n, 3);
    std::vector<std::int32_t> ci, cj, pairs;
    std::vector<double> force, point, overlap, fn, pair_fn;
    for (const auto& c : chunks) {
      ci.insert(ci.end(), c.i().begin(), c.i().end());
      cj.insert(cj.end(), c.j().begin(), c.j().end());
      force.insert(force.end(), c.force().begin(), c.force().end());
      point.insert(point.end(), c.point().begin(), c.point().end());
      overlap.insert(overlap.end(), c.overlap().begin(), c.overlap().end());
      fn.insert(fn.end(), c.normal_force().begin(), c.normal_force().end());
    }
    for (std::size_t q = 0; q < ci.size(); ++q)
      if (cj[q] >= 0) {
        pairs.push_back(ci[q]);
        pairs.push_back(cj[q]);
        pair_fn.push_back(fn[q]);
      }
    const long long m = static_cast<long long>(ci.size());
    h5_->write_array(g + "/contacts/i", ci.data(), m, 1);
    h5_->write_array(g + "/contacts/j", cj.data(), m, 1);
    h5_->write_array(g + "/contacts/force", force.data(), m, 3);
    h5_->write_array(g + "/contacts/point", point.data(), m, 3);
    h5_->write_array(g + "/contacts/overlap", overlap.data(), m, 1);
    h5_->write_array(g + "/contacts/normal_force", fn.data(), m, 1);
    h5_->write_array(g + "/contacts/pairs", pairs.data(), static_cast<long long>(pair_fn.size()), 2);
    h5_->write_array(g + "/contacts/pair_normal_force", pair_fn.data(), static_cast<long long>(pair_fn.size()), 1);
    h5_->set_attr(g, "load_index", static_cast<long long>(k));
    h5_->set_attr(g, "load_kPa", p);
    h5_->set_attr(g, "frame_id", static_cast<long long>(f.frame_id()));
    h5_->set_attr(g, "sim_time_s", t);
    h5_->set_attr(g, "step", static_cast<long long>(step));
    h5_->set_attr(g, "settlement_m", f.settlement_m());
    h5_->set_attr(g, "foundation_z_m", f.foundation_z_m());
    h5_->set_attr(g, "foundation_x_center_m", f.foundation_x_center_m());
    h5_->set_attr(g, "foundation_width_m", f.foundation_width_m());
    h5_->set_attr(g, "box_width_m", f.box_width_m());
    h5_->set_attr(g, "box_thickness_m", f.box_thickness_m());
    h5::XdmfFrame xf;
    xf.group = g;
    xf.time = t;
    xf.particles = n;
    xf.contacts = static_cast<long long>(pair_fn.size());
    xf.contacts_all = m;
    xdmf_.erase(std::remove_if(xdmf_.begin(), xdmf_.end(), [&](const h5::XdmfFrame& x) { return x.group == g; }), xdmf_.end());
    xdmf_.push_back(xf);
    h5::write_xdmf((fs::path(opt_.out_dir) / "results.xmf").string(), "results.h5", xdmf_);
    frame_ids_[f.frame_id()] = k;
  }

  void store_chains(const pb::ChainReport& c) {
    const int k = c.load_index();
    if (k < 0) return;
    char name[64];
    std::snprintf(name, sizeof name, "/chains/frame_%06d", k);
    const std::string g = name;
    h5_->remove(g);
    h5_->set_attr(g, "frame_id", static_cast<long long>(c.frame_id()));
    h5_->set_attr(g, "load_kPa", c.load_kpa());
    h5_->set_attr(g, "chains", static_cast<long long>(c.chains()));
    h5_->set_attr(g, "mean_length", c.mean_length());
    h5_->set_attr(g, "max_length", static_cast<long long>(c.max_length()));
    h5_->set_attr(g, "mean_orientation_deg", c.mean_orientation_deg());
    h5_->set_attr(g, "branching", c.branching());
    h5_->set_attr(g, "load_share", c.load_share());
    h5_->set_attr(g, "strong_contacts", c.strong_contacts());
    h5_->set_attr(g, "strong_load_share", c.strong_load_share());
    h5_->set_attr(g, "bulb_depth_m", c.bulb_depth_m());
    h5_->set_attr(g, "bulb_half_width_m", c.bulb_half_width_m());
    h5_->set_attr(g, "chains_created", static_cast<long long>(c.chains_created()));
    h5_->set_attr(g, "chains_broken", static_cast<long long>(c.chains_broken()));
    h5_->set_attr(g, "chains_persisting", static_cast<long long>(c.chains_persisting()));
    h5_->set_attr(g, "stress_filter", static_cast<long long>(c.stress_filter()));
    h5_->set_attr(g, "alpha_deg", c.alpha_deg());
    h5_->set_attr(g, "frames_skipped", static_cast<long long>(c.frames_skipped()));
    h5_->set_attr(g, "analysis_ms", c.analysis_ms());
    h5_->write_array(g + "/length_histogram", c.length_histogram().data(), c.length_histogram_size(), 1, false);
    h5_->write_array(g + "/chain_offsets", c.chain_offsets().data(), c.chain_offsets_size(), 1, false);
    h5_->write_array(g + "/chain_ids", c.chain_ids().data(), c.chain_ids_size(), 1);
    chain_reports_[k] = c;
    h5_->flush();
  }

  void checkpoint(std::size_t k) {
    // two rotating checkpoints: the last one written completely is named in run_state.json
    const fs::path ck = fs::path(opt_.out_dir) / "checkpoints" / (k % 2 ? "b.ckpt" : "a.ckpt");
    request([&](pb::Command& c) { c.mutable_checkpoint()->set_path(fs::absolute(ck).string()); }, "checkpoint");
    JsonWriter j;
    j.begin_object();
    j.field("completed_steps", static_cast<long long>(k + 1));
    j.field("checkpoint", fs::absolute(ck).string());
    j.field("run_id", run_id_);
    j.field("wall_time_s", resumed_wall_ + elapsed());
    j.end_object();
    write_atomic(fs::path(opt_.out_dir) / "run_state.json", j.str() + "\n");
    write_summary(false, "");
  }

  double elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start_).count(); }

  std::size_t resume() {
    const fs::path st = fs::path(opt_.out_dir) / "run_state.json";
    const JsonValue j = read_json_file(st.string());
    auto need = [&](const std::string& key) -> const JsonValue& {
      const JsonValue* v = j.find(key);
      if (!v) throw InputError(st.string() + ": no '" + key + "'");
      return *v;
    };
    const double completed = need("completed_steps").number;
    if (!need("completed_steps").is_number() || completed < 0)
      throw InputError(st.string() + ": 'completed_steps' must be a non-negative number");
    const std::size_t n = static_cast<std::size_t>(completed);
    const std::string ck = need("checkpoint").string;
    resumed_wall_ = need("wall_time_s").number;
    const std::string saved = read_file(fs::path(opt_.out_dir) / "scenario.toml");
    if (saved != sc_.text)
      throw InputError(opt_.scenario_path + ": differs from the scenario of the run in " + opt_.out_dir + " (scenario.toml); resume needs the same file");
    request([&](pb::Command& c) { c.mutable_restore()->set_path(ck); }, "restore");
    bus::log_info("resuming after " + std::to_string(n) + " completed load steps from " + ck);
    // the solver answers the completed steps from its restored record (replayed), which rebuilds ours
    h5_->truncate_table("/load_steps", 0);
    if (h5_->exists("/hold_course")) h5_->truncate_table("/hold_course", 0);
    for (std::size_t k = 0; k < n; ++k) {
      pb::Envelope r = request([&](pb::Command& c) {
        auto* a = c.mutable_apply_load();
        a->set_index(static_cast<std::uint32_t>(k));
        a->set_load_kpa(ladder_[k]);
        auto* h = a->mutable_hold();
        h->set_chunk_steps(1);
        h->set_min_chunks(1);
        h->set_max_chunks(1);
        h->set_tolerance_m(1);
      }, "replay of load step " + std::to_string(k));
      if (!r.reply().load_result().replayed()) throw InputError("resume: the solver applied load step " + std::to_string(k) + " anew");
      record_result(r.reply().load_result(), true);
    }
    for (const auto& name : h5_->members("/snapshots")) {
      const int k = std::stoi(name.substr(name.find('_') + 1));
      if (k >= static_cast<int>(n)) h5_->remove("/snapshots/" + name);
      else {
        frame_of_step_[k] = "/snapshots/" + name;
        h5::XdmfFrame xf;
        xf.group = "/snapshots/" + name;
        xdmf_.push_back(xf);
      }
    }
    for (const auto& name : h5_->members("/chains"))
      if (std::stoi(name.substr(name.find('_') + 1)) >= static_cast<int>(n)) h5_->remove("/chains/" + name);
    xdmf_.clear();  // rebuilt as frames are rewritten; older frames stay readable in the HDF5 file
    h5_->set_attr("/provenance", "resumed_utc", utc_now());
    h5_->flush();
    return n;
  }

  void finish(double wall) {
    // let the analyzer's last reports arrive
    const std::int64_t t_end = bus::now_ms() + opt_.chains_drain_ms;
    while (!opt_.chains.empty() && bus::now_ms() < t_end && chain_reports_.size() < record_.steps().size()) {
      if (bus::poll_in({&chains_}, std::chrono::milliseconds(100))[0]) drain_chains();
    }
    wall_ = wall;
    h5_->set_attr("/provenance", "ended_utc", utc_now());
    h5_->set_attr("/provenance", "wall_time_s", wall);
    const auto& v = record_.verdict();
    h5_->set_attr("/failure", "detected", static_cast<long long>(v.detected));
    h5_->set_attr("/failure", "load_before_kPa", v.load_before_kPa);
    h5_->set_attr("/failure", "load_after_kPa", v.load_after_kPa);
    h5_->set_attr("/failure", "settlement_mm", v.settlement_mm);
    h5_->set_attr("/failure", "reason", v.reason);
    h5_->flush();
    write_summary(true, "");
    if (v.detected)
      std::printf("failure between %.3f and %.3f kPa (settlement %.2f mm): %s\n", v.load_before_kPa, v.load_after_kPa,
                  v.settlement_mm, v.reason.c_str());
    else
      std::printf("no failure detected over %zu load steps (up to %.3f kPa)\n", record_.steps().size(),
                  record_.steps().empty() ? 0.0 : record_.steps().back().load_kPa);
    std::fflush(stdout);
  }

  void write_summary(bool complete, const std::string& error) {
    const auto& v = record_.verdict();
    JsonWriter j;
    j.begin_object();
    j.field("scenario", sc_.name);
    j.field("complete", complete);
    if (!error.empty()) j.field("error", error);
    if (!in_flight_.empty() && !complete) j.field("in_flight", in_flight_);
    j.field("run_id", run_id_);
    j.field("grains", grains_);
    j.field("seed", static_cast<long long>(sc_.seed));
    j.key("failure").begin_object();
    j.field("detected", v.detected);
    j.field("load_before_kPa", v.load_before_kPa);
    j.field("load_after_kPa", v.load_after_kPa);
    j.field("settlement_mm", v.settlement_mm);
    j.field("step_index", v.step_index);
    j.field("reason", v.reason);
    j.end_object();
    j.field("load_steps", static_cast<long long>(record_.steps().size()));
    if (!record_.steps().empty()) {
      j.field("last_load_kPa", record_.steps().back().load_kPa);
      j.field("last_settlement_mm", record_.relative_settlement_mm(record_.steps().size() - 1));
    }
    j.field("chain_reports", static_cast<long long>(chain_reports_.size()));
    j.field("chain_reports_missing", static_cast<long long>(record_.steps().size() - std::min(record_.steps().size(), chain_reports_.size())));
    if (prepared_) {
      j.key("packing").begin_object();
      j.field("surface_height_m", prepared_->surface_height_m());
      j.field("porosity_bulk", prepared_->porosity_bulk());
      j.field("porosity_interior", prepared_->porosity_interior());
      j.field("coordination", prepared_->coordination());
      j.end_object();
    }
    j.field("wall_time_s", complete ? wall_ : resumed_wall_ + elapsed());
    j.field("software_version", std::string(DEMLAB_VERSION));
    j.field("physics", dem::physics_fingerprint());
    j.field("commit", std::string(demlab::git_commit()));
    j.end_object();
    write_atomic(fs::path(opt_.out_dir) / "summary.json", j.str() + "\n");
  }

  ControllerOptions opt_;
  zmq::context_t ctx_;
  zmq::socket_t control_, data_, chains_;
  bus::Stamper stamp_;
  scn::Scenario sc_;
  std::vector<double> ladder_;
  LoadRecord record_;
  double stop_settlement_ = 0;
  std::unique_ptr<h5::ResultsFile> h5_;
  std::vector<h5::XdmfFrame> xdmf_;
  std::map<int, std::string> frame_of_step_;
  std::map<std::uint64_t, int> frame_ids_;
  std::map<int, pb::ChainReport> chain_reports_;
  std::optional<pb::Prepared> prepared_;
  std::string run_id_, solver_version_, in_flight_;
  std::uint64_t request_id_ = 0;
  std::int64_t last_alive_ = 0;
  int grains_ = 0;
  double wall_ = 0, resumed_wall_ = 0;
  std::chrono::steady_clock::time_point t_start_ = std::chrono::steady_clock::now();

 public:
  const std::string& in_flight() const { return in_flight_; }
};

}  // namespace

int run_controller(const ControllerOptions& opt) {
  bus::set_log_name("load-controller");
  Controller c(opt);
  try {
    return c.run();
  } catch (const SolverLost& e) {
    c.report_lost(std::string(e.what()) + (c.in_flight().empty() ? "" : "; in flight: " + c.in_flight()));
    return 4;
  }
}

}  // namespace demlab::ctl
