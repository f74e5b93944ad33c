#include "scenario/pack_job.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <omp.h>

#include "core/checkpoint.hpp"
#include "core/measures.hpp"
#include "core/packing.hpp"
#include "core/step.hpp"
#include "scenario/prepare.hpp"
#include "scenario/scenario.hpp"
#include "util/errors.hpp"
#include "util/files.hpp"
#include "util/json.hpp"

namespace demlab::scn {


namespace {
void bed_json(JsonWriter& j, const dem::BedReport& b) {
  j.begin_object();
  j.field("grains", b.grains);
  j.field("surface_height_m", b.surface_height);
  j.field("surface_min_m", b.surface_min);
  j.field("surface_max_m", b.surface_max);
  j.field("porosity_bulk", b.porosity_bulk);
  j.field("porosity_interior", b.porosity_interior);
  j.field("coordination", b.coordination);
  j.field("coordination_mechanical", b.coordination_mech);
  j.field("mean_diameter_m", b.mean_diameter);
  j.end_object();
}

void warnings_json(JsonWriter& j, const dem::Warnings& w) {
  j.begin_object();
  j.field("excess_overlap", static_cast<long long>(w.excess_overlap));
  j.field("excess_overlap_first_id", w.excess_overlap_first);
  j.field("max_overlap_ratio", w.max_overlap_ratio);
  j.field("left_box", static_cast<long long>(w.left_box));
  j.field("left_box_first_id", w.left_box_first);
  j.field("non_finite", static_cast<long long>(w.non_finite));
  j.field("non_finite_first_id", w.non_finite_first);
  j.field("inside_foundation", static_cast<long long>(w.inside_foundation));
  j.end_object();
}
}  // namespace

int run_pack(const PackOptions& o) {
  const std::string path = o.path;
  scn::Scenario sc = o.sc;
  const std::filesystem::path out = o.out;
  const int threads = o.threads;

  std::vector<std::string> notes;
  dem::Model model = scn::build_model(sc, &notes);
  dem::State state;
  scn::create_grains(sc, model, state, &notes);
  for (const auto& n : notes) std::fprintf(stderr, "demlab: warning: %s\n", n.c_str());
  std::filesystem::create_directories(out);
  write_atomic(out / "scenario.toml", sc.text);

  dem::Workspace ws;
  dem::set_threads(ws, threads);
  const auto t0 = std::chrono::steady_clock::now();
  std::printf("demlab pack: %s: %d grains, box %.3g x %.3g m, dt %.4g s, %d thread(s)\n", sc.name.c_str(), state.n,
              sc.box.width, sc.box.thickness, model.dt, threads > 0 ? threads : omp_get_max_threads());
  std::printf("%10s %10s %12s %12s %9s %12s\n", "step", "time_s", "v_rms_m/s", "KE_J", "contacts", "steps/s");
  auto last = std::chrono::steady_clock::now();
  long last_step = 0;
  const std::vector<int> type_of_material(model.materials.size(), 1);
  const scn::PrepareReport rep = scn::prepare_run(
      sc, model, state, ws,
      [&](const std::string& phase, long step, const dem::Quietness& q) {
        if (phase != "settling") return;
        const auto now = std::chrono::steady_clock::now();
        const double rate = (step - last_step) / std::chrono::duration<double>(now - last).count();
        last = now;
        last_step = step;
        std::printf("%10ld %10.4f %12.4e %12.4e %9d %12.0f\n", step, state.time, q.v_rms, q.kinetic_energy, q.contacts, rate);
        std::fflush(stdout);
      },
      [&](const dem::State& settled) {
        dem::export_liggghts_dump(settled, (out / "settled.dump").string(), type_of_material);
      });
  const dem::SettleReport& settle = rep.settle;
  const dem::BedReport& bed = rep.bed;
  const scn::SurchargeReport& sur = rep.surcharge;
  const long relax = rep.surcharge_steps;
  std::printf("settled: %s after %ld steps (%.1f s wall), v_rms %.3g m/s\n", settle.settled ? "yes" : "NO (max_chunks reached)",
              settle.steps, settle.wall_seconds, settle.v_rms);
  std::printf("bed: surface %.4f m (columns %.4f-%.4f), porosity %.3f bulk / %.3f interior, coordination %.2f (%.2f without rattlers)\n",
              bed.surface_height, bed.surface_min, bed.surface_max, bed.porosity_bulk, bed.porosity_interior,
              bed.coordination, bed.coordination_mech);
  if (sc.foundation.enabled && sc.surcharge.mode == "beads")
    std::printf("surcharge: %d + %d steel beads (d = %.3g m) poured and settled in %ld steps (%s); foundation B = %.3g m, base at z = %.5f m\n",
                sur.left, sur.right, sc.surcharge.bead_diameter, relax, rep.surcharge_quiet ? "quiet" : "NOT quiet",
                sc.foundation.width, state.foundation.z);
  else if (sc.foundation.enabled)
    std::printf("surcharge: %d + %d grains, %.4g / %.4g N each; foundation B = %.3g m placed at z = %.5f m\n", sur.left,
                sur.right, sur.force_per_grain_left, sur.force_per_grain_right, sc.foundation.width, state.foundation.z);
  dem::write_checkpoint(model, state, (out / "prepared.ckpt").string());
  dem::export_liggghts_dump(state, (out / "prepared.dump").string(), type_of_material);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  JsonWriter j;
  j.begin_object();
  j.field("scenario", sc.name);
  j.field("scenario_file", path);
  j.field("grains", state.n);
  j.field("seed", static_cast<long long>(sc.seed));
  j.field("time_step_s", model.dt);
  j.key("settle").begin_object();
  j.field("settled", settle.settled);
  j.field("steps", settle.steps);
  j.field("v_rms_m_per_s", settle.v_rms);
  j.field("wall_time_s", settle.wall_seconds);
  j.end_object();
  j.key("bed");
  bed_json(j, bed);
  j.key("surcharge").begin_object();
  j.field("mode", sc.surcharge.mode);
  j.field("grains_left", sur.left);
  j.field("grains_right", sur.right);
  j.field("force_per_grain_left_N", sur.force_per_grain_left);
  j.field("force_per_grain_right_N", sur.force_per_grain_right);
  j.field("relax_steps", relax);
  j.end_object();
  if (sc.foundation.enabled) j.field("foundation_base_z_m", state.foundation.z);
  j.key("warnings");
  warnings_json(j, state.warnings);
  j.field("neighbor_builds", static_cast<long long>(state.neighbor_builds));
  j.field("wall_time_s", wall);
  j.end_object();
  write_atomic(out / "packing.json", j.str() + "\n");
  std::printf("wrote %s/{scenario.toml,settled.dump,prepared.dump,prepared.ckpt,packing.json} in %.1f s\n",
              out.string().c_str(), wall);
  if (state.warnings.any())
    std::fprintf(stderr, "demlab: warning: numerical trouble counted (see packing.json \"warnings\")\n");
  return settle.settled ? 0 : 3;
}

}  // namespace demlab::scn
