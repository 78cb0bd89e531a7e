// Rolling resistance (dem/contact/rolling.hpp): the moment law in closed form and the rolling
// rotation carried over a neighbour rebuild that reorders the grains (its energy: test_energy.cpp;
// its time-step bound: test_timestep.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "dem/packing.hpp"

using namespace mesogran::dem;

TEST(Rolling, MomentIsElasticThenCapped) {
  ElasticPlasticRolling rolling;
  rolling.coefficient = 0.1;
  const double kr = 2.0, rr = 1e-3, fn = 100;
  double theta = 0, dissipated = 0;
  // Elastic: |kr theta| = 2e-3 < mu_r R_r fn = 1e-2.
  EXPECT_DOUBLE_EQ(rolling.update(theta, 1e-3, kr, rr, fn, dissipated), -2e-3);
  EXPECT_DOUBLE_EQ(dissipated, 0.0);
  // Capped: trial 2e-2 against 1e-2; dissipation |M| |dtheta_plastic| = 1e-2 * (1e-2 - 5e-3).
  theta = 0;
  EXPECT_DOUBLE_EQ(rolling.update(theta, 1e-2, kr, rr, fn, dissipated), -1e-2);
  EXPECT_DOUBLE_EQ(theta, 5e-3);
  EXPECT_NEAR(dissipated, 1e-2 * 5e-3, 1e-18);
  EXPECT_DOUBLE_EQ(rolling.stiffness(1e5, 2e-3), 1e5 * 4e-6);
}

// theta_r accumulates omega_i - omega_j: when a rebuild reorders the grains so that the pair is
// listed the other way round, the stored rotation changes sign and the moments stay the same.
TEST(Rolling, RotationSurvivesAReorderingRebuild) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 200;
  make_dense_box(sim, spec, 1e5);
  sim.law.rolling.coefficient = 0.05;
  sim.law.friction = 0.5;
  start_axial_compression(sim, 1.0);
  for (int s = 0; s < 300; ++s)
    sim.advance(false);
  // Torque of the rolling moments alone, before and after a rebuild with reordering.
  auto rolling_torque = [](Simulation& s) {
    std::vector<double> t(s.grains.size(), 0.0);
    const PairList& pl = s.pairs;
    for (std::size_t i = 0; i + 1 < pl.start.size(); ++i)
      for (std::uint32_t k = pl.start[i]; k < pl.start[i + 1]; ++k) {
        const double kn = s.law.normal.stiffness(pl.harmonic[k]);
        const double m = -s.law.rolling.stiffness(kn, 0.5 * pl.harmonic[k]) * pl.roll[k];
        t[static_cast<std::size_t>(s.grains.id[i])] += m;
        t[static_cast<std::size_t>(s.grains.id[pl.j[k]])] -= m;
      }
    return t;
  };
  const std::vector<double> before = rolling_torque(sim);
  double norm = 0;
  for (double v : before)
    norm = std::max(norm, std::fabs(v));
  ASSERT_GT(norm, 0.0);
  // Listed pairs by grain ids, first grain first.
  auto listed = [](const Simulation& s) {
    std::set<std::pair<std::int64_t, std::int64_t>> out;
    const PairList& pl = s.pairs;
    for (std::size_t i = 0; i + 1 < pl.start.size(); ++i)
      for (std::uint32_t k = pl.start[i]; k < pl.start[i + 1]; ++k)
        if (pl.roll[k] != 0.0) out.insert({s.grains.id[i], s.grains.id[pl.j[k]]});
    return out;
  };
  const auto order_before = listed(sim);
  // A coarser grid orders the grains differently: many pairs come back the other way round.
  sim.neighbor.skin *= 4;
  sim.neighbor.sort_grains = true;
  build_neighbors(sim.grains, sim.walls, sim.cell, sim.pairs, sim.neighbor);
  int flipped = 0;
  for (const auto& [a, b] : listed(sim))
    flipped += order_before.count({b, a}) > 0;
  EXPECT_GT(flipped, 10);
  const std::vector<double> after = rolling_torque(sim);
  for (std::size_t i = 0; i < before.size(); ++i)
    EXPECT_NEAR(after[i], before[i], 1e-12 * norm);
}
