#include "library/confirm.hpp"

#include <algorithm>
#include <map>

#include <Eigen/Cholesky>

#include "emulator/shrinkage.hpp"
#include "library/observe.hpp"
#include "library/runs.hpp"
#include "util/errors.hpp"

namespace demlab::gap::library {

namespace fs = std::filesystem;

emulator::Prediction simulated_prediction(const emulator::Prediction& baseline, const std::vector<Eigen::VectorXd>& runs,
                                          const std::vector<Eigen::VectorXd>& baseline_runs) {
  const std::size_t n = runs.size();
  if (n == 0 || baseline_runs.size() != n) throw std::invalid_argument("simulated_prediction: one baseline run per run");
  std::vector<Eigen::VectorXd> d;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(baseline.mean.size());
  for (std::size_t k = 0; k < n; ++k) {
    d.push_back(runs[k] - baseline_runs[k]);
    mean += d.back();
  }
  mean /= static_cast<double>(n);
  // one run gives no spread of its own: the baseline's packing covariance stands in, as the
  // emulator does for a node of one seed
  const Eigen::MatrixXd d_cov = n >= 2 ? emulator::shrunk_covariance(d).cov : baseline.packing;
  emulator::Prediction p;
  p.mean = baseline.mean + mean;
  p.packing = n >= 2 ? emulator::shrunk_covariance(runs).cov : baseline.packing;
  p.emulator = baseline.emulator + d_cov / static_cast<double>(n);
  p.packing_dof = n >= 2 ? static_cast<int>(n) - 1 : baseline.packing_dof;
  return p;
}

namespace {

// chi2 of the simulated response against the emulated one, with both means' covariances (the
// baseline mean is common to both and cancels)
double emulator_chi2(const emulator::Prediction& sim, const emulator::Prediction& emu, const emulator::Prediction& base) {
  const Eigen::VectorXd delta = sim.mean - emu.mean;
  const Eigen::MatrixXd v = (sim.emulator - base.emulator) + (emu.emulator - base.emulator);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(v);
  return delta.dot(ldlt.solve(delta));
}

}  // namespace

Confirmation confirm(const Library& lib, const Diagnosis& d, int n, const fs::path& cache_dir, const exec::ExecConfig& exec) {
  if (d.result.cands.empty()) throw InputError("demlab gap --confirm: the library has no candidate runs to confirm");
  std::vector<int> seeds;
  for (const LibraryRun& r : lib.runs)
    if (r.point.is_baseline() && std::find(seeds.begin(), seeds.end(), r.point.seed) == seeds.end()) seeds.push_back(r.point.seed);
  std::sort(seeds.begin(), seeds.end());
  if (n < 1 || n > static_cast<int>(seeds.size()))
    throw InputError("demlab gap --confirm " + std::to_string(n) + ": allowed 1-" + std::to_string(seeds.size()) + " (the library's baseline seeds, which the runs pair with)");
  seeds.resize(static_cast<std::size_t>(n));

  Confirmation c;
  c.candidate = d.result.cands.front().name;
  c.magnitude = d.result.cands.front().best;
  c.seeds = seeds;
  const driver::Settings st = run_settings(lib);
  driver::RunCache cache(cache_dir, exec);
  for (int s : seeds) c.run_ids.push_back(cache.add(run_text(lib, st, c.candidate, c.magnitude, s), st.scenario_path));
  cache.run(c.run_ids, "confirm: " + c.candidate + " at " + toml_float(c.magnitude));

  const double first = scn::load_ladder(lib.base).front();   // the observation's first load (check_protocol)
  std::map<int, Eigen::VectorXd> base_of;
  for (const auto& s : samples_for(lib, d.features, first))
    if (s.candidate == "baseline") base_of[s.seed] = s.rows;
  std::vector<Eigen::VectorXd> runs, bases;
  for (std::size_t k = 0; k < seeds.size(); ++k) {
    LibraryRun run;
    run.id = c.run_ids[k];
    run.result = cache.result(run.id);
    c.run_seconds += run.result.wall_time_s;
    // the field rows as the library's runs have them (fields.hpp), not on the observation's cells
    if (!lib.manifest.field_loads_kPa.empty()) {
      run.fields = run_fields(cache.dir(run.id) / "run", lib.manifest.field_loads_kPa);
      run.has_fields = true;
    }
    runs.push_back(library_rows(d.features, run, first));
    bases.push_back(base_of.at(seeds[k]));
  }
  const emulator::Prediction sim = simulated_prediction(d.baseline, runs, bases);
  const inference::Likelihood held = inference::likelihood(sim, d.observed, false, true);
  c.heldout_chi2 = held.chi2;
  c.gap_after = excess_rms_z(held.chi2, d.result.n_heldout);
  c.shrink = excess_shrink(d.result.chi2_heldout_none, held.chi2, d.result.n_heldout);
  const std::size_t ci = static_cast<std::size_t>(std::find_if(d.candidates.begin(), d.candidates.end(), [&](const Candidate& x) { return x.name == c.candidate; }) -
                                                  d.candidates.begin());
  c.emulator_chi2 = emulator_chi2(sim, d.at_best.at(ci), d.baseline);
  c.rows = sim.mean.size();
  c.emulator_p = chi2_sf(c.emulator_chi2, static_cast<int>(c.rows));
  return c;
}

}  // namespace demlab::gap::library
