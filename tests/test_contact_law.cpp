// Contact law parts against their closed forms (thesis Eqs. 2.6-2.16, 3.17).
#include <gtest/gtest.h>

#include <cmath>

#include "dem/contact_law.hpp"
#include "dem/simulation.hpp"

using namespace mesogran::dem;

TEST(ContactLaw, NormalStiffnessIsHarmonicMean) {
  LinearNormal n{356e6};
  EXPECT_DOUBLE_EQ(n.stiffness(1e-3, 1e-3), 356e6 * 1e-3);
  EXPECT_DOUBLE_EQ(n.stiffness(1e-3, 3e-3), 356e6 * 2 * 3e-6 / 4e-3);
  EXPECT_DOUBLE_EQ(n.wall_stiffness(1e-3), 2 * 356e6 * 1e-3); // limit r2 -> inf
}

TEST(ContactLaw, CoulombSliderClipsAndDissipates) {
  double ut = 0, diss = 0;
  const double kt = 100, fn = 10, mu = 0.5;
  // Elastic branch: |kt u| < mu fn.
  double ft = CoulombTangential::update(ut, 0.01, kt, fn, mu, diss);
  EXPECT_DOUBLE_EQ(ft, -1.0);
  EXPECT_DOUBLE_EQ(diss, 0.0);
  // Sliding branch: trial force 10 N clipped to 5 N; dissipation = Ft * slip = 5 * 0.05.
  ut = 0;
  ft = CoulombTangential::update(ut, 0.1, kt, fn, mu, diss);
  EXPECT_DOUBLE_EQ(ft, -5.0);
  EXPECT_DOUBLE_EQ(ut, 0.05);
  EXPECT_NEAR(diss, 5.0 * 0.05, 1e-15);
}

// Two equal grains approaching head-on: contact lasts pi sqrt(m*/kn) and they leave at the
// approach speed (no damping). The error must shrink with dt.
static void collide(double fraction, double& duration, double& restitution, double& exact) {
  Simulation sim;
  sim.law.friction = 0.5;
  sim.grains.add(0.0, 0.0, 1e-3, 2600, MassModel::kSphere, 1.0);
  sim.grains.add(2.1e-3, 0.0, 1e-3, 2600, MassModel::kSphere, 1.0);
  sim.grains.vx = {0.1, -0.1};
  sim.timestep.fraction = fraction;
  sim.timestep.update_interval = 0;
  sim.neighbor.sort_grains = false;
  sim.initialize();
  const double kn = sim.law.normal.stiffness(1e-3, 1e-3);
  exact = M_PI * std::sqrt(0.5 * sim.grains.m[0] / kn);
  long in_contact = 0;
  bool touched = false;
  for (int s = 0; s < 200000; ++s) {
    sim.advance(true);
    if (sim.forces.contacts > 0) {
      ++in_contact;
      touched = true;
    } else if (touched) {
      break;
    }
  }
  duration = static_cast<double>(in_contact) * sim.dt;
  restitution = (sim.grains.vx[1] - sim.grains.vx[0]) / 0.2;
}

TEST(ContactLaw, HeadOnCollisionDurationAndRestitution) {
  double d1, e1, ex, d2, e2;
  collide(0.2, d1, e1, ex);
  collide(0.02, d2, e2, ex);
  EXPECT_NEAR(d2 / ex, 1.0, 0.02);
  EXPECT_NEAR(e2, 1.0, 1e-3);
  EXPECT_LT(std::fabs(d2 - ex), std::fabs(d1 - ex) + 1e-15);
}
