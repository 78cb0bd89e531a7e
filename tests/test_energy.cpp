// Energy balance Ek + Ee + Dp + Dd - W = E0 (thesis §3.1.3) in a quasi-static compression
// with friction, local damping and moving walls (servo laterals, velocity-driven top).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dem/contacts.hpp"
#include "dem/packing.hpp"

using namespace mesogran::dem;

static double balance_error(double fraction) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 300;
  make_dense_box(sim, spec, 1e5);
  sim.law.friction = 0.5;
  sim.local_damping = 0.05;
  sim.timestep.fraction = fraction;
  sim.update_timestep();
  sim.reset_energy();
  start_axial_compression(sim, 1.0); // axial strain rate 1/s
  const long steps = static_cast<long>(0.02 / sim.dt);
  for (long s = 0; s < steps; ++s)
    sim.advance(s == steps - 1);
  const auto& e = sim.energy;
  EXPECT_GT(e.plastic, 0);
  EXPECT_GT(e.damping, 0);
  EXPECT_GT(e.work_walls, 0);
  return std::fabs(e.residual()) / e.dissipated();
}

TEST(Energy, BalanceHoldsInFrictionalDampedCompression) {
  const double coarse = balance_error(0.5), fine = balance_error(0.125);
  EXPECT_LT(coarse, 0.01);
  EXPECT_LT(fine, 0.01);
  EXPECT_LT(fine, coarse); // the residual is a discretisation error: it must shrink with dt
}

// The per-contact account of slip dissipation (3.17), which the meso-analysis attributes to
// loops, adds up with the contacts that ended to the ledger's total over the same steps.
TEST(Energy, SlipPerContactAddsUpToTheLedger) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 300;
  make_dense_box(sim, spec, 1e5);
  sim.law.friction = 0.3;
  for (auto& w : sim.walls)
    w.friction = 0.2; // (the model has no wall friction: each wall has its own)
  sim.local_damping = 0.05;
  sim.update_timestep();
  start_axial_compression(sim, 2.0);
  for (int s = 0; s < 200; ++s)
    sim.advance(false);
  reset_slip(sim);
  const double before = sim.energy.plastic;
  const long steps = static_cast<long>(0.01 / sim.dt);
  for (long s = 0; s < steps; ++s)
    sim.advance(s == steps - 1);
  double held = 0;
  for (double d : sim.pairs.slip)
    held += d;
  for (const Wall& w : sim.walls)
    for (double d : w.slip)
      held += d;
  const double total = sim.energy.plastic - before;
  EXPECT_GT(sim.slip_released, 0);    // some sliding contacts opened
  EXPECT_GT(held, sim.slip_released); // most stayed
  EXPECT_NEAR(held + sim.slip_released, total, 1e-12 * total);
  std::printf("slip: held %.6e J + released %.6e J = ledger %.6e J\n", held, sim.slip_released,
              total);
}
