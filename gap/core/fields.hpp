// Field observations for the gap diagnosis (docs/gap.md, "Field observations"): a DIC-like grid of the
// maximum shear strain since the first load step, at named loads, and its means over the regions of
// the box (under the foundation, its corners, depth bands beneath it, the sides), which become rows of
// the observable vector. The same grid is computed from a demlab run's snapshots (best-fit strain of the
// grains' displacements, science.md §3), so an observation and a run are compared cell for cell.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace demlab::h5 {
class Reader;
}

namespace demlab::gap {

// The cells (or pixels) of a field observation on the vertical mid-plane: x across the box from the
// foundation's centre line and depth below the foundation's base at the first load step.
struct FieldGrid {
  std::string file, name;              // fields.h5 and its group, for messages
  double load_kPa = 0;
  double foundation_width_mm = 0;      // B: the regions are in units of it
  std::vector<double> x_mm;            // nx cell centres
  std::vector<double> depth_mm;        // nz cell centres
};

// Reads a field group's grid, /<top>/<name>: the attributes load_kPa and foundation_width_mm (finite,
// > 0) and the datasets x_mm and depth_mm (finite, increasing, at least `min_points` each), with the
// file and the group's name. InputError naming the file, group and dataset or attribute at fault.
void read_field_grid(const h5::Reader& r, const std::string& top, const std::string& name, std::size_t min_points, FieldGrid& grid);
// The spacing of evenly spaced centres; 0 when they are not evenly spaced, or fewer than 2.
double even_spacing(const std::vector<double>& v);

// One strain field observation: e1 - e2 [%] since the first load step (when the strain's reference
// configuration was taken), on its cells.
struct StrainField : FieldGrid {
  double cell_mm = 0;                  // the cells' size: each cell's strain is fitted over the grains within 1.5 cells
  Eigen::MatrixXd strain;              // nz x nx [%]; NaN: no value in that cell
  Eigen::MatrixXd sigma;               // nz x nx [%] or empty (then sigma_percent for every cell)
  double sigma_percent = 0;
};

// Reads every group of /strain in an observation's fields.h5: attributes load_kPa,
// foundation_width_mm, cell_mm (default: the spacing of x_mm) and optionally sigma_percent; datasets
// x_mm (nx), depth_mm (nz), max_shear_strain (nz x nx, NaN for no value) and optionally sigma
// (nz x nx). InputError naming the file, group and dataset or attribute at fault.
std::vector<std::shared_ptr<const StrainField>> read_strain_fields(const std::string& file);

// The regions, by |x| and depth in units of B: under_foundation (|x| < B/2, depth 0-B), corners
// (B/2-B, 0-B/2), depth_1B_2B and depth_2B_3B (|x| < B/2), sides (B-2B, 0-B).
struct Region {
  const char* name;
  double x_from, x_to, depth_from, depth_to;   // [B]
};
const std::vector<Region>& regions();
const Region* find_region(const std::string& name);   // nullptr if unknown
// Whether the cell (iz, ix) of a grid has its centre in a region.
bool in_region(const FieldGrid& grid, const Region& region, std::size_t iz, std::size_t ix);

// The mean of a grid over the cells of `geometry` whose centres are in `region` and whose values are
// finite (and, when `only_where` is given, finite in it too); `cells` gets their count. NaN for none.
double region_mean(const Eigen::MatrixXd& grid, const FieldGrid& geometry, const Region& region,
                   const Eigen::MatrixXd* only_where = nullptr, int* cells = nullptr);
// The measurement sigma of a region mean: the rms cell sigma over sqrt(cells) (cells independent).
double region_sigma(const StrainField& f, const Region& region);

// Grains in the x-z plane: reference positions (the end of the first load step) and displacements
// since then [m], with the foundation's centre line and its base at the first load step.
struct GrainDisplacements {
  std::vector<double> ref_x, ref_z, ux, uz;
  double x_center_m = 0, base0_m = 0, foundation_width_m = 0, box_width_m = 0, load_kPa = 0;
};

// The best-fit (Cundall) maximum shear strain e1 - e2 [%] at each cell centre: the displacement
// gradient fitted by least squares over the grains whose reference position is within 1.5 cells of the
// centre in x and in depth; NaN where fewer than 6 grains are, or their spread is degenerate. An
// affine displacement field gives its own strain exactly.
Eigen::MatrixXd max_shear_strain(const GrainDisplacements& g, const std::vector<double>& x_mm,
                                 const std::vector<double>& depth_mm, double cell_mm);

// The snapshot of a results file at a load step (the last frame at that load), or its last when the
// run ended (failed) before it, and its first. InputError naming the file when it has no snapshots, or
// when the load is below the run's last but not one of its load steps.
struct SnapshotPick {
  std::string at, first;   // groups /snapshots/frame_NNNNNN
};
SnapshotPick pick_snapshot(const h5::Reader& results, double load_kPa);

// A demlab results file's grain displacements at a load: the snapshot of that load step, or its last
// when the run ended (failed) before it. InputError naming the file when it has no snapshots.
GrainDisplacements read_displacements(const std::string& results_h5, double load_kPa);

// The field of a run on an observation's cells.
Eigen::MatrixXd run_strain_field(const std::string& results_h5, const StrainField& like);

// What an observation fields.h5 written from a run holds (`demlab gap fields`).
struct FieldsSpec {
  double cell_mm = 5.0;            // the strain grids' cells
  double sigma_percent = 0.05;     // their sigma_percent, and with a noise source each cell's Gaussian error
  // photoelastic images (photoelastic.hpp) at the same loads, with the grains' fringe value [kPa], or
  // without one auto_fringe_kPa() of the run at the highest of the loads
  bool photoelastic = false;
  std::optional<double> fringe_kPa;
  double pixel_mm = 0.25;
  double intensity_noise = 0.01;   // with a noise source, each pixel's Gaussian error [of a fringe's peak, 1]
};

// Writes an observation fields.h5 from a demlab results folder: one /strain group per load (a load
// step of the run, within 1e-3 kPa), on cells across the box and down to the bed's bottom; with a
// fringe value, one /photoelastic group per load, on pixels across the box and from the foundation's
// base down; and the /chains table of the run's chain statistics at those loads (when the run has
// chain reports; no measurement error is added to them). With `noise`, each strain cell with a value
// gets a Gaussian error of sigma_percent and each pixel one of intensity_noise (a pseudo-observation's).
// InputError when a load is not one of the run's steps, or the file exists; nothing is left behind then.
void write_fields(const std::string& run_dir, const std::vector<double>& loads_kPa, const FieldsSpec& spec, const std::string& out_file,
                  std::mt19937_64* noise = nullptr);

// Force-chain statistics at named loads (fields.h5 group /chains): a dataset load_kPa (n) and one
// dataset (n) per statistic, each of chain_statistic_names(), in the analyzer's definitions
// (docs/results.md, science.md §1), with an optional <name>_sigma (n) of measurement sigmas. NaN: not
// measured at that load.
struct ChainStatistics {
  std::string file;
  std::vector<double> load_kPa;
  std::vector<std::string> names;                 // the statistics given, in chain_statistic_names() order
  std::vector<std::vector<double>> values, sigma;   // per name: one per load (sigma empty: none given)
};
// chains, mean_length, max_length, mean_orientation_deg, branching, load_share, strong_contacts,
// strong_load_share, bulb_depth_mm, bulb_half_width_mm
const std::vector<std::string>& chain_statistic_names();
// nullptr when the file has no /chains; InputError naming the dataset for an unknown or misshapen one
std::shared_ptr<const ChainStatistics> read_chain_statistics(const std::string& file);
// A run's statistic at a load: its analyzer report of that load step (its last when the run ended
// before it). InputError naming the file when it has no chain reports.
double run_chain_statistic(const std::string& results_h5, double load_kPa, const std::string& name);

}  // namespace demlab::gap
