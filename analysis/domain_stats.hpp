// Statistics over a domain of interest (a burst's inner or outer box, or everything): the
// weighted averages of per-loop quantities (4.3, 4.4), loop density per order, and the sliding
// index (2.31) of the contacts.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "analysis/loops.hpp"
#include "analysis/meso.hpp"
#include "dem/contacts.hpp"
#include "dem/simulation.hpp"

namespace mesogran::analysis {

// A domain of interest: an axis-aligned box (loops by centroid, contacts by contact point).
struct Domain {
  double x0 = -1e300, x1 = 1e300, y0 = -1e300, y1 = 1e300;
  bool contains(const Eigen::Vector2d& p) const {
    return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1;
  }
  static Domain all() { return {}; }
};

// (4.3): sum of p_l^eff |Omega_l| over the loops in d, over the sum of their areas.
double weighted_porosity(const LoopMeasures& m, const Domain& d, bool effective = true);
// (4.4): area-weighted mean of per-loop values over the loops in d with the given weights
// (|Omega_l| for the grain-averaged W2, |V^struct| for Weber and Bagi).
double weighted_mean(const std::vector<double>& value, const std::vector<double>& weight,
                     const LoopMeasures& m, const Domain& d);
// Loops per order and per m^2 in d: L3, L4, L5, L6+ and all.
std::array<double, 5> loop_density(const LoopSet& loops, const LoopMeasures& m, const Domain& d);

// Sliding index (2.31) |Ft| / (mu Fn) of every frictional contact, with its contact point.
struct SlidingIndices {
  std::vector<Eigen::Vector2d> point; // m
  std::vector<double> value;
  std::vector<std::size_t> contact; // its index in the ContactList
};
SlidingIndices sliding_indices(const dem::Simulation& sim, const dem::ContactList& contacts);

// Sliding index (2.31) |Ft| / (mu Fn) of every contact whose contact point lies in d,
// as a histogram of `bins` equal bins over [0, 1] (normalised to a probability density).
std::vector<double> sliding_index_pdf(const dem::Simulation& sim, const dem::ContactList& contacts,
                                      const Domain& d, int bins);

} // namespace mesogran::analysis
