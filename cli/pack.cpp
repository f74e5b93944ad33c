// `demlab pack SCENARIO [--out DIR] [--threads T]`: builds the scenario's packing and reports it.
//  1. grains on the insertion lattice (or imported from a LIGGGHTS dump), settled under gravity until quiet;
//  2. report: surface height, porosity, coordination number (the paper: 16.8 cm, about 42 %);
//  3. surcharge dead load beside the footprint, relaxation, foundation placed on the surface.
#include "cli/cli.hpp"
#include "scenario/pack_job.hpp"

namespace demlab::cli {

int cmd_pack(const Args& args) {
  const std::string path = args.positional(0, "SCENARIO.toml");
  scn::Scenario sc = scn::load_scenario(path);
  const std::filesystem::path out = args.option("--out", sc.output_dir);
  const int threads = static_cast<int>(args.integer("--threads", sc.threads));
  args.reject_unknown();
  scn::PackOptions o;
  o.path = path;
  o.sc = sc;
  o.out = out;
  o.threads = threads;
  return scn::run_pack(o);
}

}  // namespace demlab::cli
