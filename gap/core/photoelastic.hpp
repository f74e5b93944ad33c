// Photoelastic observations for the gap diagnosis (docs/gap.md, "Photoelastic images"): a dark-field
// circular-polariscope image of the box at a named load, and the share of the image's G² (gradient
// squared, science.md §2.4) that lies in each region of the box. A share depends neither on the light's
// intensity nor on the camera's gain, so a photograph and a synthetic image are compared without a
// G²-to-force calibration; only the grains' fringe value is needed, to synthesise the run's image.
// The run's image is synthesised from its snapshot at that load (science.md §2.1–2.3): each grain's
// in-plane stress difference from its contacts, I = sin²(π (σ1 − σ2) c / f_σ) with c = √(1 − r²/R²)
// the sphere's chord through the pixel over its diameter, and at each pixel the grain whose surface is
// nearest the camera (the front pane, y = 0).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/fields.hpp"

namespace demlab::gap {

struct PhotoelasticImage : FieldGrid {
  double pixel_mm = 0;          // the pixels' size (the spacing of x_mm and depth_mm)
  double fringe_kPa = 0;        // f_σ: the stress difference σ1 − σ2 of one fringe through a grain's diameter
  double sigma_share = 0;       // one measurement σ for every region's share [1] (0: none given)
  double intensity_noise = 0;   // the pixels' noise σ_I as a fraction of a fringe's peak intensity (0: none given)
  Eigen::MatrixXd intensity;    // nz x nx, any scale; NaN where masked (the foundation, outside the bed)
  Eigen::MatrixXd g2;           // its gradient squared (g2_map)
};

// Reads every group of /photoelastic in an observation's fields.h5: attributes load_kPa,
// foundation_width_mm, fringe_kPa and optionally sigma_share and intensity_noise; datasets x_mm (nx), depth_mm (nz), both
// evenly spaced by the same pixel size, and intensity (nz x nx, NaN where masked). Empty when the file
// has no /photoelastic; InputError naming the file, group and dataset or attribute at fault.
std::vector<std::shared_ptr<const PhotoelasticImage>> read_photoelastic_images(const std::string& file);

// The grains at a load step, in the image's frame [mm]: x from the foundation's centre line, depth
// below its base at the first load step, y from the front pane; and σ1 − σ2 in the x-z plane [kPa], from
// the particle stress σ = (1/V) Σ f ⊗ l over the grain's contacts (walls and foundation included).
struct GrainStresses {
  std::vector<double> x_mm, depth_mm, y_mm, radius_mm, dsigma_kPa;
  double load_kPa = 0, foundation_width_mm = 0, box_width_mm = 0;
};
// From a results file's snapshot at a load (pick_snapshot's rule). InputError naming the file and group.
GrainStresses read_grain_stresses(const std::string& results_h5, double load_kPa);

// The synthetic dark-field image on a pixel grid (centres x_mm, depth_mm, evenly spaced): 0 where no
// grain is, values in [0, 1].
Eigen::MatrixXd synthesize_image(const GrainStresses& g, const std::vector<double>& x_mm, const std::vector<double>& depth_mm,
                                 double fringe_kPa);

// G² per pixel (science.md §2.4, the four central differences of the 8-neighbourhood); NaN where the
// pixel or one of its 8 neighbours has no value, and on the border.
Eigen::MatrixXd g2_map(const Eigen::MatrixXd& image);

// The share of a G² map's sum that lies in a region: the sum over the region's pixels with a value
// divided by the sum over all pixels with a value (and, with `only_where`, a value there too); 0 when
// the total is 0. `pixels` gets the region's count.
double g2_share(const Eigen::MatrixXd& g2, const FieldGrid& grid, const Region& region, const Eigen::MatrixXd* only_where = nullptr,
                int* pixels = nullptr);

// A run's G² map on an observation's pixels: its image at the observation's load and fringe value, plus
// the G² that the observation's pixel noise adds in expectation (0.375 σ_I² per pixel, for independent
// Gaussian errors), so that a noisy image and a noise-free synthesis are compared like with like.
Eigen::MatrixXd run_g2_map(const std::string& results_h5, const PhotoelasticImage& like);

// The fringe value at which the strongest 1 % of the grains (the 99th percentile of σ1 − σ2) show one
// fringe through their centre: how `demlab gap fields --fringe-kPa auto` and the selftest choose it.
double auto_fringe_kPa(const GrainStresses& g);

}  // namespace demlab::gap
