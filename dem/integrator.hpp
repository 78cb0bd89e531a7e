// Leapfrog (velocity Verlet in half steps, Eqs. 2.21-2.25) with Cundall's non-viscous local
// damping (2.29) and per-grain blocked degrees of freedom.
#pragma once

#include <Eigen/Dense>

#include "dem/cell.hpp"
#include "dem/grains.hpp"

namespace mesogran::dem {

// What one integration pass measured.
struct IntegrationTally {
  double kinetic = 0;       // at the force time, from the mean of the two half-step velocities
  double damping = 0;       // Cundall dissipation of this step, J
  double work_gravity = 0;  // J
  double work_imposed = 0;  // J
  double sum_resultant = 0; // sum over free grains of |sum_c F_c| (numerator of 2.30)
  long free_grains = 0;
};

// Advances velocities by a half step each side of the force time and positions by dt.
// g.fx/fy/tq hold contact forces; gravity (m/s^2) and the cell's affine field are added here.
// With measure, the resultant forces of free grains are summed for Eq. 2.30.
// Above 2,048 grains the grains are advanced in fixed blocks (row_block_count) shared among
// OpenMP threads: the result is the same for any thread count.
void leapfrog(Grains& g, const Cell& cell, const Eigen::Vector2d& gravity, double local_damping,
              double dt, IntegrationTally& tally, bool measure = true, int threads = 1);

} // namespace mesogran::dem
