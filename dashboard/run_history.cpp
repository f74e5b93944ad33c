#include "dashboard/run_history.hpp"

#include <algorithm>
#include <cmath>

#include "util/json.hpp"

namespace demlab::dash {

namespace {

// A JSON number rounded to `digits` decimals: the page draws, it does not compute, and rounding keeps
// a paper-size frame (28k grains) near 0.5 MB.
std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "null";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string json_string(const std::string& s) {
  JsonWriter w;
  w.pretty(false);  // one line: an SSE data field ends at a newline
  w.value(s);
  return w.str();
}

}  // namespace

void RunHistory::note_run(const bus::pb::Envelope& e) {
  if (e.run_id().empty() || e.run_id() == run_id_) return;
  // a new run id: a fresh run (or a resumed epoch); load steps are keyed by index, so a resumed run's
  // steps overwrite the same points and the curve stays whole
  run_id_ = e.run_id();
  solver_stopping_ = false;
}

double RunHistory::relative_mm(double settlement_m) const {
  // as load_settlement.csv: settlement since the end of load step 0 (the seating step)
  const auto it = steps_.find(0);
  const double s0 = it == steps_.end() ? settlement_m : it->second.settlement_m;
  return 1e3 * (settlement_m - s0);
}

std::string RunHistory::step_json(const StepPoint& p) const {
  return "{\"index\":" + std::to_string(p.index) + ",\"load_kpa\":" + fixed(p.load_kpa, 4) + ",\"settlement_mm\":" +
         fixed(relative_mm(p.settlement_m), 5) + ",\"placement_mm\":" + fixed(1e3 * p.settlement_m, 5) +
         ",\"closed\":" + (p.closed ? "true" : "false") + ",\"closed_ms\":" + std::to_string(p.closed_ms) + "}";
}

std::string RunHistory::observe_progress(const bus::pb::Envelope& e, std::int64_t now_ms) {
  note_run(e);
  solver_seen_ms_ = progress_ms_ = now_ms;
  const auto& p = e.progress();
  last_progress_ = p;
  have_progress_ = true;
  if (p.loads_total() > 0) loads_total_ = p.loads_total();
  if (p.load_index() < 0 || p.phase() != "holding") return "{\"type\":\"status\"," + status_fields(now_ms) + "}";
  if (first_step_ms_ == 0) first_step_ms_ = now_ms;
  std::string out = "{\"type\":\"progress\"," + status_fields(now_ms);
  // a later step closes the earlier ones that no load-step frame closed (that frame was dropped)
  for (auto& [k, s] : steps_)
    if (k < p.load_index() && !s.closed) {
      s.closed = true;
      s.closed_ms = now_ms;
      out += ",\"closed\":" + step_json(s);
    }
  StepPoint& s = steps_[p.load_index()];
  const bool fresh = s.closed_ms == 0 && !s.closed && s.load_kpa == 0.0;
  s.index = p.load_index();
  s.load_kpa = p.load_kpa();
  if (!s.closed) s.settlement_m = p.settlement_m();
  if (hold_index_ != p.load_index() || fresh) {
    hold_index_ = p.load_index();
    hold_drop_m_.clear();
    // the hold's drop is counted from the previous step's end (where this hold started)
    const auto prev = steps_.find(p.load_index() - 1);
    hold_start_m_ = prev != steps_.end() ? prev->second.settlement_m : p.settlement_m();
  }
  hold_drop_m_.push_back(p.settlement_m() - hold_start_m_);
  out += ",\"step\":" + step_json(s) + ",\"hold\":{\"index\":" + std::to_string(hold_index_) + ",\"chunk\":" +
         std::to_string(p.chunk()) + ",\"drop_mm\":" + fixed(1e3 * hold_drop_m_.back(), 5) + "}}";
  return out;
}

std::string RunHistory::observe_heartbeat(const bus::pb::Envelope& e, bool from_analyzer, std::int64_t now_ms) {
  if (from_analyzer) {
    analyzer_seen_ms_ = now_ms;
    return "";
  }
  note_run(e);
  solver_seen_ms_ = now_ms;
  solver_state_ = e.heartbeat().state();
  if (solver_state_ == "stopping") solver_stopping_ = true;
  return "";
}

std::string RunHistory::observe_event(const bus::pb::Envelope& e, std::int64_t now_ms) {
  note_run(e);
  solver_seen_ms_ = now_ms;
  const std::string& text = e.event().text();
  if (text.find("load-controller lost") != std::string::npos) controller_ = "lost";
  if (text.find("shutting down") != std::string::npos) solver_stopping_ = true;
  const std::string ev = "{\"ms\":" + std::to_string(now_ms) + ",\"level\":" + json_string(e.event().level()) + ",\"text\":" + json_string(text) + "}";
  events_.push_back(ev);
  if (events_.size() > kMaxEvents) events_.erase(events_.begin());
  return "{\"type\":\"event\",\"event\":" + ev + "}";
}

std::string RunHistory::observe_frame(const bus::pb::Envelope& e, std::int64_t now_ms) {
  note_run(e);
  solver_seen_ms_ = now_ms;
  const auto& f = e.particles();
  std::string out = "{\"type\":\"frame\"";
  if (f.load_index() >= 0 && f.tag() != "periodic") {
    // the solver publishes this frame as the hold of f.load_index() ends: the step's point is final
    StepPoint& s = steps_[f.load_index()];
    s.index = f.load_index();
    s.load_kpa = f.load_kpa();
    s.settlement_m = f.settlement_m();
    if (!s.closed) s.closed_ms = now_ms;
    s.closed = true;
    out += ",\"closed\":" + step_json(s);
  }
  frame_id_ = f.frame_id();
  // particles in the x-z plane, in mm with 0.01 mm resolution; ids let chains name their particles
  std::string j = "{\"frame_id\":" + std::to_string(f.frame_id()) + ",\"load_index\":" + std::to_string(f.load_index()) +
                  ",\"box_width_mm\":" + fixed(1e3 * f.box_width_m(), 3) + ",\"foundation\":{\"x_mm\":" +
                  fixed(1e3 * f.foundation_x_center_m(), 3) + ",\"width_mm\":" + fixed(1e3 * f.foundation_width_m(), 3) +
                  ",\"z_mm\":" + fixed(1e3 * f.foundation_z_m(), 3) + "}";
  const int n = f.n();
  if (n > 0 && static_cast<std::size_t>(n) <= kMaxParticles && f.position_size() == 3 * n && f.radius_size() == n && f.id_size() == n) {
    std::string ids, xs, zs, rs;
    for (int k = 0; k < n; ++k) {
      const char* sep = k ? "," : "";
      ids += sep + std::to_string(f.id(k));
      xs += sep + fixed(1e3 * f.position(3 * k), 2);
      zs += sep + fixed(1e3 * f.position(3 * k + 2), 2);
      rs += sep + fixed(1e3 * f.radius(k), 3);
    }
    j += ",\"id\":[" + ids + "],\"x_mm\":[" + xs + "],\"z_mm\":[" + zs + "],\"r_mm\":[" + rs + "]";
  }
  j += "}";
  frame_ = j;
  return out + ",\"frame\":" + frame_ + "," + status_fields(now_ms) + "}";
}

std::string RunHistory::chain_stats_json(const ChainStats& c) const {
  return "{\"load_index\":" + std::to_string(c.load_index) + ",\"load_kpa\":" + fixed(c.load_kpa, 4) + ",\"chains\":" +
         std::to_string(c.chains) + ",\"mean_length\":" + fixed(c.mean_length, 3) + ",\"load_share\":" + fixed(c.load_share, 4) +
         ",\"bulb_depth_mm\":" + fixed(1e3 * c.bulb_depth_m, 3) + ",\"orientation_deg\":" + fixed(c.mean_orientation_deg, 2) +
         ",\"created\":" + std::to_string(c.created) + ",\"broken\":" + std::to_string(c.broken) + "}";
}

std::string RunHistory::observe_chains(const bus::pb::Envelope& e, std::int64_t now_ms) {
  analyzer_seen_ms_ = now_ms;
  const auto& r = e.chains();
  ChainStats c;
  c.load_index = r.load_index();
  c.load_kpa = r.load_kpa();
  c.chains = r.chains();
  c.mean_length = r.mean_length();
  c.load_share = r.load_share();
  c.bulb_depth_m = r.bulb_depth_m();
  c.mean_orientation_deg = r.mean_orientation_deg();
  c.created = r.chains_created();
  c.broken = r.chains_broken();
  if (c.load_index >= 0) chain_stats_[c.load_index] = c;
  // the network: chain k is ids[offsets[k] : offsets[k+1]] (CSR, as in the report)
  std::string off, ids;
  for (int k = 0; k < r.chain_offsets_size(); ++k) off += (k ? "," : "") + std::to_string(r.chain_offsets(k));
  for (int k = 0; k < r.chain_ids_size(); ++k) ids += (k ? "," : "") + std::to_string(r.chain_ids(k));
  network_ = "{\"frame_id\":" + std::to_string(r.frame_id()) + ",\"offsets\":[" + off + "],\"ids\":[" + ids + "]}";
  return "{\"type\":\"chains\",\"stats\":" + chain_stats_json(c) + ",\"network\":" + network_ + "}";
}

std::string RunHistory::observe_verdict(const Verdict& v) {
  const bool same = v.known == verdict_.known && v.complete == verdict_.complete && v.failure == verdict_.failure &&
                    v.load_before_kpa == verdict_.load_before_kpa && v.load_after_kpa == verdict_.load_after_kpa &&
                    v.error == verdict_.error;
  verdict_ = v;
  if (v.complete) controller_ = "done";
  if (same) return "";
  JsonWriter w;
  w.pretty(false);  // one line: an SSE data field ends at a newline
  w.begin_object().field("type", "verdict").key("verdict").begin_object();
  w.field("known", v.known).field("complete", v.complete).field("failure", v.failure);
  w.field("load_before_kpa", v.load_before_kpa).field("load_after_kpa", v.load_after_kpa);
  w.field("settlement_mm", v.settlement_mm).field("reason", v.reason).field("error", v.error);
  w.end_object().end_object();
  return w.str();
}

void RunHistory::seed_step(const StepPoint& p) {
  auto it = steps_.find(p.index);
  if (it != steps_.end() && it->second.closed) return;
  steps_[p.index] = p;
}

std::string RunHistory::run_state(std::int64_t now_ms) const {
  if (verdict_.complete) return "finished";
  if (solver_seen_ms_ == 0) return "waiting";
  if (solver_stopping_ && now_ms - solver_seen_ms_ > kSilentMs) return "finished";
  if (now_ms - solver_seen_ms_ > kGoneMs) return "gone";
  return "running";
}

std::string RunHistory::status_fields(std::int64_t now_ms) const {
  const auto age = [&](std::int64_t seen) { return seen == 0 ? std::string("null") : std::to_string(now_ms - seen); };
  std::string controller = controller_;
  if (controller.empty()) {
    // the controller is not on the data bus: the solver holds a load only on its command, so recent
    // holding progress says it is alive
    controller = have_progress_ && last_progress_.phase() == "holding" && now_ms - progress_ms_ < kGoneMs ? "alive" : "unknown";
  }
  int closed = 0;
  for (const auto& [k, s] : steps_) closed += s.closed ? 1 : 0;
  // ETA to the end of the loading program, an upper bound (failure usually ends the run earlier)
  double eta_s = -1;
  if (loads_total_ > 0 && closed > 0 && first_step_ms_ > 0)
    eta_s = (now_ms - first_step_ms_) / 1000.0 / closed * std::max(0, loads_total_ - closed);
  std::string s = "\"status\":{\"run_id\":" + json_string(run_id_) + ",\"state\":" + json_string(run_state(now_ms)) +
                  ",\"solver_age_ms\":" + age(solver_seen_ms_) + ",\"analyzer_age_ms\":" + age(analyzer_seen_ms_) +
                  ",\"solver_state\":" + json_string(solver_state_) + ",\"controller\":" + json_string(controller) +
                  ",\"loads_total\":" + std::to_string(loads_total_) + ",\"steps_closed\":" + std::to_string(closed) +
                  ",\"eta_s\":" + fixed(eta_s, 1);
  if (have_progress_) {
    const auto& p = last_progress_;
    s += ",\"phase\":" + json_string(p.phase()) + ",\"load_index\":" + std::to_string(p.load_index()) + ",\"load_kpa\":" +
         fixed(p.load_kpa(), 4) + ",\"chunk\":" + std::to_string(p.chunk()) + ",\"max_chunks\":" + std::to_string(p.max_chunks()) +
         ",\"steps_per_s\":" + fixed(p.steps_per_s(), 1) + ",\"contacts\":" + std::to_string(p.contacts()) +
         ",\"kinetic_energy_j\":" + fixed(p.kinetic_energy_j(), 12);
  }
  return s + "}";
}

std::string RunHistory::status_update(std::int64_t now_ms) const { return "{\"type\":\"status\"," + status_fields(now_ms) + "}"; }

std::string RunHistory::state_json(std::int64_t now_ms, std::uint64_t seq) const {
  std::string s = "{\"type\":\"state\",\"seq\":" + std::to_string(seq) + "," + status_fields(now_ms) + ",\"steps\":[";
  bool first = true;
  for (const auto& [k, p] : steps_) {
    s += (first ? "" : ",") + step_json(p);
    first = false;
  }
  s += "],\"hold\":{\"index\":" + std::to_string(hold_index_) + ",\"drop_mm\":[";
  for (std::size_t k = 0; k < hold_drop_m_.size(); ++k) s += (k ? "," : "") + fixed(1e3 * hold_drop_m_[k], 5);
  s += "]},\"chain_stats\":[";
  first = true;
  for (const auto& [k, c] : chain_stats_) {
    s += (first ? "" : ",") + chain_stats_json(c);
    first = false;
  }
  s += "],\"frame\":" + (frame_.empty() ? std::string("null") : frame_) + ",\"network\":" + (network_.empty() ? std::string("null") : network_);
  s += ",\"events\":[";
  for (std::size_t k = 0; k < events_.size(); ++k) s += (k ? "," : "") + events_[k];
  s += "]";
  JsonWriter w;
  w.pretty(false);  // one line: an SSE data field ends at a newline
  w.begin_object().field("known", verdict_.known).field("complete", verdict_.complete).field("failure", verdict_.failure);
  w.field("load_before_kpa", verdict_.load_before_kpa).field("load_after_kpa", verdict_.load_after_kpa);
  w.field("settlement_mm", verdict_.settlement_mm).field("reason", verdict_.reason).field("error", verdict_.error).end_object();
  return s + ",\"verdict\":" + w.str() + "}";
}

}  // namespace demlab::dash
