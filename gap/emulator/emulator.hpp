// The emulator of a response library (docs/gap-library.md): per candidate, the seed-mean response of
// every row of an observation as a function of the candidate's magnitude, with its uncertainty, built
// from the library's runs on common packing seeds.
//
// At each magnitude the library ran (a node), the response is the mean over the seeds of the paired
// difference d_s = y_s(eta) - y_s(baseline), so each packing's own departure cancels; the prediction is
// the baseline's seed mean plus that response, interpolated between the nodes shape-preservingly
// (pchip.hpp). Its variance is the baseline mean's (C_0 / n_0) plus the mean response's (the paired
// differences' shrunk covariance / n at the node, linear between nodes). The covariance of one
// packing's rows about the mean (what an observation of one packing scatters by) is the shrunk sample
// covariance of the node's runs, linear between nodes: an effect may change the scatter too (a liquid
// or creep lengthens the holds, and their spread).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/gap.hpp"

namespace demlab::gap::emulator {

// One run's values of the observation's rows: `candidate` is "baseline" or a catalogue name.
struct Sample {
  std::string candidate = "baseline";
  double magnitude = 0;
  int seed = 0;
  Eigen::VectorXd rows;
};

struct Prediction {
  Eigen::VectorXd mean;       // the seed mean of the rows
  Eigen::MatrixXd packing;    // the covariance of one packing's rows about it
  Eigen::MatrixXd emulator;   // the covariance of the mean itself (finitely many seeds)
  int packing_dof = 0;        // the degrees of freedom the packing covariance was estimated with (seeds - 1)
};

class Emulator {
 public:
  // Throws InputError when the baseline has fewer than 2 seeds, or a sample's rows differ in length.
  // Candidates of the catalogue without a run are left out (candidates()).
  Emulator(const std::vector<Candidate>& catalogue, const std::vector<Sample>& samples);

  const std::vector<Candidate>& candidates() const { return cands_; }
  int baseline_seeds() const { return n0_; }
  Eigen::Index rows() const { return base_mean_.size(); }
  Prediction baseline() const;
  // candidate `c` (an index into candidates()) at magnitude eta; held at the outermost node beyond it
  Prediction at(std::size_t c, double eta) const;
  // the magnitudes candidate c has runs at, its baseline value included, ascending
  std::vector<double> nodes(std::size_t c) const;
  // the span [first, last node] of candidate c: where the emulator interpolates and does not extrapolate
  std::pair<double, double> span(std::size_t c) const;
  // the seeds run at each node of candidate c (the baseline's at its baseline value)
  std::vector<int> seeds_at(std::size_t c) const;

 private:
  struct Node {
    double eta = 0;
    int seeds = 0;
    Eigen::VectorXd d_mean;    // mean paired difference from the baseline
    Eigen::MatrixXd d_cov;     // its shrunk covariance over the seeds (one seed's, not the mean's)
    Eigen::MatrixXd packing;   // the shrunk covariance of the node's runs
  };
  std::vector<Candidate> cands_;
  std::vector<std::vector<Node>> nodes_;   // per candidate, ascending, the baseline node included
  Eigen::VectorXd base_mean_;
  Eigen::MatrixXd base_cov_;
  int n0_ = 0;
};

}  // namespace demlab::gap::emulator
