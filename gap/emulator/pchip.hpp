// Shape-preserving piecewise-cubic interpolation (Fritsch & Carlson 1980, SIAM J. Numer. Anal. 17:238):
// between two nodes it never overshoots them, so a response that saturates, or bends sharply at a
// failure, is not given a wiggle no run showed, while a smooth one is followed to third order.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace demlab::gap::emulator {

// The interpolant through (x_k, y_k), each y_k a vector of rows interpolated row by row, at xq; x
// strictly increasing, at least one node. Outside [x_0, x_last] it holds the end values.
Eigen::VectorXd pchip(const std::vector<double>& x, const std::vector<Eigen::VectorXd>& y, double xq);

}  // namespace demlab::gap::emulator
