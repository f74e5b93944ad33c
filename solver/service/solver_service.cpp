#include "service/solver_service.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <unistd.h>

#include "bus/curve.hpp"
#include "bus/protocol.hpp"
#include "bus/socket.hpp"
#include "core/checkpoint.hpp"
#include "core/hold.hpp"
#include "core/measures.hpp"
#include "core/step.hpp"
#include "scenario/prepare.hpp"
#include "scenario/scenario.hpp"
#include "service/snapshot.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/version.hpp"

namespace demlab::solver {

namespace {

namespace pb = bus::pb;

std::string make_run_id() {
  std::random_device rd;
  std::ostringstream os;
  os << std::hex << rd() << rd();
  return os.str();
}

class Busy : public std::runtime_error {
 public:
  Busy() : std::runtime_error("aborted by shutdown") {}
};

class Service {
 public:
  explicit Service(const SolverOptions& o)
      : opt_(o), ctx_(1), zap_(), control_(ctx_, zmq::socket_type::router), data_(ctx_, zmq::socket_type::pub),
        stamp_("dem-solver", o.run_id.empty() ? make_run_id() : o.run_id) {
    bus::check_endpoint(o.control_bind, "--bind-control");
    bus::check_endpoint(o.data_bind, "--bind-data");
    if (!o.curve_keys.empty()) {
      if (o.curve_allow.empty()) throw InputError("dem-solver: --curve-keys needs --curve-allow (the client keys allowed in)");
      const bus::KeyPair k = bus::read_keypair(o.curve_keys);
      zap_ = std::make_unique<bus::ZapHandler>(ctx_, bus::read_allow_list(o.curve_allow));
      bus::make_curve_server(control_, k);
      bus::make_curve_server(data_, k);
    }
    bus::configure(control_);
    control_.set(zmq::sockopt::router_mandatory, 0);
    bus::SocketOptions po;
    po.sndhwm = o.snapshot_hwm;
    bus::configure(data_, po);
    try {
      control_.bind(o.control_bind);
      data_.bind(o.data_bind);
    } catch (const zmq::error_t& e) {
      throw InputError("dem-solver: cannot bind " + o.control_bind + " / " + o.data_bind + ": " + e.what());
    }
    control_ep_ = bus::last_endpoint(control_);
    data_ep_ = bus::last_endpoint(data_);
    if (!o.endpoints_file.empty())
      write_atomic(o.endpoints_file, "control " + control_ep_ + "\ndata " + data_ep_ + "\n");
    bus::log_info("control on " + control_ep_ + ", data on " + data_ep_ + ", run id " + stamp_.run_id());
    started_ms_ = bus::now_ms();
  }

  int run() {
    while (!shutdown_) {
      const auto ready = bus::poll_in({&control_}, std::chrono::milliseconds(100));
      if (ready[0]) service_one(/*busy=*/false);
      tick();
      if (orphaned()) {
        bus::log_error("no controller for " + std::to_string(opt_.orphan_exit_ms / 1000) + " s; exiting");
        return 3;
      }
    }
    publish_event("info", "dem-solver shutting down");
    return 0;
  }

 private:
  // ---------------------------------------------------------------- control
  void service_one(bool busy) {
    std::vector<zmq::message_t> parts;
    if (!bus::recv_frames(control_, parts, true)) return;
    if (parts.size() != 2) {
      ++rejected_;
      bus::log_warn("control: rejected a message of " + std::to_string(parts.size()) + " parts (expected 1 after the identity)");
      return;
    }
    const std::string peer = parts[0].to_string();
    pb::Envelope in;
    const bus::DecodeResult d = bus::decode(parts[1].data(), parts[1].size(), in);
    if (!d.ok) {
      ++rejected_;
      bus::log_warn("control: rejected a frame: " + d.error);
      // a peer with another schema version learns why it is refused
      pb::Envelope out;
      if (in.body_case() == pb::Envelope::kHello) {
        auto* r = out.mutable_hello_reply();
        r->set_accepted(false);
        r->set_reason(d.error);
        r->set_schema_version(bus::kSchemaVersion);
        r->set_software_version(DEMLAB_VERSION);
      } else {
        auto* r = out.mutable_reply();
        r->set_request_id(in.has_command() ? in.command().request_id() : 0);
        r->set_ok(false);
        r->set_error("dem-solver rejected the message: " + d.error);
      }
      send_to(peer, out);
      return;
    }
    if (in.sender() == "load-controller") {
      controller_ = peer;
      controller_seen_ms_ = bus::now_ms();
      if (controller_lost_) {
        controller_lost_ = false;
        bus::log_info("controller is back");
      }
    }
    switch (in.body_case()) {
      case pb::Envelope::kHello: {
        pb::Envelope out;
        auto* r = out.mutable_hello_reply();
        r->set_accepted(true);
        r->set_schema_version(bus::kSchemaVersion);
        r->set_software_version(DEMLAB_VERSION);
        send_to(peer, out);
        return;
      }
      case pb::Envelope::kHeartbeat: return;
      case pb::Envelope::kCommand: break;
      default:
        ++rejected_;
        bus::log_warn("control: ignored a " + bus::body_name(in) + " message from '" + in.sender() + "'");
        return;
    }
    const pb::Command& c = in.command();
    if (busy) {
      handle_while_busy(peer, c);
      return;
    }
    pb::Envelope out;
    pb::Reply* r = out.mutable_reply();
    r->set_request_id(c.request_id());
    std::vector<std::string> extra;
    try {
      execute(peer, c, *r, extra);
      r->set_ok(true);
    } catch (const Busy&) {
      return;  // shutdown while a command ran: no reply
    } catch (const std::exception& e) {
      r->Clear();
      r->set_request_id(c.request_id());
      r->set_ok(false);
      r->set_error(e.what());
      bus::log_warn(std::string("command failed: ") + e.what());
    }
    // the reply goes to whoever asked last for this request (a retried ApplyLoad re-targets it)
    send_to(reply_peer_.empty() ? peer : reply_peer_, out, extra);
    reply_peer_.clear();
  }

  void handle_while_busy(const std::string& peer, const pb::Command& c) {
    pb::Envelope out;
    pb::Reply* r = out.mutable_reply();
    r->set_request_id(c.request_id());
    if (c.has_status()) {
      r->set_ok(true);
      fill_status(*r->mutable_status());
    } else if (c.has_apply_load() && holding_index_ && c.apply_load().index() == static_cast<std::uint32_t>(*holding_index_)) {
      reply_peer_ = peer;  // the same step asked again (a restarted controller): answer it when done
      return;
    } else if (c.has_shutdown()) {
      shutdown_ = true;
      r->set_ok(true);
      send_to(peer, out);
      throw Busy();
    } else {
      r->set_ok(false);
      r->set_error("dem-solver is busy (" + phase_ + "); only status and shutdown are answered now");
    }
    send_to(peer, out);
  }

  void execute(const std::string& peer, const pb::Command& c, pb::Reply& r, std::vector<std::string>& extra) {
    (void)peer;
    switch (c.kind_case()) {
      case pb::Command::kConfigure: configure(c.configure(), *r.mutable_configured()); break;
      case pb::Command::kPrepare: prepare(*r.mutable_prepared()); break;
      case pb::Command::kApplyLoad: apply_load(peer, c.apply_load(), *r.mutable_load_result()); break;
      case pb::Command::kSnapshot: {
        need_prepared("snapshot");
        // the snapshot of the state as it is now: the one published at the end of the last load step
        // if nothing moved since, otherwise a new one (published too, so frame ids on the data socket
        // stay contiguous for subscribers counting gaps)
        if (cached_step_ != state_->step || cached_frames_.empty()) publish_snapshot(load_index_, load_kPa_, c.snapshot().tag());
        const std::vector<std::string>& frames = cached_frames_;
        r.mutable_snapshot()->set_frame_id(cached_frame_id_);
        r.mutable_snapshot()->set_contact_chunks(static_cast<std::uint32_t>(frames.size() - 1));
        extra = frames;
        break;
      }
      case pb::Command::kCheckpoint: checkpoint(c.checkpoint().path(), *r.mutable_checkpoint()); break;
      case pb::Command::kRestore: restore(c.restore().path(), *r.mutable_status()); break;
      case pb::Command::kShutdown: shutdown_ = true; break;
      case pb::Command::kStatus: fill_status(*r.mutable_status()); break;
      default: throw InputError("unknown command");
    }
  }

  // ---------------------------------------------------------------- commands
  void configure(const pb::Configure& c, pb::Configured& out) {
    scn::Scenario sc = scn::parse_scenario(c.scenario_text(), c.scenario_path().empty() ? "<configure>" : c.scenario_path());
    std::vector<std::string> notes;
    dem::Model m = scn::build_model(sc, &notes);
    auto st = std::make_unique<dem::State>();
    scn::create_grains(sc, m, *st, &notes);
    sc_ = std::make_unique<scn::Scenario>(std::move(sc));
    model_ = std::make_unique<dem::Model>(std::move(m));
    state_ = std::move(st);
    ws_ = std::make_unique<dem::Workspace>();
    dem::set_threads(*ws_, c.threads() > 0 ? c.threads() : sc_->threads);
    // heartbeats keep coming however slow a chunk is (an oversubscribed machine can take seconds per chunk)
    ws_->hook_interval = 20;
    ws_->step_hook = [this](long) { tick(); };
    snapshot_every_ = c.snapshot_every_steps();
    applied_.clear();
    reference_.clear();
    prepared_ = false;
    phase_ = "configured";
    out.set_grains(state_->n);
    out.set_time_step_s(model_->dt);
    out.set_scenario_name(sc_->name);
    out.set_walls(static_cast<std::uint32_t>(model_->walls.size()));
    out.set_foundation_area_m2(sc_->foundation.width * sc_->box.thickness);
    for (const auto& n : notes) out.add_warnings(n);
    bus::log_info("configured '" + sc_->name + "': " + std::to_string(state_->n) + " grains");
  }

  void need_configured(const char* what) const {
    if (!model_) throw InputError(std::string(what) + ": no scenario configured yet (send configure first)");
  }
  void need_prepared(const char* what) const {
    need_configured(what);
    if (!prepared_) throw InputError(std::string(what) + ": the bed is not prepared yet (send prepare first)");
  }

  void prepare(pb::Prepared& out) {
    need_configured("prepare");
    if (prepared_) throw InputError("prepare: already prepared; configure again to start over");
    phase_ = "preparing";
    rate_t0_ = std::chrono::steady_clock::now();
    rate_step0_ = state_->step;
    const scn::PrepareReport rep = scn::prepare_run(*sc_, *model_, *state_, *ws_,
                                                    [&](const std::string& phase, long, const dem::Quietness& q) {
                                                      between_chunks(phase, q, 0, 0);
                                                    });
    prepared_ = true;
    placement_z_ = state_->foundation.z;
    phase_ = "prepared";
    out.set_grains(state_->n);
    out.set_surface_height_m(rep.bed.surface_height);
    out.set_porosity_bulk(rep.bed.porosity_bulk);
    out.set_porosity_interior(rep.bed.porosity_interior);
    out.set_coordination(rep.bed.coordination);
    out.set_foundation_z_m(placement_z_);
    out.set_steps(static_cast<std::uint64_t>(state_->step));
    out.set_wall_time_s(rep.wall_seconds);
    out.set_settled(rep.settle.settled);
    bus::log_info("prepared: surface " + std::to_string(rep.bed.surface_height) + " m, porosity " +
                  std::to_string(rep.bed.porosity_bulk));
  }

  void apply_load(const std::string& peer, const pb::ApplyLoad& a, pb::LoadResult& out) {
    need_prepared("apply_load");
    if (!model_->foundation.enabled) throw InputError("apply_load: the scenario has no foundation");
    const auto it = applied_.find(a.index());
    if (it != applied_.end()) {
      out = it->second;
      out.set_replayed(true);
      bus::log_info("load step " + std::to_string(a.index()) + " was applied before: replaying its result");
      return;
    }
    const std::uint32_t expected = static_cast<std::uint32_t>(applied_.size());
    if (a.index() != expected)
      throw InputError("apply_load: index " + std::to_string(a.index()) + " out of order; the next load step is " +
                       std::to_string(expected));
    holding_index_ = static_cast<int>(a.index());
    load_index_ = static_cast<int>(a.index());
    if (a.loads_total() > 0) loads_total_ = static_cast<int>(a.loads_total());
    load_kPa_ = a.load_kpa();
    phase_ = "holding";
    reply_peer_ = peer;
    const auto t0 = std::chrono::steady_clock::now();
    rate_t0_ = t0;
    rate_step0_ = state_->step;
    dem::HoldSpec h;
    h.chunk_steps = a.hold().chunk_steps();
    h.min_chunks = static_cast<int>(a.hold().min_chunks());
    h.max_chunks = static_cast<int>(a.hold().max_chunks());
    h.tolerance = a.hold().tolerance_m();
    h.relative_tolerance = a.hold().relative_tolerance();
    h.stop_settlement = a.hold().stop_settlement_m();
    h.reference_z = placement_z_;
    // a loading rate: the target rises linearly over the ramp's time, then the hold rule as usual
    if (a.hold().ramp_time_s() > 0) h.ramp_steps = std::max(1L, std::lround(a.hold().ramp_time_s() / model_->dt));
    max_chunks_ = h.max_chunks;
    const double target = model_->foundation.force_of_pressure(a.load_kpa() * 1e3);
    const dem::HoldOutcome o = dem::hold_load(*model_, *state_, *ws_, target, h, [&](int chunk, const dem::HoldOutcome&) {
      between_chunks("holding", dem::quietness(*model_, *state_), chunk, h.max_chunks);
      return !shutdown_;
    });
    if (shutdown_) throw Busy();
    holding_index_.reset();
    const dem::Quietness q = dem::quietness(*model_, *state_);
    out.set_index(a.index());
    out.set_load_kpa(a.load_kpa());
    out.set_converged(o.converged);
    out.set_stopped(o.stopped);
    out.set_chunks(static_cast<std::uint32_t>(o.chunks));
    out.set_steps(static_cast<std::uint64_t>(o.steps));
    out.set_foundation_z_m(state_->foundation.z);
    out.set_settlement_m(placement_z_ - state_->foundation.z);
    out.set_last_chunk_move_m(o.last_move);
    out.set_first_chunk_move_m(o.first_move);
    out.set_half_settle_chunks(o.half_chunks);
    for (double d : o.drop) out.add_drop_m(d);
    out.set_chunk_time_s(static_cast<double>(h.chunk_steps) * model_->dt);
    out.set_force_ratio(o.force_ratio);
    out.set_kinetic_energy_j(q.kinetic_energy);
    out.set_unbalanced_ratio(q.unbalanced_ratio);
    out.set_contacts(q.contacts);
    out.set_wall_time_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    out.set_step_end(static_cast<std::uint64_t>(state_->step));
    out.set_sim_time_end(state_->time);
    applied_[a.index()] = out;
    if (a.index() == 0) reference_.assign(state_->x.data(), state_->x.data() + 3 * state_->n);
    phase_ = "loaded";
    // the load step's snapshot, for the analyzer and monitors
    publish_snapshot(static_cast<int>(a.index()), a.load_kpa(), "load_step");
    if (controller_lost_ && !opt_.lost_checkpoint.empty()) lost_checkpoint();
  }

  void checkpoint(const std::string& path, pb::CheckpointWritten& out) {
    need_prepared("checkpoint");
    dem::write_checkpoint(*model_, *state_, path);
    pb::SolverCheckpointMeta meta;
    meta.set_schema_version(bus::kSchemaVersion);
    meta.set_run_id(stamp_.run_id());
    for (const auto& [k, v] : applied_) *meta.add_applied() = v;
    meta.mutable_reference_position()->Add(reference_.begin(), reference_.end());
    meta.set_placement_z_m(placement_z_);
    meta.set_step(static_cast<std::uint64_t>(state_->step));
    meta.set_next_frame_id(last_frame_id_ + 1);
    meta.set_scenario_text(sc_->text);
    write_atomic(path + ".meta", meta.SerializeAsString());
    out.set_path(path);
    out.set_step(static_cast<std::uint64_t>(state_->step));
    out.set_load_index(static_cast<std::uint32_t>(applied_.size()));
  }

  void restore(const std::string& path, pb::Status& out) {
    need_configured("restore");
    std::ifstream f(path + ".meta", std::ios::binary);
    if (!f) throw InputError(path + ".meta: cannot open the checkpoint's service record");
    std::stringstream ss;
    ss << f.rdbuf();
    pb::SolverCheckpointMeta meta;
    if (!meta.ParseFromString(ss.str())) throw InputError(path + ".meta: not a dem-solver checkpoint record");
    if (meta.schema_version() != bus::kSchemaVersion)
      throw InputError(path + ".meta: written by schema version " + std::to_string(meta.schema_version()) +
                       ", this solver speaks " + std::to_string(bus::kSchemaVersion));
    if (meta.scenario_text() != sc_->text)
      throw InputError(path + ": the checkpoint was written for a different scenario text");
    scn::configure_foundation(*sc_, *model_);
    dem::read_checkpoint(*model_, *state_, path);
    dem::resume(*model_, *state_, *ws_);
    applied_.clear();
    for (const auto& r : meta.applied()) applied_[r.index()] = r;
    reference_.assign(meta.reference_position().begin(), meta.reference_position().end());
    placement_z_ = meta.placement_z_m();
    last_frame_id_ = meta.next_frame_id() > 0 ? meta.next_frame_id() - 1 : 0;
    prepared_ = true;
    phase_ = "restored";
    load_index_ = applied_.empty() ? -1 : static_cast<int>(applied_.rbegin()->first);
    if (load_index_ >= 0) load_kPa_ = applied_.rbegin()->second.load_kpa();
    fill_status(out);
    bus::log_info("restored " + path + " at step " + std::to_string(state_->step) + " after " +
                  std::to_string(applied_.size()) + " load steps");
  }

  void lost_checkpoint() {
    try {
      pb::CheckpointWritten w;
      checkpoint(opt_.lost_checkpoint, w);
      bus::log_warn("controller lost: checkpoint written to " + opt_.lost_checkpoint + " at step " + std::to_string(w.step()));
    } catch (const std::exception& e) {
      bus::log_error(std::string("controller lost and the checkpoint failed: ") + e.what());
    }
  }

  void fill_status(pb::Status& s) const {
    s.set_phase(phase_);
    s.set_loads_applied(static_cast<int>(applied_.size()));
    s.set_step(state_ ? static_cast<std::uint64_t>(state_->step) : 0);
  }

  // ---------------------------------------------------------------- data
  void between_chunks(const std::string& phase, const dem::Quietness& q, int chunk, int max_chunks) {
    const auto now = std::chrono::steady_clock::now();
    const double dt = std::chrono::duration<double>(now - rate_t0_).count();
    double rate = 0;
    if (dt > 0) rate = static_cast<double>(state_->step - rate_step0_) / dt;
    rate_t0_ = now;
    rate_step0_ = state_->step;
    pb::Envelope e;
    pb::Progress* p = e.mutable_progress();
    p->set_phase(phase);
    p->set_load_index(load_index_);
    p->set_loads_total(loads_total_);
    p->set_load_kpa(load_kPa_);
    const bool placed = model_->foundation.enabled;
    p->set_settlement_m(placed ? placement_z_ - state_->foundation.z : 0.0);
    p->set_foundation_z_m(placed ? state_->foundation.z : 0.0);
    p->set_foundation_velocity(placed ? state_->foundation.vz : 0.0);
    p->set_kinetic_energy_j(q.kinetic_energy);
    p->set_unbalanced_ratio(q.unbalanced_ratio);
    p->set_contacts(q.contacts);
    p->set_steps_per_s(rate);
    p->set_chunk(static_cast<std::uint32_t>(chunk));
    p->set_max_chunks(static_cast<std::uint32_t>(max_chunks));
    publish("progress", e);
    if (snapshot_every_ > 0 && prepared_ && state_->step - last_periodic_ >= static_cast<long>(snapshot_every_)) {
      last_periodic_ = state_->step;
      publish_snapshot(load_index_, load_kPa_, "periodic");
    }
    // keep the control socket alive during a long command
    while (bus::poll_in({&control_}, std::chrono::milliseconds(0))[0]) service_one(/*busy=*/true);
    tick();
    rate_t0_ = std::chrono::steady_clock::now();  // the rate counts stepping time only
  }

  void tick() {
    const std::int64_t now = bus::now_ms();
    if (now - last_heartbeat_ms_ >= opt_.heartbeat_ms) {
      last_heartbeat_ms_ = now;
      pb::Envelope e;
      e.mutable_heartbeat()->set_state(phase_ == "holding" || phase_ == "preparing" ? "busy" : "alive");
      e.mutable_heartbeat()->set_uptime_ms(static_cast<std::uint64_t>(now - started_ms_));
      publish("heartbeat", e);
    }
    if (!controller_.empty() && !controller_lost_ && now - controller_seen_ms_ > opt_.controller_timeout_ms) {
      // a message waiting on the control socket is the controller's (its heartbeats during a long
      // command, read only between chunks): it is not silent, only unread. Without this look every
      // prepare of the reduced box, whose 2,000-step settling chunks take over 5 s on a busy machine,
      // logged the controller lost and back again every 5 s.
      if (bus::poll_in({&control_}, std::chrono::milliseconds(0))[0]) {
        controller_seen_ms_ = now;
        return;
      }
      controller_lost_ = true;
      bus::log_warn("the load-controller has been silent for " + std::to_string((now - controller_seen_ms_) / 1000) + " s");
      publish_event("warning", "load-controller lost");
      if (!opt_.lost_checkpoint.empty() && prepared_ && phase_ != "holding") lost_checkpoint();
    }
  }

  bool orphaned() const {
    if (controller_.empty()) return bus::now_ms() - started_ms_ > opt_.orphan_exit_ms;
    return controller_lost_ && bus::now_ms() - controller_seen_ms_ > opt_.orphan_exit_ms;
  }

  std::vector<std::string> snapshot_frames(int load_index, double load_kPa, const std::string& tag) {
    FrameInfo info;
    info.frame_id = ++last_frame_id_;
    info.load_index = load_index;
    info.load_kPa = load_kPa;
    info.tag = tag;
    info.settlement_m = model_->foundation.enabled ? placement_z_ - state_->foundation.z : 0.0;
    info.box_width = sc_->box.width;
    info.box_thickness = sc_->box.thickness;
    info.reference_position = &reference_;
    for (int k = 0; k < model_->materials.size(); ++k) info.material_names.push_back(model_->materials.material(k).name);
    pb::Envelope pe;
    std::vector<pb::ContactChunk> chunks;
    build_snapshot(*model_, *state_, *ws_, info, *pe.mutable_particles(), chunks);
    std::vector<std::string> frames;
    stamp_.stamp(pe, static_cast<std::uint64_t>(state_->step), state_->time);
    frames.push_back(bus::encode(pe));
    for (auto& c : chunks) {
      pb::Envelope ce;
      *ce.mutable_contacts() = std::move(c);
      stamp_.stamp(ce, static_cast<std::uint64_t>(state_->step), state_->time);
      frames.push_back(bus::encode(ce));
    }
    return frames;
  }

  void publish_snapshot(int load_index, double load_kPa, const std::string& tag) {
    cached_frames_ = snapshot_frames(load_index, load_kPa, tag);
    cached_step_ = state_->step;
    cached_frame_id_ = last_frame_id_;
    std::vector<std::string> frames;
    frames.reserve(cached_frames_.size() + 1);
    frames.push_back("snapshot");
    frames.insert(frames.end(), cached_frames_.begin(), cached_frames_.end());
    if (!bus::send_frames(data_, frames, true)) ++dropped_;
  }

  void publish(const std::string& topic, pb::Envelope& e) {
    stamp_.stamp(e, state_ ? static_cast<std::uint64_t>(state_->step) : 0, state_ ? state_->time : 0.0);
    if (!bus::send_frames(data_, {topic, bus::encode(e)}, true)) ++dropped_;
  }

  void publish_event(const std::string& level, const std::string& text) {
    pb::Envelope e;
    e.mutable_event()->set_level(level);
    e.mutable_event()->set_text(text);
    publish("event", e);
  }

  void send_to(const std::string& peer, pb::Envelope& e, const std::vector<std::string>& extra = {}) {
    stamp_.stamp(e, state_ ? static_cast<std::uint64_t>(state_->step) : 0, state_ ? state_->time : 0.0);
    std::vector<std::string> frames{peer, bus::encode(e)};
    frames.insert(frames.end(), extra.begin(), extra.end());
    bus::send_frames(control_, frames, true);
  }

  SolverOptions opt_;
  zmq::context_t ctx_;
  std::unique_ptr<bus::ZapHandler> zap_;  // before the sockets: destroyed after them, before the context
  zmq::socket_t control_, data_;
  bus::Stamper stamp_;
  std::string control_ep_, data_ep_;
  std::unique_ptr<scn::Scenario> sc_;
  std::unique_ptr<dem::Model> model_;
  std::unique_ptr<dem::State> state_;
  std::unique_ptr<dem::Workspace> ws_;
  bool prepared_ = false, shutdown_ = false, controller_lost_ = false;
  std::string phase_ = "idle", controller_, reply_peer_;
  std::map<std::uint32_t, pb::LoadResult> applied_;
  std::vector<double> reference_;
  double placement_z_ = 0, load_kPa_ = 0;
  int load_index_ = -1, max_chunks_ = 0;
  int loads_total_ = 0;            // the loading program's length, as the controller last said
  std::optional<int> holding_index_;
  std::uint32_t snapshot_every_ = 0;
  long last_periodic_ = 0;
  std::uint64_t last_frame_id_ = 0, rejected_ = 0, dropped_ = 0, cached_frame_id_ = 0;
  std::vector<std::string> cached_frames_;  // encoded envelopes of the last snapshot
  long cached_step_ = -1;
  std::int64_t started_ms_ = 0, last_heartbeat_ms_ = 0, controller_seen_ms_ = 0;
  std::chrono::steady_clock::time_point rate_t0_ = std::chrono::steady_clock::now();
  long rate_step0_ = 0;
};

}  // namespace

int run_solver(const SolverOptions& opt) {
  bus::set_log_name("dem-solver");
  Service s(opt);
  return s.run();
}

}  // namespace demlab::solver
