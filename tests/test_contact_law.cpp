// Contact law parts against their closed forms (thesis Eqs. 2.6-2.16, 3.17).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "base/error.hpp"
#include "dem/contact/model.hpp"
#include "dem/contacts.hpp"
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

// The analyses read the force the kernel applied: with a dashpot, the normal force of
// active_contacts is the kernel's spring + dashpot (it was the spring alone before).
TEST(ContactLaw, ActiveContactsSeeTheKernelsForceWithADashpot) {
  for (const double beta : {0.0, 0.3}) {
    Simulation sim;
    sim.law.damping.ratio = beta;
    sim.grains.add(0.0, 0.0, 1e-3, 2600, MassModel::kSphere, 1.0);
    sim.grains.add(2e-3 - 1e-7, 0.0, 1e-3, 2600, MassModel::kSphere, 1.0);
    sim.grains.vx = {0.05, -0.05};
    sim.grains.w = {10.0, 0.0};
    sim.neighbor.sort_grains = false;
    sim.initialize();
    for (int s = 0; s < 3; ++s)
      sim.advance(true);
    // Forces at the current state, by the kernel (on copies) and by active_contacts.
    Grains g = sim.grains;
    PairList pl = sim.pairs;
    std::fill(g.fx.begin(), g.fx.end(), 0.0);
    std::fill(g.fy.begin(), g.fy.end(), 0.0);
    std::fill(g.tq.begin(), g.tq.end(), 0.0);
    ForceTally t;
    pair_forces(g, pl, sim.law, sim.cell, 0.0, t);
    const ContactList c = active_contacts(sim);
    ASSERT_EQ(c.size(), 1u);
    EXPECT_NEAR(c.force_x(0), g.fx[1], 1e-12 * std::fabs(g.fx[1]));
    EXPECT_NEAR(c.force_y(0), g.fy[1], 1e-9 * std::fabs(g.fx[1]));
    // Closed form: kn delta + 2 beta sqrt(m* kn) vn, vn the approach speed.
    const double delta =
        2e-3 - std::hypot(sim.grains.x[1] - sim.grains.x[0], sim.grains.y[1] - sim.grains.y[0]);
    const double vn = sim.grains.vx[0] - sim.grains.vx[1], meff = 0.5 * sim.grains.m[0];
    const double exact = std::max(0.0, c.kn[0] * delta + 2 * beta * std::sqrt(meff * c.kn[0]) * vn);
    EXPECT_NEAR(c.fn[0], exact, 1e-6 * exact);
    if (beta > 0) {
      EXPECT_GT(std::fabs(c.fn[0] - c.kn[0] * delta), 0.01 * exact);
    }
  }
}

// respond() is the one evaluation: spring, Coulomb slider and dashpot in closed form.
TEST(ContactLaw, RespondCombinesTheSubModels) {
  ContactModel m;
  m.damping.ratio = 0.5;
  const double kn = 1e5, delta = 1e-4, vn = 0.01, vt = 2.0, meff = 0.01, mu = 0.5, dt = 1e-4;
  ContactKinematics c;
  c.kn = kn;
  c.delta = delta;
  c.vn = vn;
  c.vt = vt;
  c.reduced_mass = meff;
  c.mu = mu;
  c.dt = dt;
  double ut = 0, roll = 0;
  const ContactResponse r = respond<true, false>(m, c, ut, roll);
  const double fd = 2 * 0.5 * std::sqrt(meff * kn) * vn;
  EXPECT_DOUBLE_EQ(r.fn_elastic, kn * delta);
  EXPECT_DOUBLE_EQ(r.fn, kn * delta + fd);
  EXPECT_DOUBLE_EQ(r.viscous, fd * vn * dt);
  EXPECT_DOUBLE_EQ(r.kt, 0.42 * kn);
  // Trial force kt vt dt = 8.4 N > mu fn = 5 N: the slider clips against the spring part only.
  EXPECT_DOUBLE_EQ(r.ft, -mu * kn * delta);
  EXPECT_NEAR(r.slipped, mu * kn * delta * (vt * dt - mu * kn * delta / r.kt), 1e-15);
  // Undamped, with rolling: no dashpot; the moment opposes the spin.
  m.rolling.coefficient = 0.1;
  c.vt = 1e-3;
  c.spin = 5.0;
  c.rolling_radius = 1e-3;
  double ut2 = 0, roll2 = 0;
  const ContactResponse e = respond<false, true>(m, c, ut2, roll2);
  EXPECT_DOUBLE_EQ(e.fn, kn * delta);
  EXPECT_DOUBLE_EQ(e.viscous, 0.0);
  EXPECT_DOUBLE_EQ(e.kr, kn * 1e-6);
  EXPECT_DOUBLE_EQ(roll2, 5.0 * dt);
  EXPECT_DOUBLE_EQ(e.moment, -e.kr * 5.0 * dt);
  EXPECT_DOUBLE_EQ(stored_energy<true>(e, delta, ut2, roll2),
                   0.5 * kn * delta * delta + 0.5 * e.kt * ut2 * ut2 + 0.5 * e.kr * roll2 * roll2);
}

TEST(ContactLaw, ModelRejectsOutOfRangeParameters) {
  ContactModel m;
  EXPECT_NO_THROW(m.validate());
  m.damping.ratio = -0.1;
  EXPECT_THROW(m.validate(), mesogran::InputError);
  m = ContactModel{};
  m.normal.young = 0;
  EXPECT_THROW(m.validate(), mesogran::InputError);
}

// A failed MESOGRAN_REQUIRE says what was wrong, which condition failed and where.
TEST(ContactLaw, FailedRequirementNamesConditionAndLocation) {
  ContactModel m;
  m.tangential.stiffness_ratio = -1;
  try {
    m.validate();
    FAIL() << "validate() accepted kt/kn < 0";
  } catch (const mesogran::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("stiffness ratio kt/kn must be >= 0"), std::string::npos) << what;
    EXPECT_NE(what.find("check 'tangential.stiffness_ratio >= 0' failed at dem/contact/model.cpp:"),
              std::string::npos)
        << what;
  }
}
