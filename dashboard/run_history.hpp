// The dashboard's memory of one run: everything a browser needs to draw the page, rebuilt from the
// bus messages as they arrive (and, when a results folder is given, seeded from it), so a browser that
// connects late, or reloads, gets the history so far. No sockets and no HTTP here: the bus feed calls
// observe_*() from its thread, the HTTP handlers call state_json() from theirs; the owner serialises
// the calls (Dashboard holds one mutex around both).
//
// What each message contributes:
//   progress   the current load step's point (load, settlement) and the footing's drop within the
//              current hold, one value per chunk; a progress of a later load index closes the step
//   snapshot   a load-step frame closes its step with the frame's settlement (the solver publishes it
//              as the hold ends) and gives the particles the force chains are drawn over
//   chains     the analyzer's report: statistics per load step and the chains' particle ids
//   heartbeat  liveness of the solver (data socket) and of the analyzer (chains socket)
//   event      a log line ("load-controller lost", "dem-solver shutting down")
// Every observe_*() returns the update to stream to the browsers (a JSON object with a "type"), or ""
// when nothing visible changed.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "bus/protocol.hpp"

namespace demlab::dash {

// One point of the load-settlement curve.
struct StepPoint {
  int index = 0;                 // load step, from 0
  double load_kpa = 0.0;         // foundation pressure [kPa]
  double settlement_m = 0.0;     // from the foundation's placement, as on the bus [m]
  bool closed = false;           // the hold has ended (a load-step snapshot or a later step was seen)
  std::int64_t closed_ms = 0;    // wall clock when the dashboard saw it close [ms since the epoch]
};

// One chain report's statistics (ChainReport, without the particle ids).
struct ChainStats {
  int load_index = 0;
  double load_kpa = 0.0;
  int chains = 0;
  double mean_length = 0.0;      // particles per chain
  double load_share = 0.0;       // share of the normal force carried by chain contacts [-]
  double bulb_depth_m = 0.0;     // [m]
  double mean_orientation_deg = 0.0;
  int created = 0, broken = 0;
};

// The run's end as the load-controller wrote it (summary.json), when a results folder is watched.
struct Verdict {
  bool known = false;            // a summary.json was read
  bool complete = false;         // the controller finished the run
  bool failure = false;          // bearing failure detected
  double load_before_kpa = 0.0, load_after_kpa = 0.0, settlement_mm = 0.0;
  std::string reason, error;
};

class RunHistory {
 public:
  // Liveness thresholds: the solver beats every second, the analyzer too [ms].
  static constexpr std::int64_t kSilentMs = 3000;   // "silent" after this
  static constexpr std::int64_t kGoneMs = 8000;     // "gone" after this (the page says the run is gone)
  static constexpr std::size_t kMaxEvents = 100;    // log lines kept
  static constexpr std::size_t kMaxParticles = 200000;  // frames beyond this are drawn without particles

  // now_ms: the wall clock [ms since the epoch], passed in so tests control time.
  std::string observe_progress(const bus::pb::Envelope& e, std::int64_t now_ms);
  std::string observe_heartbeat(const bus::pb::Envelope& e, bool from_analyzer, std::int64_t now_ms);
  std::string observe_event(const bus::pb::Envelope& e, std::int64_t now_ms);
  std::string observe_frame(const bus::pb::Envelope& e, std::int64_t now_ms);
  std::string observe_chains(const bus::pb::Envelope& e, std::int64_t now_ms);
  // A summary.json's verdict (results folder); "" when it did not change.
  std::string observe_verdict(const Verdict& v);
  // A closed step read from load_settlement.csv (results folder), kept unless the bus knows better.
  void seed_step(const StepPoint& p);
  // The once-a-second status line (liveness ages, run state); always an update.
  std::string status_update(std::int64_t now_ms) const;

  // Everything, for a browser that connects or reloads. `seq` is the stream position it is valid at.
  std::string state_json(std::int64_t now_ms, std::uint64_t seq) const;

  // For tests and the status line.
  const std::map<int, StepPoint>& steps() const { return steps_; }
  std::string run_state(std::int64_t now_ms) const;   // waiting | running | finished | gone
  const std::string& run_id() const { return run_id_; }

 private:
  void note_run(const bus::pb::Envelope& e);
  std::string step_json(const StepPoint& p) const;
  std::string status_fields(std::int64_t now_ms) const;
  std::string chain_stats_json(const ChainStats& c) const;
  double relative_mm(double settlement_m) const;

  std::string run_id_;
  std::map<int, StepPoint> steps_;             // by load index
  int hold_index_ = -1;                        // the hold the drops belong to
  double hold_start_m_ = 0.0;                  // settlement when that hold's first chunk was seen [m]
  std::vector<double> hold_drop_m_;            // drop since the hold began, per chunk [m]
  bus::pb::Progress last_progress_;
  bool have_progress_ = false;
  int loads_total_ = 0;
  std::int64_t first_step_ms_ = 0;             // wall clock at the first load step's first progress
  std::int64_t solver_seen_ms_ = 0, analyzer_seen_ms_ = 0, progress_ms_ = 0;
  std::string solver_state_;                   // the solver's last heartbeat state
  std::string controller_;                     // alive | lost | done | unknown
  bool solver_stopping_ = false;
  std::vector<std::string> events_;            // JSON objects
  std::map<int, ChainStats> chain_stats_;      // by load index
  // the latest load-step frame (particles in the x-z plane) and the latest chain report's chains
  std::uint64_t frame_id_ = 0;
  std::string frame_;                          // its JSON, built once
  std::string network_;                        // the last chain report's JSON (ids, offsets)
  Verdict verdict_;
};

}  // namespace demlab::dash
