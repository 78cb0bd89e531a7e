// Energy balance Ek + Ee + Dp + Dd - W = E0 (thesis §3.1.3) in a quasi-static compression
// with friction, local damping and moving walls (servo laterals, velocity-driven top).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dem/contacts.hpp"
#include "dem/packing.hpp"

using namespace mesogran::dem;

// What a compression adds to the thesis's law: rolling resistance, wall friction.
struct Extras {
  double rolling = 0, wall_friction = 0;
};

// |residual| / dissipation after 2 % of axial strain; rolling_share: the rolling part of the
// dissipation.
static double balance_error(double fraction, Extras extras = {}, double* rolling_share = nullptr) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 300;
  make_dense_box(sim, spec, 1e5);
  sim.law.friction = 0.5;
  sim.law.rolling.coefficient = extras.rolling;
  if (extras.wall_friction > 0)
    for (auto& w : sim.walls)
      w.friction = extras.wall_friction;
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
  if (rolling_share) *rolling_share = e.rolling / e.dissipated();
  return std::fabs(e.residual()) / e.dissipated();
}

TEST(Energy, BalanceHoldsInFrictionalDampedCompression) {
  const double coarse = balance_error(0.5), fine = balance_error(0.125);
  EXPECT_LT(coarse, 0.01);
  EXPECT_LT(fine, 0.01);
  EXPECT_LT(fine, coarse); // the residual is a discretisation error: it must shrink with dt
}

// With rolling resistance (dem/contact/rolling.hpp) and frictional walls: every joule is still
// accounted for, the rolling dissipation is part of it, and the residual falls with dt.
TEST(Energy, BalanceHoldsWithRollingDissipation) {
  double share_coarse = 0, share_fine = 0;
  const Extras rolling{0.05, 0.3};
  const double coarse = balance_error(0.5, rolling, &share_coarse),
               fine = balance_error(0.125, rolling, &share_fine);
  EXPECT_GT(share_coarse, 1e-3); // the rolling term is there, not negligible
  EXPECT_LT(coarse, 0.01);
  EXPECT_LT(fine, 0.01);
  EXPECT_LT(fine, coarse);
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
