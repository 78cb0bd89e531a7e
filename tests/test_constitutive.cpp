// Constitutive laws of the continuum model: every tangent against central finite differences
// of the update (elastic, cone return, apex), the return on the yield surface, the flow
// direction of the non-associated potential, Mohr-Coulomb's plane-strain collapse stress, and
// commit / revert / serialisation of the point history.
#include <gtest/gtest.h>

#include <boost/archive/text_iarchive.hpp>
#include <boost/archive/text_oarchive.hpp>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "base/error.hpp"
#include "fem/constitutive.hpp"
#include "fem/mohr_coulomb.hpp"
#include "fem/point_history.hpp"
#include "random_tensors.hpp"

using namespace mesogran::fem;

namespace {

constexpr double kPi = 3.14159265358979323846;

Tensor2 isotropic(double p) { // tension positive: p > 0 is a compression
  return -p * dealii::unit_symmetric_tensor<3>();
}

Tensor2 plane_strain(double xx, double yy, double xy) {
  Tensor2 e;
  e[0][0] = xx, e[1][1] = yy, e[0][1] = xy;
  return e;
}

using test_support::random_symmetric;

// Largest |D : E - (sigma(de + h E) - sigma(de - h E)) / 2h| over random directions E,
// relative to |D : E|.
double tangent_error(const ConstitutiveLaw& law, const MaterialState& s0, const Tensor2& de,
                     std::mt19937& rng, bool plane, int directions = 12) {
  const MaterialResponse r = law.update(s0, de);
  double worst = 0;
  for (int d = 0; d < directions; ++d) {
    const Tensor2 E = random_symmetric(rng, 1.0, plane);
    const double h = 1e-5 * de.norm(); // round-off and truncation both below 1e-8
    const Tensor2 fd =
        (law.update(s0, de + h * E).state.stress - law.update(s0, de - h * E).state.stress) /
        (2 * h);
    const Tensor2 an = r.tangent * E;
    worst = std::max(worst, (an - fd).norm() / std::max(an.norm(), 1e-300));
  }
  return worst;
}

DruckerPragerParameters sand(double psi_deg) {
  return {50e6, 0.3, 10e3, 30.0, psi_deg};
}

// Plane-strain biaxial compression at constant lateral stress p0 (steps of 2e-5 axial strain),
// the lateral strain solved by Newton with the law's own tangent, as a solver would use it.
struct BiaxialPath {
  double peak = 0, end = 0; // axial stress, compression positive (NaN if p0 was not held)
  double kappa = 0;         // accumulated plastic multiplier at the end
};
BiaxialPath plane_strain_path(const ConstitutiveLaw& law, double p0, int steps = 4000) {
  MaterialState s;
  s.stress = isotropic(p0);
  BiaxialPath path;
  for (int step = 0; step < steps; ++step) {
    double eyy = 0; // lateral strain increment of this step
    MaterialResponse r;
    for (int it = 0; it < 30; ++it) {
      r = law.update(s, plane_strain(-2e-5, eyy, 0));
      const double residual = r.state.stress[1][1] + p0;
      if (std::fabs(residual) < 1e-9 * p0) break;
      eyy -= residual / r.tangent[1][1][1][1];
    }
    if (std::fabs(r.state.stress[1][1] + p0) > 1e-6 * p0) return {std::nan(""), std::nan(""), 0};
    s = r.state;
    path.peak = std::max(path.peak, -s.stress[0][0]);
  }
  path.end = -s.stress[0][0];
  path.kappa = s.plastic_multiplier;
  return path;
}

// The axial stress at the end of 4000 steps (8 % axial strain).
double plane_strain_collapse(const ConstitutiveLaw& law, double p0) {
  return plane_strain_path(law, p0).end;
}

// sigma1 of Mohr-Coulomb at lateral stress p0 for the sand of sand() (c = 10 kPa, phi = 30).
double mohr_coulomb_sigma1(double p0, double c = 10e3) {
  const double phi = 30.0 * kPi / 180.0;
  return p0 * (1 + std::sin(phi)) / (1 - std::sin(phi)) +
         2 * c * std::cos(phi) / (1 - std::sin(phi));
}

} // namespace

TEST(LinearElastic, StressAndTangentAreHookesLaw) {
  const LinearElastic law(200e9, 0.25);
  const double lambda = 200e9 * 0.25 / (1.25 * 0.5), mu = 200e9 / 2.5;
  const Tensor2 e = plane_strain(1e-4, -2e-4, 3e-5);
  const MaterialResponse r = law.update(MaterialState{}, e);
  EXPECT_NEAR(r.state.stress[0][0], lambda * (-1e-4) + 2 * mu * 1e-4, 1e-3);
  EXPECT_NEAR(r.state.stress[2][2], lambda * (-1e-4), 1e-3); // the plane-strain sigma_zz
  EXPECT_NEAR(r.state.stress[0][1], 2 * mu * 3e-5, 1e-3);
  std::mt19937 rng(1);
  EXPECT_LT(tangent_error(law, MaterialState{}, e, rng, false), 1e-7);
  EXPECT_FALSE(r.plastic);
}

TEST(DruckerPrager, RejectsUnstableOrInconsistentParameters) {
  EXPECT_THROW(DruckerPrager({-1, 0.3, 1e3, 30, 0}), mesogran::InputError);
  EXPECT_THROW(DruckerPrager({1e7, 0.5, 1e3, 30, 0}), mesogran::InputError);
  EXPECT_THROW(DruckerPrager({1e7, 0.3, 1e3, 30, 35}), mesogran::InputError); // psi > phi
  EXPECT_THROW(DruckerPrager({1e7, 0.3, 0, 0, 0}), mesogran::InputError);     // no strength
  EXPECT_THROW(DruckerPrager({1e7, 0.3, -1, 30, 0}), mesogran::InputError);
}

TEST(DruckerPrager, ElasticInsideTheCone) {
  const DruckerPrager law(sand(0));
  MaterialState s0;
  s0.stress = isotropic(100e3);
  const Tensor2 de = plane_strain(-1e-5, 0.5e-5, 0);
  const MaterialResponse r = law.update(s0, de);
  EXPECT_FALSE(r.plastic);
  std::mt19937 rng(2);
  EXPECT_LT(tangent_error(law, s0, de, rng, true), 1e-7);
}

// The consistent tangent of the cone return against finite differences, for associated and
// non-associated flow, plane-strain and general increments, from many stressed states.
TEST(DruckerPrager, ConeTangentMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  for (double psi : {0.0, 10.0, 30.0}) {
    const DruckerPrager law(sand(psi));
    int plastic = 0;
    for (int trial = 0; trial < 40; ++trial) {
      MaterialState s0;
      s0.stress = isotropic(100e3) + random_symmetric(rng, 20e3, trial % 2 == 0);
      if (law.yield_function(s0.stress) > 0) continue;
      const bool plane = trial % 2 == 0;
      const Tensor2 de = random_symmetric(rng, 2e-3, plane);
      const MaterialResponse r = law.update(s0, de);
      if (!r.plastic || r.apex) continue;
      ++plastic;
      EXPECT_LT(tangent_error(law, s0, de, rng, plane), 1e-5) << "psi " << psi;
      // The return lands on the yield surface.
      EXPECT_LT(std::fabs(law.yield_function(r.state.stress)), 1e-9 * 100e3);
    }
    EXPECT_GE(plastic, 10) << "too few plastic cases to test, psi " << psi;
  }
}

TEST(DruckerPrager, ApexReturnHasZeroTangentAndStaysAtTheApex) {
  const DruckerPrager law(sand(20));
  MaterialState s0;
  s0.stress = isotropic(1e3);
  const Tensor2 de = 1e-3 * dealii::unit_symmetric_tensor<3>(); // strong volumetric extension
  const MaterialResponse r = law.update(s0, de);
  ASSERT_TRUE(r.apex);
  const double apex = law.k() / (3 * law.alpha());
  for (unsigned i = 0; i < 3; ++i)
    EXPECT_NEAR(r.state.stress[i][i], apex, 1e-9 * apex);
  EXPECT_NEAR(law.yield_function(r.state.stress), 0.0, 1e-9 * law.k());
  std::mt19937 rng(4);
  const Tensor2 E = random_symmetric(rng, 1.0, false);
  const double h = 1e-9;
  EXPECT_LT((law.update(s0, de + h * E).state.stress - r.state.stress).norm(), 1e-9 * apex);
  EXPECT_LT(r.tangent.norm(), 1e-5 * law.elastic_tangent().norm()); // zero but a trace
}

// Non-associated flow: the plastic strain increment follows dg/dsigma = n / 2 + beta I, so
// its volumetric part over the norm of its deviatoric part is 3 beta / (|n| / 2) = 3 beta sqrt 2.
TEST(DruckerPrager, PlasticFlowFollowsThePotentialNotTheYieldSurface) {
  for (double psi : {0.0, 15.0, 30.0}) {
    const DruckerPrager law(sand(psi));
    MaterialState s0;
    s0.stress = isotropic(100e3);
    const MaterialResponse r = law.update(s0, plane_strain(-5e-3, 2e-3, 1e-3));
    ASSERT_TRUE(r.plastic);
    const Tensor2 dp = r.state.plastic_strain;
    const double ratio = dealii::trace(dp) / dealii::deviator(dp).norm();
    EXPECT_NEAR(ratio, 3 * law.beta() * std::sqrt(2.0), 1e-9) << "psi " << psi;
  }
}

// Plane-strain biaxial compression at constant lateral stress p0: with associated flow the
// collapse stress is Mohr-Coulomb's, sigma1 = p0 (1 + sin phi) / (1 - sin phi)
// + 2 c cos phi / (1 - sin phi) (compression positive). The lateral strain is solved by
// Newton with the law's own tangent, so the tangent is exercised as a solver would use it.
TEST(DruckerPrager, PlaneStrainCollapseStressIsMohrCoulombs) {
  const double p0 = 100e3, mc = mohr_coulomb_sigma1(p0);
  EXPECT_NEAR(plane_strain_collapse(DruckerPrager(sand(30)), p0), mc, 1e-6 * mc);
  // non-associated: below the associated collapse stress, and not far
  const double sigma1 = plane_strain_collapse(DruckerPrager(sand(0)), p0);
  EXPECT_LT(sigma1, mc * (1 + 1e-9));
  EXPECT_GT(sigma1, 0.85 * mc);
}

// Cohesion softening, c(kappa) = max(c_r, c - H kappa): the cone return's tangent against
// finite differences on the softening branch and on the residual plateau, and the return on
// the surface of the new kappa.
TEST(DruckerPrager, SofteningTangentMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  for (double psi : {0.0, 30.0}) {
    DruckerPragerParameters p = sand(psi);
    p.softening = 2e6, p.residual_cohesion = 2e3; // c reaches c_r at kappa = 4e-3
    const DruckerPrager law(p);
    int plastic = 0;
    for (int trial = 0; trial < 40; ++trial) {
      MaterialState s0;
      s0.plastic_multiplier = trial % 4 < 2 ? 1e-3 : 6e-3; // softening, residual
      s0.stress = isotropic(100e3) + random_symmetric(rng, 20e3, trial % 2 == 0);
      if (law.yield_function(s0.stress, s0.plastic_multiplier) > 0) continue;
      const bool plane = trial % 2 == 0;
      const Tensor2 de = random_symmetric(rng, 1e-3, plane);
      const MaterialResponse r = law.update(s0, de);
      if (!r.plastic || r.apex) continue;
      const double kappa = r.state.plastic_multiplier;
      if (s0.plastic_multiplier < 4e-3 && kappa > 3.9e-3) continue; // crosses the kink
      ++plastic;
      EXPECT_LT(tangent_error(law, s0, de, rng, plane), 1e-5) << "psi " << psi;
      EXPECT_LT(std::fabs(law.yield_function(r.state.stress, kappa)), 1e-9 * 100e3);
    }
    EXPECT_GE(plastic, 8) << "too few plastic cases to test, psi " << psi;
  }
}

// Associated softening under plane-strain biaxial compression: the peak lies between the
// first yield and Mohr-Coulomb's collapse stress with c, the end (8 % strain, far past kappa = (c -
// c_r) / H) Mohr-Coulomb's with c_r, and a softening too steep for the return is refused.
TEST(DruckerPrager, SofteningGoesFromThePeakToTheResidualMohrCoulombStress) {
  DruckerPragerParameters p = sand(30);
  p.softening = 0.5e6, p.residual_cohesion = 2e3; // c_r at kappa = 0.016
  const double p0 = 100e3;
  const DruckerPrager law(p);
  const BiaxialPath path = plane_strain_path(law, p0);
  // First yield on the elastic path sigma = -p0 I - s diag(1, 0, nu): softening starts there,
  // before the state can reach Mohr-Coulomb's collapse stress (the out-of-plane plastic
  // strain rate vanishes only at collapse), so the peak lies between the two.
  const double nu = p.poisson, m = (1 + nu) / 3;
  const double dev = std::sqrt(0.5 * ((m - 1) * (m - 1) + m * m + (m - nu) * (m - nu)));
  const double first_yield = p0 + (law.k() + 3 * law.alpha() * p0) / (dev - law.alpha() * (1 + nu));
  std::printf("first yield %.1f Pa, peak %.1f Pa, Mohr-Coulomb %.1f Pa, end %.1f Pa (residual "
              "Mohr-Coulomb %.1f Pa)\n",
              first_yield, path.peak, mohr_coulomb_sigma1(p0), path.end,
              mohr_coulomb_sigma1(p0, 2e3));
  EXPECT_GE(path.peak, first_yield * (1 - 1e-9));
  EXPECT_LE(path.peak, mohr_coulomb_sigma1(p0));
  EXPECT_NEAR(path.end, mohr_coulomb_sigma1(p0, 2e3), 1e-6 * mohr_coulomb_sigma1(p0, 2e3));
  EXPECT_GT(path.kappa, 0.016);
  p.softening = 1e9;
  EXPECT_THROW(DruckerPrager{p}, mesogran::InputError);
  p.softening = 0, p.residual_cohesion = 2 * p.cohesion;
  EXPECT_THROW(DruckerPrager{p}, mesogran::InputError);
  p.residual_cohesion = 0, p.softening = 1e6;
  EXPECT_THROW(MohrCoulomb{p}, mesogran::InputError);
}

// Mohr-Coulomb: the consistent tangent of the returns to a face, to an edge and to the apex
// against central differences, for psi = 0, 10 and 30 deg; every return on f = 0.
TEST(MohrCoulomb, ReturnTangentsMatchFiniteDifferences) {
  std::mt19937 rng(5);
  int faces = 0, edges = 0, apexes = 0;
  for (double psi : {0.0, 10.0, 30.0}) {
    const MohrCoulomb law(sand(psi));
    for (int trial = 0; trial < 200; ++trial) {
      MaterialState s0;
      s0.stress = isotropic(100e3) + random_symmetric(rng, 30e3, false);
      if (law.yield_function(s0.stress) > 0) continue;
      const bool plane = trial % 2 == 0;
      const Tensor2 de = random_symmetric(rng, 2e-3, plane) +
                         (trial % 5 == 0 ? 4e-3 : 0.0) * dealii::unit_symmetric_tensor<3>();
      const MaterialResponse r = law.update(s0, de);
      if (!r.plastic) continue;
      if (r.apex) {
        ++apexes;
        // zero but a trace of the elastic tangent, shear included (the matrix stays regular)
        const Tensor4 trace = 1e-6 * law.elastic_tangent();
        EXPECT_LT((r.tangent - trace).norm(), 1e-9 * trace.norm());
        EXPECT_GT(r.tangent[0][1][0][1], 0.5 * trace[0][1][0][1]);
        continue;
      }
      (r.planes == 1 ? faces : edges) += 1;
      EXPECT_LT(tangent_error(law, s0, de, rng, plane), 1e-5)
          << "psi " << psi << ", planes " << r.planes;
      // to the round-off of the eigen-decomposition that f is evaluated with
      EXPECT_LT(std::fabs(law.yield_function(r.state.stress)),
                1e-9 * std::max(100e3, r.state.stress.norm()));
    }
  }
  EXPECT_GE(faces, 20);
  EXPECT_GE(edges, 10);
  EXPECT_GE(apexes, 3);
}

// Unlike the matched Drucker-Prager law, Mohr-Coulomb's plane-strain collapse stress does not
// depend on the dilatancy angle.
TEST(MohrCoulomb, PlaneStrainCollapseStressIsMohrCoulombsForAnyDilatancy) {
  const double p0 = 100e3, mc = mohr_coulomb_sigma1(p0);
  for (double psi : {30.0, 10.0, 0.0})
    EXPECT_NEAR(plane_strain_collapse(MohrCoulomb(sand(psi)), p0), mc, 1e-6 * mc) << "psi " << psi;
}

TEST(PointHistory, CommitRevertAndSerialiseTheCommittedState) {
  const DruckerPrager law(sand(10));
  PointHistory h;
  h.committed.stress = isotropic(100e3);
  h.trial = h.committed;
  const MaterialResponse r = h.update(law, plane_strain(-5e-3, 2e-3, 0));
  ASSERT_TRUE(r.plastic);
  h.revert(); // a cut load step: back to the committed state
  EXPECT_EQ((h.trial.stress - isotropic(100e3)).norm(), 0.0);
  h.update(law, plane_strain(-5e-3, 2e-3, 0));
  h.commit();
  EXPECT_GT(h.committed.plastic_multiplier, 0.0);

  std::stringstream buffer;
  {
    boost::archive::text_oarchive out(buffer);
    out << h;
  }
  PointHistory back;
  {
    boost::archive::text_iarchive in(buffer);
    in >> back;
  }
  EXPECT_LT((back.committed.stress - h.committed.stress).norm(), 1e-12 * h.committed.stress.norm());
  EXPECT_LT((back.committed.plastic_strain - h.committed.plastic_strain).norm(),
            1e-12 * h.committed.plastic_strain.norm());
  EXPECT_EQ(back.committed.plastic_multiplier, h.committed.plastic_multiplier);
  EXPECT_EQ((back.trial.stress - back.committed.stress).norm(), 0.0);
}
