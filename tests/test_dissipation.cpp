// The plastic work of a step at a point (fem/dissipation.hpp), the constraint of dissipation-
// controlled path following: zero for an elastic step, the plastic work sigma : de_p of the
// law's own plastic strain, and its derivative in the strain increment against finite
// differences on the softening and residual branches of Drucker-Prager.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "fem/constitutive.hpp"
#include "fem/dissipation.hpp"
#include "random_tensors.hpp"

using namespace mesogran::fem;

namespace {

using test_support::random_symmetric;

DruckerPragerParameters softening_sand(double psi_deg) {
  DruckerPragerParameters p{50e6, 0.3, 10e3, 30.0, psi_deg};
  p.softening = 2e6, p.residual_cohesion = 2e3; // c reaches c_r at kappa = 4e-3
  return p;
}

} // namespace

TEST(Dissipation, ComplianceInvertsTheElasticStiffness) {
  const DruckerPrager law(softening_sand(10));
  const Tensor4 compliance = dealii::invert(law.elastic_tangent());
  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const Tensor2 e = random_symmetric(rng, 1e-3, trial % 2 == 0);
    EXPECT_LT((compliance * (law.elastic_tangent() * e) - e).norm(), 1e-12 * e.norm());
  }
}

TEST(Dissipation, ElasticStepsDissipateNothingPlasticOnesTheirPlasticWork) {
  std::mt19937 rng(7);
  int elastic = 0, plastic = 0;
  for (double psi : {0.0, 10.0, 30.0}) {
    const DruckerPrager law(softening_sand(psi));
    const Tensor4 compliance = dealii::invert(law.elastic_tangent());
    for (int trial = 0; trial < 60; ++trial) {
      MaterialState s0;
      s0.plastic_multiplier = trial % 3 == 0 ? 6e-3 : 1e-3;
      s0.stress =
          -100e3 * dealii::unit_symmetric_tensor<3>() + random_symmetric(rng, 20e3, trial % 2 == 0);
      if (law.yield_function(s0.stress, s0.plastic_multiplier) > 0) continue;
      const Tensor2 de = random_symmetric(rng, trial % 4 == 0 ? 1e-5 : 1e-3, trial % 2 == 0);
      const MaterialResponse r = law.update(s0, de);
      const double d = step_dissipation(s0.stress, r.state.stress, de, compliance);
      // The law's own plastic strain increment, at the returned stress.
      const Tensor2 dp = r.state.plastic_strain - s0.plastic_strain;
      const double own = r.state.stress * dp;
      const double scale = 100e3 * de.norm();
      if (!r.plastic) {
        ++elastic;
        EXPECT_LT(std::fabs(d), 1e-9 * scale);
      } else {
        ++plastic;
        EXPECT_GT(d, 0) << "a plastic step of Drucker-Prager dissipates";
        EXPECT_LT(std::fabs(d - own), 1e-9 * scale);
      }
    }
  }
  EXPECT_GE(elastic, 10);
  EXPECT_GE(plastic, 30);
}

TEST(Dissipation, GradientMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  int plastic = 0;
  for (double psi : {0.0, 10.0, 30.0}) {
    const DruckerPrager law(softening_sand(psi));
    const Tensor4 compliance = dealii::invert(law.elastic_tangent());
    for (int trial = 0; trial < 60; ++trial) {
      const bool plane = trial % 2 == 0;
      MaterialState s0;
      s0.plastic_multiplier = trial % 4 < 2 ? 1e-3 : 6e-3; // softening, residual
      s0.stress = -100e3 * dealii::unit_symmetric_tensor<3>() + random_symmetric(rng, 20e3, plane);
      if (law.yield_function(s0.stress, s0.plastic_multiplier) > 0) continue;
      const Tensor2 de = random_symmetric(rng, 1e-3, plane);
      const MaterialResponse r = law.update(s0, de);
      if (r.apex) continue;
      const double kappa = r.state.plastic_multiplier;
      if (s0.plastic_multiplier < 4e-3 && kappa > 3.9e-3) continue; // crosses the kink
      plastic += r.plastic;
      const Tensor2 g =
          step_dissipation_gradient(s0.stress, r.state.stress, de, r.tangent, compliance);
      const auto d = [&](const Tensor2& e) {
        return step_dissipation(s0.stress, law.update(s0, e).state.stress, e, compliance);
      };
      for (int dir = 0; dir < 6; ++dir) {
        const Tensor2 E = random_symmetric(rng, 1.0, plane);
        const double h = 1e-5 * de.norm();
        const double fd = (d(de + h * E) - d(de - h * E)) / (2 * h);
        EXPECT_NEAR(g * E, fd, 1e-5 * (std::fabs(fd) + 100e3 * E.norm() * 1e-3))
            << "psi " << psi << (r.plastic ? " plastic" : " elastic");
      }
    }
  }
  EXPECT_GE(plastic, 20);
}
