// `demlab bench-cosim [--grains N] [--threads T] [--repeat R]`: what the co-simulation costs on top of
// the engine, on the settled LIGGGHTS bed (as `demlab bench`):
//   1. snapshot: building the particle frame + contact chunks, encoding, decoding (ms, MB);
//   2. analyzer: particle stress + Peters chains + statistics per snapshot (ms);
//   3. solver overhead: steps in hold chunks of 250 with what dem-solver does between chunks
//      (quietness, a progress message published on a PUB socket with a live subscriber) and a
//      snapshot published every `load step` (every 10 chunks) or every 500 steps, against bare steps;
//      the variants alternate R times and the medians are compared.
// Prints figures; never asserts timings.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "benchmarks/beds.hpp"
#include "bus/protocol.hpp"
#include "bus/socket.hpp"
#include "cli/cli.hpp"
#include "core/chains.hpp"
#include "core/measures.hpp"
#include "core/step.hpp"
#include "service/snapshot.hpp"
#include "util/errors.hpp"
#include "util/json.hpp"

namespace demlab::cli {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::vector<std::string> encode_snapshot(const dem::Model& m, const dem::State& s, const dem::Workspace& ws, std::uint64_t id,
                                         bus::Stamper& st) {
  solver::FrameInfo info;
  info.frame_id = id;
  info.material_names = {"pdms", "wall"};
  bus::pb::Envelope pe;
  std::vector<bus::pb::ContactChunk> chunks;
  solver::build_snapshot(m, s, ws, info, *pe.mutable_particles(), chunks);
  std::vector<std::string> frames;
  st.stamp(pe);
  frames.push_back(bus::encode(pe));
  for (auto& c : chunks) {
    bus::pb::Envelope ce;
    *ce.mutable_contacts() = std::move(c);
    st.stamp(ce);
    frames.push_back(bus::encode(ce));
  }
  return frames;
}

}  // namespace

int cmd_bench_cosim(const Args& args) {
  const int grains = static_cast<int>(args.integer("--grains", 27746));
  const int threads = static_cast<int>(args.integer("--threads", 2));
  const int repeat = static_cast<int>(args.integer("--repeat", 5));
  const bool json = args.flag("--json");
  args.reject_unknown();
  if (repeat < 1 || threads < 1) throw InputError("demlab bench-cosim: --repeat and --threads must be >= 1");
  const Bed bed = pick_bed(grains);
  const double T = 0.02, W = bed.width * bed.copies;
  const dem::Model m = bench_model(W, T);
  dem::State s;
  make_bed(m, s, bed);
  dem::Workspace ws;
  dem::set_threads(ws, threads);
  dem::prepare(m, s, ws);
  dem::run(m, s, ws, 500);
  bus::Stamper st("dem-solver", "bench");

  // 1-2. snapshot and analyzer
  std::vector<double> t_build, t_decode, t_ana;
  std::size_t bytes = 0;
  int contacts = 0, chains = 0;
  for (int r = 0; r < repeat; ++r) {
    auto t0 = Clock::now();
    const std::vector<std::string> frames = encode_snapshot(m, s, ws, r + 1, st);
    t_build.push_back(ms_since(t0));
    bytes = 0;
    for (const auto& f : frames) bytes += f.size();
    t0 = Clock::now();
    bus::pb::Envelope pe;
    std::vector<bus::pb::Envelope> ce(frames.size() - 1);
    bus::decode(frames[0].data(), frames[0].size(), pe);
    for (std::size_t k = 1; k < frames.size(); ++k) bus::decode(frames[k].data(), frames[k].size(), ce[k - 1]);
    t_decode.push_back(ms_since(t0));
    t0 = Clock::now();
    ana::Frame f;
    const auto& p = pe.particles();
    f.n = p.n();
    f.id.assign(p.id().begin(), p.id().end());
    f.radius.assign(p.radius().begin(), p.radius().end());
    f.position.assign(p.position().begin(), p.position().end());
    for (const auto& e : ce) {
      const auto& c = e.contacts();
      f.ci.insert(f.ci.end(), c.i().begin(), c.i().end());
      f.cj.insert(f.cj.end(), c.j().begin(), c.j().end());
      f.force.insert(f.force.end(), c.force().begin(), c.force().end());
      f.point.insert(f.point.end(), c.point().begin(), c.point().end());
      f.normal_force.insert(f.normal_force.end(), c.normal_force().begin(), c.normal_force().end());
    }
    const ana::ChainAnalysis a = ana::analyze_chains(f);
    t_ana.push_back(ms_since(t0));
    contacts = static_cast<int>(f.ci.size());
    chains = static_cast<int>(a.chains.size());
  }

  // 3. solver overhead, variants interleaved
  zmq::context_t ctx(1);
  zmq::socket_t pub(ctx, zmq::socket_type::pub), sub(ctx, zmq::socket_type::sub);
  bus::SocketOptions po;
  po.sndhwm = 4;
  bus::configure(pub, po);
  pub.bind("inproc://bench");
  sub.set(zmq::sockopt::subscribe, "");
  sub.connect("inproc://bench");  // a subscriber that never reads: the slowest possible reader
  const long chunk = 250, chunks_per_run = 20;
  std::uint64_t frame = 100;
  auto run_variant = [&](int variant) {
    const auto t0 = Clock::now();
    long since_snapshot = 0;
    for (long c = 0; c < chunks_per_run; ++c) {
      dem::run(m, s, ws, chunk);
      if (variant == 0) continue;
      bus::pb::Envelope e;
      const dem::Quietness q = dem::quietness(m, s);
      e.mutable_progress()->set_kinetic_energy_j(q.kinetic_energy);
      e.mutable_progress()->set_unbalanced_ratio(q.unbalanced_ratio);
      e.mutable_progress()->set_contacts(q.contacts);
      st.stamp(e);
      bus::send_frames(pub, {"progress", bus::encode(e)}, true);
      since_snapshot += chunk;
      const bool snap = variant == 1 ? (c + 1) % 10 == 0 : since_snapshot >= 500;
      if (snap) {
        since_snapshot = 0;
        std::vector<std::string> frames = encode_snapshot(m, s, ws, ++frame, st);
        frames.insert(frames.begin(), "snapshot");
        bus::send_frames(pub, frames, true);
      }
    }
    return static_cast<double>(s.n) * chunk * chunks_per_run / std::chrono::duration<double>(Clock::now() - t0).count();
  };
  std::vector<double> rate[3];
  for (int r = 0; r < repeat; ++r)
    for (int v = 0; v < 3; ++v) rate[v].push_back(run_variant(v));
  const double bare = median(rate[0]), per_step = median(rate[1]), per_500 = median(rate[2]);
  if (json) {
    JsonWriter j;
    j.pretty(false);
    j.begin_object();
    j.field("grains", s.n);
    j.field("threads", threads);
    j.field("contacts", contacts);
    j.field("snapshot_mb", bytes / 1e6);
    j.field("snapshot_build_encode_ms", median(t_build));
    j.field("snapshot_decode_ms", median(t_decode));
    j.field("analyzer_ms", median(t_ana));
    j.field("chains", chains);
    j.field("bare_particle_steps_per_s", bare);
    j.field("service_snapshot_per_load_step_particle_steps_per_s", per_step);
    j.field("service_snapshot_every_500_particle_steps_per_s", per_500);
    j.end_object();
    std::printf("%s\n", j.str().c_str());
  } else {
    std::printf("demlab bench-cosim: %d grains, %d threads, %d repeats (medians)\n", s.n, threads, repeat);
    std::printf("snapshot: %d contacts, %.2f MB encoded; build + encode %.1f ms, decode %.1f ms\n", contacts, bytes / 1e6,
                median(t_build), median(t_decode));
    std::printf("analyzer: %.1f ms per snapshot (%d chains)\n", median(t_ana), chains);
    std::printf("solver: bare %.3e particle-steps/s; with progress every chunk + snapshot every load step (10 chunks) %.3e (%.1f %% slower); "
                "snapshot every 500 steps %.3e (%.1f %% slower)\n",
                bare, per_step, 100 * (1 - per_step / bare), per_500, 100 * (1 - per_500 / bare));
  }
  return 0;
}

}  // namespace demlab::cli
