// Every active contact of the current state with its force: what analyses (stresses per
// grain, loops, outputs) read, rebuilt from the pair list and the wall candidate lists.
#pragma once

#include <cstdint>
#include <vector>

#include "dem/simulation.hpp"

namespace mesogran::dem {

struct ContactList {
  std::vector<std::uint32_t> i; // first grain
  std::vector<std::int32_t> j;  // second grain, or -1 - w for wall w
  std::vector<double> fn, ft;   // N: normal (>= 0, repulsive, dashpot included) and tangential
  std::vector<double> nx, ny;   // unit normal from i towards j (into the wall)
  std::vector<double> ai, aj;   // m: centre of i / j to the contact point (aj = 0 for walls)
  std::vector<double> kn, kt;   // N/m: normal (2.7) and tangential (2.10) stiffness
  std::vector<double> slip;     // J: slip dissipation (3.17) since the last reset_slip
  std::size_t size() const { return i.size(); }
  // Force exerted by i on j (or on the wall): fn n + ft t, t = ez x n.
  double force_x(std::size_t c) const { return fn[c] * nx[c] - ft[c] * ny[c]; }
  double force_y(std::size_t c) const { return fn[c] * ny[c] + ft[c] * nx[c]; }
};

// Contact forces of the current positions, velocities and contact state, by the model the
// kernel uses (dashpot included when the model has one).
ContactList active_contacts(const Simulation& sim);

// Starts a new account of slip dissipation per contact: zeroes pairs.slip, Wall::slip and
// Simulation::slip_released (the ledger's total is untouched).
void reset_slip(Simulation& sim);

} // namespace mesogran::dem
