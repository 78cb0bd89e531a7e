// Love-Weber stress per grain and its averages over horizontal layers (thesis Eq. 5.3).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "dem/contacts.hpp"
#include "dem/simulation.hpp"

namespace mesogran::analysis {

// sigma_p V_p = sum_c F_c (x) l_pc over the contacts of each grain (compression positive;
// row: force component, column: lever component), N m. Over all grains of a cell without
// walls it sums to the Love-Weber fabric sum f (x) l of the pair contacts.
std::vector<Eigen::Matrix2d> grain_stress_moments(const dem::Simulation& sim,
                                                  const dem::ContactList& contacts);

// In-plane principal invariants (3.1, 3.3): p = (s1 + s2) / 2, q = s1 - s2 >= 0.
struct StressInvariants {
  double p = 0, q = 0;
};
StressInvariants invariants(const Eigen::Matrix2d& sigma);

struct LayerStress {
  double y0 = 0, y1 = 0;                           // m, bounds of the layer
  int grains = 0;                                  // grains whose centre lies in it
  Eigen::Matrix2d sigma = Eigen::Matrix2d::Zero(); // Pa (5.3)
};

// (5.3) over n equal layers between y0 and y1 spanning width (m): sum of sigma_p V_p of the
// grains whose centre lies in the layer, over the layer volume width x height x thickness.
// Grains with every DOF blocked (fixed to the bottom) are left out, as in the thesis.
std::vector<LayerStress> layer_stresses(const dem::Simulation& sim,
                                        const std::vector<Eigen::Matrix2d>& moments, double y0,
                                        double y1, double width, int n);

} // namespace mesogran::analysis
