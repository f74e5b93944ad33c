#include "cli/commands.hpp"

namespace demlab::cli {

namespace {

// options several commands share, spelled once
const OptionSpec kThreads{"--threads", "T", "OpenMP threads of each solver (default: the machine's cores)"};
const OptionSpec kJobs{"-j,--jobs", "N", "runs at a time (local executor) or the job array's concurrency (Slurm)"};
const OptionSpec kExecutor{"--executor", "local|slurm", "where the runs go: a local process pool (default) or a Slurm job array"};
const OptionSpec kPartition{"--partition", "P", "the Slurm partition (with --executor slurm)"};
const OptionSpec kRetries{"--retries", "R", "times a failed run is started again (default 1)"};
const OptionSpec kNoFigures{"--no-figures", "", "skip the PNG figures of each run"};

// the diagnosis's options, which the selftest accepts too (docs/gap.md)
std::vector<OptionSpec> diagnosis_options() {
  return {
      {"--scenario", "BASE.toml", "the baseline scenario whose runs are compared with the observation"},
      {"--effects", "LIST", "candidate effects to consider, comma-separated (default: the whole catalogue)"},
      {"--holdout", "SPEC", "rows withheld from the fit, e.g. last=0.333,failure_load or shear_strain (default last=0.333)"},
      {"--seeds", "K", "packing seeds per case: the noise and the common random numbers (default 3)"},
      {"--leaders", "L", "highest-gain candidates refitted in 1-D (default 3)"},
      {"--confirm", "C", "with --scenario: best refits run on every seed to confirm (default: --leaders); with --library: C DEM runs of the best candidate at its fitted magnitude (default 0)"},
      {"--mean-steps", "M", "line-search rounds on the seed means (default 1)"},
      {"--leader-steps", "K", "refinement rounds of the leaders (default 2)"},
      {"--evaluate", "NAME=VALUE,...", "also run each named candidate at the given magnitude on every seed"},
      {"--max-kPa", "P|auto|none", "cap on the candidates' load ladder (auto: just past the observed failure)"},
      kJobs, kThreads, kExecutor, kPartition, kRetries,
      {"--out", "DIR", "the diagnosis folder: gap.json, report.html, the run cache"},
      {"--cache", "DIR", "the run cache, which diagnoses of one scenario can share (default OUT/cache)"},
  };
}

std::vector<OptionSpec> selftest_options() {
  std::vector<OptionSpec> o = diagnosis_options();
  for (auto& x : o)
    if (x.names == "--out") x.help = "the selftest folder: selftest.json and one folder per trial";
  const std::vector<OptionSpec> own = {
      {"--trials", "N", "pseudo-observations drawn, each with a hidden cause or none (default 10)"},
      {"--seed", "S", "the draw's seed (default 1)"},
      {"--only", "I,J", "run just these trials of the --trials drawn"},
      {"--noise-mm", "E", "reading noise added to each settlement [mm] (default 0.03)"},
      {"--fields", "F1,F2", "give each observation field observations at these fractions of its failure load"},
      {"--field-noise", "S", "relative noise of the field observations (default 0.05)"},
      {"--hold-course", "E", "give each observation its hold courses, each reading with this error [mm]"},
      {"--no-truth", "", "skip judging each hidden truth itself"},
      {"--library", "LIB", "draw the hidden causes off the library's grid on fresh seeds and diagnose them against it (docs/gap-library.md)"},
  };
  o.insert(o.end(), own.begin(), own.end());
  return o;
}

std::vector<CommandSpec> make_specs() {
  std::vector<OptionSpec> gap = diagnosis_options();
  gap.insert(gap.begin(), {"--observed", "OBS", "the observation folder (load_settlement.csv, failure.json, ...; docs/gap.md)"});
  gap.insert(gap.begin() + 1, {"--library", "LIB", "diagnose against this response library, in seconds and with no DEM run (docs/gap-library.md)"});
  return {
      {"demlab run",
       "demlab run SCENARIO.toml [--out DIR] [--resume] [--overwrite] [--threads T] [--transport tcp|ipc] [--curve] [--no-figures] [--quiet] [--dashboard [PORT]]",
       "the co-simulation: dem-solver, analyzer and load-controller on this machine, loaded to failure",
       {{"--out", "DIR", "the results folder (default: the scenario's [output] directory)"},
        {"--resume", "", "continue an interrupted run from its last checkpoint"},
        {"--overwrite", "", "replace an existing results folder"},
        kThreads,
        {"--transport", "tcp|ipc", "how the three processes talk: loopback TCP (default) or ipc sockets"},
        {"--snapshot-every", "K", "publish a snapshot every K load steps (default: the scenario's)"},
        {"--curve", "", "encrypt and authenticate the sockets with CURVE (fresh keys for the run)"},
        kNoFigures,
        {"--quiet", "", "print nothing but errors"},
        {"--dashboard", "PORT", "also serve the live web page on this port (a bare --dashboard: 8765; 0: any free port)"}}},
      {"demlab sweep", "demlab sweep SWEEP.toml [-j N] [--out DIR] [--executor local|slurm] [--retries R] [--threads T] [--dry-run]",
       "one demlab run per parameter set; resumable; manifest.json and aggregate.csv",
       {kJobs, {"--out", "DIR", "the sweep folder (default: the sweep's [output] directory)"}, kExecutor, kPartition, kRetries, kThreads,
        {"--dry-run", "", "list the cases and write nothing"}, kNoFigures,
        {"--run-case", "DIR", "run one prepared case folder (what a Slurm task or pool worker calls)"}}},
      {"demlab gap",
       "demlab gap --observed OBS --scenario BASE.toml [--effects LIST] [--holdout SPEC] [--seeds K] [--leaders L] [--confirm C] "
       "[--mean-steps M] [--leader-steps K] [--evaluate NAME=VALUE,...] [--max-kPa P|auto|none] [-j N] [--threads T] "
       "[--executor local|slurm] [--partition P] [--retries R] --out DIR, or demlab gap --observed OBS --library LIB [--holdout SPEC] [--confirm N] [-j N] "
       "[--threads T] [--executor local|slurm] [--cache DIR] --out DIR",
       "sim-to-real gap diagnosis: where the gap lies, which candidate effect explains it, how far it shrinks (docs/gap.md)", gap},
      {"demlab gap selftest",
       "demlab gap selftest --scenario BASE.toml [--trials N] [--seed S] [--only I,J] [--noise-mm E] [--fields F1,F2] [--field-noise S] "
       "[--hold-course E] [--max-kPa P|none] [--no-truth] [--cache DIR] [the diagnosis options of `gap`] [-j N] --out DIR",
       "blind check of the diagnosis on pseudo-observations with a hidden effect; selftest.json", selftest_options()},
      {"demlab gap library build",
       "demlab gap library build --scenario BASE.toml --out LIB [--seeds K] [--baseline-seeds B] [--candidates LIST] [-j N] [--threads T] [--executor local|slurm] "
       "[--partition P] [--retries R] [--cache DIR]",
       "the response library of a baseline scenario: the baseline on B packing seeds and every candidate at 3 magnitudes per direction on K; "
       "resumable (docs/gap-library.md)",
       {{"--scenario", "BASE.toml", "the baseline scenario"},
        {"--out", "LIB", "the library folder (manifest.json, scenario.toml, runs/)"},
        {"--seeds", "K", "packing seeds of every candidate point (default 8)"},
        {"--baseline-seeds", "B", "packing seeds of the baseline, at least K (default 3 K): the packing noise is estimated from it"},
        {"--candidates", "LIST", "only these candidates, comma-separated (default: the whole catalogue)"},
        kJobs, kThreads, kExecutor, kPartition, kRetries,
        {"--cache", "DIR", "the runs' case folders (default LIB/cache; not part of the library)"}}},
      {"demlab gap library info", "demlab gap library info LIB", "what a response library covers: scenario, physics, seeds, load cap, magnitudes, cost", {}},
      {"demlab gap library validate", "demlab gap library validate LIB [--out FILE]",
       "every library run diagnosed without its seed, and without its candidate: confusion, magnitude errors, interval coverage (validation.json)",
       {{"--out", "FILE", "where validation.json goes (default LIB/validation.json)"}}},
      {"demlab gap fields", "demlab gap fields RUN_DIR --loads P1,P2,... [--cell-mm C] [--sigma S] [--fringe-kPa F|auto] [--pixel-mm P] --out FILE.h5",
       "field observations (fields.h5: the DIC-like maximum shear strain, the chain statistics and, with --fringe-kPa, a synthetic "
       "photoelastic image at the given loads) from a demlab results folder",
       {{"--loads", "P1,P2,...", "the loads [kPa] at which to take the fields"},
        {"--cell-mm", "C", "the strain grid's cell size [mm]"},
        {"--sigma", "S", "each strain value's measurement sigma"},
        {"--fringe-kPa", "F|auto", "also a synthetic photoelastic image, F the stress difference of one fringe [kPa]"},
        {"--pixel-mm", "P", "the photoelastic image's pixel size [mm]"},
        {"--out", "FILE.h5", "the fields file to write"}}},
      {"demlab gap observations", "demlab gap observations OBS [--holdout SPEC]",
       "the rows an observation folder gives `demlab gap` (settlements, holds, fields, images, chain statistics), checked, without running anything",
       {{"--holdout", "SPEC", "show which rows this hold-out would withhold"}}},
      {"demlab plot", "demlab plot settlement|chains|photoelastic|strain|all|sweep DIR [--step K] [--fringe-kPa F] [--out FILE]",
       "figures (PNG) from a results or sweep folder",
       {{"--step", "K", "the load step to draw (default: the last before failure)"},
        {"--fringe-kPa", "F", "the photoelastic image's fringe value [kPa]"},
        {"--out", "FILE", "the figure to write (default: in DIR/figures)"}}},
      {"demlab report", "demlab report DIR [--out FILE]", "a self-contained HTML report: scenario, figures, tables, the paper's findings beside demlab's",
       {{"--out", "FILE", "the HTML file (default DIR/report.html)"}}},
      {"demlab check", "demlab check FILE...", "validate scenario and sweep files without running anything", {}},
      {"demlab keygen", "demlab keygen KEYFILE", "write a CURVE key pair (public + secret, Z85) for --curve-keys", {}},
      {"demlab monitor", "demlab monitor ENDPOINT [--chains EP] [--count N] [--timeout-s S]",
       "live view of a running dem-solver's data socket (any number of monitors, late joiners welcome)",
       {{"--chains", "EP", "also the analyzer's force-chain endpoint"},
        {"--count", "N", "stop after N messages (default: until the run ends)"},
        {"--timeout-s", "S", "stop when nothing arrives for S seconds"},
        {"--curve-keys", "KEYFILE", "this monitor's CURVE key pair (demlab keygen)"},
        {"--curve-server-key", "KEY", "the solver's public CURVE key"}}},
      {"demlab dashboard",
       "demlab dashboard --connect-data EP [--connect-chains EP] [--results DIR] [--port 8765] [--bind 127.0.0.1] [--token-file F] [--url-file F]",
       "live web page of a run: curve, hold, force chains, status (docs/dashboard.md); a token is required off 127.0.0.1",
       {{"--connect-data", "EP", "the dem-solver's data socket (`demlab run` prints it)"},
        {"--connect-chains", "EP", "the analyzer's force-chain socket"},
        {"--results", "DIR", "the run's results folder (its summary and curve so far)"},
        {"--port", "PORT", "the HTTP port (default 8765; 0: any free one)"},
        {"--bind", "ADDR", "the address to listen on (default 127.0.0.1)"},
        {"--token-file", "F", "the access token's file (required when binding off 127.0.0.1)"},
        {"--url-file", "F", "write the page's URL here once it listens"},
        {"--curve-keys", "KEYFILE", "this client's CURVE key pair"},
        {"--curve-server-key", "KEY", "the solver's public CURVE key"}}},
      {"demlab pack", "demlab pack SCENARIO.toml [--out DIR] [--threads T]",
       "build the scenario's packing (pour + settle, surcharge, foundation) and report it",
       {{"--out", "DIR", "where packing.json goes (default: the scenario's [output] directory)"}, kThreads}},
      {"demlab bench", "demlab bench [--grains N] [--threads T] [--steps S] [--repeat R] [--rolling M] [--liggghts] [--json]",
       "engine throughput on the settled paper bed (particle-steps/s, bytes per grain)",
       {{"--grains", "N", "bed size: <= 10k the 3,121 bed, <= 60k the 27,746 bed, above it 4 copies (default 27746)"},
        {"--threads", "T1,T2", "thread counts to time (default 1,2)"},
        {"--steps", "S", "timed steps per repeat (default 3000)"},
        {"--repeat", "R", "repeats per thread count; the median is reported (default 3)"},
        {"--warmup", "W", "untimed steps first (default 1000)"},
        {"--rolling", "MODEL", "the grains' rolling resistance: none (default, the reference law), cdt or epsd2 (mu_r 0.1)"},
        {"--liggghts", "", "also time LIGGGHTS on the same bed (reference law only)"},
        {"--workdir", "DIR", "LIGGGHTS's scratch folder (default /tmp/demlab-bench)"},
        {"--json", "", "print one JSON object instead of the table"}}},
      {"demlab bench-cosim", "demlab bench-cosim [--grains N] [--threads T] [--repeat R] [--json]",
       "co-simulation costs: snapshot encode/decode, analyzer time per snapshot, solver overhead",
       {{"--grains", "N", "bed size (default 27746)"}, {"--threads", "T", "solver threads (default 2)"},
        {"--repeat", "R", "repeats; the median is reported (default 5)"}, {"--json", "", "print one JSON object"}}},
      {"demlab version", "demlab version", "the version and the commit it was built from", {}},
  };
}

}  // namespace

const std::vector<CommandSpec>& command_specs() {
  static const std::vector<CommandSpec> specs = make_specs();
  return specs;
}

const CommandSpec* find_command(const std::string& name) {
  for (const CommandSpec& c : command_specs())
    if (c.name == "demlab " + name) return &c;
  return nullptr;
}

}  // namespace demlab::cli
