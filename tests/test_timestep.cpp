// Critical time step: the Gershgorin bound (2.26-2.27) must not exceed the true limit 2/w_max,
// computed from the eigenvalues of the assembled stiffness of a small packing, and must scale as
// 1/sqrt(kn).
#include <gtest/gtest.h>

#include <cmath>

#include "dem/packing.hpp"
#include "dem/timestep.hpp"

using namespace mesogran::dem;

// 120 grains compressed in a box to 200 kPa, neighbours current.
static void compressed_box(Simulation& sim) {
  CloudSpec spec;
  spec.count = 120;
  Box box = make_cloud(sim, spec);
  add_box_walls(sim, box, 0.0);
  sim.local_damping = 0.3;
  sim.initialize();
  compress_isotropic(sim, 2e5, 0.05, 0.05, 20000);
  build_neighbors(sim.grains, sim.walls, sim.cell, sim.pairs, sim.neighbor);
}

TEST(TimeStep, GershgorinBoundIsSafeAndNotTooPessimistic) {
  Simulation sim;
  compressed_box(sim);
  const double bound = gershgorin_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
  const double exact = exact_critical_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
  EXPECT_LE(bound, exact);
  EXPECT_GT(bound, 0.3 * exact);
}

TEST(TimeStep, GershgorinBoundStaysSafeWithTheRollingSpring) {
  Simulation sim;
  compressed_box(sim);
  const double without =
      exact_critical_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
  sim.law.rolling.coefficient = 0.1;
  sim.law.rolling.stiffness_ratio = 20; // stiff enough to matter
  const double bound = gershgorin_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
  const double exact = exact_critical_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
  EXPECT_LT(exact, without); // the rolling spring stiffens the rotations
  EXPECT_LE(bound, exact);
  EXPECT_GT(bound, 0.3 * exact);
}

TEST(TimeStep, ScalesWithInverseSquareRootOfStiffness) {
  Simulation a, b;
  CloudSpec spec;
  spec.count = 50;
  make_cloud(a, spec);
  make_cloud(b, spec);
  b.law.normal.young *= 1000;
  const double ta = pwave_timestep(a.grains, a.law.normal),
               tb = pwave_timestep(b.grains, b.law.normal);
  EXPECT_NEAR(ta / tb, std::sqrt(1000.0), 1e-9);
}
