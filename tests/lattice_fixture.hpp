// An 8 x 6 hex lattice of slightly overlapping discs (spacing 1.99 r), shared by the meso and burst
// tests.
#pragma once

#include "dem/packing.hpp"
#include "dem/simulation.hpp"

namespace mesogran::test_fixtures {

struct Lattice {
  dem::Simulation sim;
  double r = 1e-3, a = 1.99e-3;
  Lattice() {
    dem::make_hex_lattice(sim, 8, 6, r, a, 3000, dem::MassModel::kSphere);
    sim.thickness = 2e-3;
    sim.initialize(1.0);
  }
};

} // namespace mesogran::test_fixtures
