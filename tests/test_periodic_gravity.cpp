// Periodic-in-x deposition under gravity onto blocked grains (the pbc tilt sample's set-up),
// and a blocked grain driven at imposed velocity: blocked DOFs stay put or keep their
// velocity, no grain is lost, and the energy balance accounts for gravity and the driver.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dem/packing.hpp"

using namespace mesogran::dem;

TEST(PeriodicGravity, DepositionOnBlockedGrainsConservesEnergyBookkeeping) {
  Simulation sim;
  sim.thickness = 0.04;
  const double r = 4e-3, W = 40 * 2 * r;
  sim.cell.periodic_x = true;
  sim.cell.h << W, 0.0, 0.0, 1.0;
  for (int k = 0; k < 40; ++k) // floor of blocked grains
    sim.grains.add((k + 0.5) * 2 * r, r, r, 24000, MassModel::kSphere, 0.04, kBlockAll);
  for (int row = 0; row < 6; ++row)
    for (int k = 0; k < 30; ++k)
      sim.grains.add((k + 0.3 * (row % 2) + 0.5) * W / 30, 4 * r + row * 2.6 * r,
                     r * (0.8 + 0.2 * ((k * 7 + row * 3) % 5) / 4.0), 24000, MassModel::kSphere,
                     0.04);
  sim.gravity.magnitude = 9.81;
  sim.gravity.angle = 0.1; // slightly tilted: grains drift along the periodic axis
  sim.law.friction = 0.5;
  sim.local_damping = 0.1;
  sim.timestep.fraction = 0.2;
  sim.initialize();
  std::vector<double> x0, y0;
  for (std::size_t i = 0; i < sim.grains.size(); ++i)
    if (sim.grains.blocked[i]) {
      x0.push_back(sim.grains.x[i]);
      y0.push_back(sim.grains.y[i]);
    }
  const long steps = static_cast<long>(0.3 / sim.dt);
  for (long s = 0; s < steps; ++s)
    sim.advance(s == steps - 1);
  std::size_t b = 0;
  for (std::size_t i = 0; i < sim.grains.size(); ++i) {
    if (sim.grains.blocked[i]) {
      // Blocked grains may only be shifted by whole periods when positions are wrapped.
      EXPECT_NEAR(std::remainder(sim.grains.x[i] - x0[b], W), 0.0, 1e-12);
      EXPECT_EQ(sim.grains.y[i], y0[b]);
      ++b;
    }
    EXPECT_GT(sim.grains.y[i], 0.0); // nothing fell through the floor
    EXPECT_LT(sim.grains.y[i], 0.2); // nothing flew away
  }
  EXPECT_EQ(b, 40u);
  const auto& e = sim.energy;
  ASSERT_GT(e.work_gravity, 0);
  ASSERT_GT(e.dissipated(), 0.5 * e.work_gravity);
  EXPECT_LT(std::fabs(e.residual()), 0.02 * e.work_gravity);
  std::printf("gravity work %.4g J, dissipated %.4g J, |residual|/work %.3g\n", e.work_gravity,
              e.dissipated(), std::fabs(e.residual()) / e.work_gravity);
}

TEST(PeriodicGravity, ImposedVelocityWorkIsAccounted) {
  Simulation sim;
  sim.thickness = 0.04;
  const double r = 4e-3;
  sim.grains.add(0.0, 0.0, r, 24000, MassModel::kSphere, 0.04, kBlockAll); // driver
  sim.grains.add(2 * r + 1e-4, 0.0, r, 24000, MassModel::kSphere, 0.04);
  sim.grains.vx[0] = 0.2;
  sim.law.friction = 0.0;
  sim.timestep.fraction = 0.05;
  sim.neighbor.sort_grains = false;
  sim.initialize();
  for (int s = 0; s < 4000; ++s)
    sim.advance(true);
  const long driver = sim.grains.find(0), ball = sim.grains.find(1);
  EXPECT_EQ(sim.grains.vx[static_cast<std::size_t>(driver)], 0.2); // imposed velocity kept
  // An elastic hit by an infinitely massive driver sends the ball off at twice its speed.
  EXPECT_NEAR(sim.grains.vx[static_cast<std::size_t>(ball)], 0.4, 0.004);
  EXPECT_GT(sim.energy.work_imposed, 0);
  EXPECT_LT(std::fabs(sim.energy.residual()), 1e-3 * sim.energy.work_imposed);
}

// A frictional, damped packing sheared by the periodic cell: the cell's work -V sigma:L dt
// must balance kinetic + elastic energy and dissipation, as the walls' work does in a box.
TEST(PeriodicCell, ShearWorkBalancesEnergy) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 300;
  spec.aspect = 1.0;
  make_periodic_packing(sim, spec, 1e5);
  sim.law.friction = 0.5;
  sim.local_damping = 0.05;
  sim.reset_energy();
  sim.cell.L << 0.0, 1.0, 0.0, 0.0; // simple shear, rate 1/s
  const long steps = static_cast<long>(0.02 / sim.dt);
  for (long s = 0; s < steps; ++s)
    sim.advance(s == steps - 1);
  const auto& e = sim.energy;
  ASSERT_GT(e.work_cell, 0);
  ASSERT_GT(e.plastic, 0);
  EXPECT_LT(std::fabs(e.residual()), 0.01 * e.work_cell);
  std::printf("cell work %.4g J, plastic %.4g J, damping %.4g J, |residual|/work %.3g\n",
              e.work_cell, e.plastic, e.damping, std::fabs(e.residual()) / e.work_cell);
  EXPECT_NEAR(sim.cell.h(0, 1), 0.02 * sim.cell.h(1, 1), 1e-3 * sim.cell.h(1, 1));
}

// Position control: the wall travels to its target at its speed cap, then stays there.
TEST(Walls, PositionControlReachesTargetAndStops) {
  Simulation sim;
  sim.thickness = 0.04;
  sim.grains.add(0.0, 0.0, 4e-3, 24000, MassModel::kSphere, 0.04);
  Wall w;
  w.name = "top";
  w.axis = 1;
  w.side = -1;
  w.position = 0.05;
  w.control = WallControl::kPosition;
  w.target_position = 0.03;
  w.max_speed = 0.5;
  sim.walls.push_back(w);
  sim.initialize();
  const double t_travel = 0.02 / 0.5;
  while (sim.time < 0.5 * t_travel)
    sim.advance();
  EXPECT_NEAR(sim.walls[0].velocity, -0.5, 1e-12);
  while (sim.time < 2 * t_travel)
    sim.advance();
  EXPECT_NEAR(sim.walls[0].position, 0.03, 1e-12);
  EXPECT_EQ(sim.walls[0].velocity, 0.0);
}
