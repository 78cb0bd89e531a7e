// The updated-Lagrangian option of the plane-strain solver (fem/kinematics.hpp) against what
// its scheme must give exactly: a stretch in steps accumulates the sum of the steps' true
// strains on the moved mesh, a pressure on a face that moves gives the Cauchy stress of that
// pressure (Nanson's area), and a prestressed block turned rigidly carries its stress round
// with it, with an error of first order in the step. Serial and on two ranks (test_solid.cpp's
// main).
#include <gtest/gtest.h>

#include <deal.II/base/mpi.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "fem/constitutive.hpp"
#include "fem/geometry.hpp"
#include "fem/solid.hpp"

using namespace mesogran::fem;

namespace {

// Area-weighted mean committed stress and the area, over all ranks.
std::pair<Tensor2, double> mean_stress(const QuasiStaticSolid& solid) {
  Tensor2 sum;
  double area = 0;
  solid.for_each_point([&](const dealii::Point<2>&, double w, const MaterialState& s) {
    sum += w * s.stress, area += w;
  });
  for (unsigned i = 0; i < 3; ++i)
    for (unsigned j = i; j < 3; ++j)
      sum[i][j] = dealii::Utilities::MPI::sum(sum[i][j], MPI_COMM_WORLD);
  area = dealii::Utilities::MPI::sum(area, MPI_COMM_WORLD);
  return {sum / area, area};
}

// Rollers on the left and the bottom, the top's y displacement held at top (read at each step).
std::vector<DisplacementBC> rollers_and_top(const double& top) {
  return {{kLeft, true, false, {}, {}},
          {kBottom, false, true, {}, {}},
          {kSurface,
           false,
           true,
           [&top](const dealii::Point<2>&) {
             Vec2 u;
             u[1] = top;
             return u;
           },
           {}}};
}

} // namespace

// nu = 0 and rollers: a homogeneous uniaxial stretch. Step n strains the mesh of height
// H_{n-1} by d / H_{n-1}, so sigma_yy = E sum_n d / (H + (n - 1) d), the discrete true strain
// (ln 1.2 = 0.182 at 20 %), where small strain gives E 0.2.
TEST(UpdatedLagrangian, StretchInStepsAccumulatesTheTrueStrain) {
  const double E = 1e7, H = 1, d = 0.02;
  const unsigned steps = 10;
  for (const bool ul : {false, true}) {
    Triangulation tria(MPI_COMM_WORLD);
    make_rectangle(tria, 1.0, H, 2, 2);
    const LinearElastic law(E, 0.0);
    double top = 0;
    QuasiStaticSolid solid(tria, law, 0.0, 2, rollers_and_top(top), {});
    solid.set_updated_lagrangian(ul);
    double expected = 0;
    for (unsigned n = 1; n <= steps; ++n) {
      top = n * d;
      expected += ul ? d / (H + (n - 1) * d) : d / H;
      const StepReport r = solid.solve(Vec2());
      ASSERT_TRUE(r.converged) << r.failure;
      solid.commit();
    }
    const auto [s, area] = mean_stress(solid);
    EXPECT_NEAR(s[1][1], E * expected, 1e-9 * E) << (ul ? "updated" : "small strain");
    EXPECT_NEAR(s[0][0], 0.0, 1e-9 * E);
    EXPECT_NEAR(area, ul ? H + steps * d : H, 1e-12); // the moved mesh's area
    if (ul) {
      EXPECT_NEAR(expected, std::log(1.2), 2e-3);
    }
    std::printf("%s: sigma_yy / E = %.6f, area %.4f m^2\n", ul ? "updated" : "small strain",
                s[1][1] / E, area);
  }
}

// A pressure p on the right face, rollers left and bottom, the top free, nu = 0.3: the face
// grows by nu / (1 - nu) of the lateral strain (4 % here). On the moved mesh the Cauchy stress
// is -p exactly; a traction on the reference face would give -p L0 / L.
TEST(UpdatedLagrangian, PressureOnAMovingFaceGivesItsCauchyStress) {
  const double E = 1e6, nu = 0.3, p = 1e5;
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 1.0, 1.0, 2, 2);
  const LinearElastic law(E, nu);
  std::vector<DisplacementBC> bcs{{kLeft, true, false, {}, {}}, {kBottom, false, true, {}, {}}};
  QuasiStaticSolid solid(tria, law, 0.0, 2, bcs, {});
  solid.set_updated_lagrangian(true);
  solid.set_tractions({{kRight, [p](const dealii::Point<2>&, const Vec2& n) { return -p * n; }}});
  const StepReport r = solid.solve(Vec2());
  ASSERT_TRUE(r.converged) << r.failure;
  solid.commit();
  const auto [s, area] = mean_stress(solid);
  EXPECT_NEAR(s[0][0], -p, 1e-7 * p);
  EXPECT_NEAR(s[1][1], 0.0, 1e-7 * p);
  const double grown = solid.displacement_near(dealii::Point<2>(1, 1))[1];
  EXPECT_GT(grown, 0.03); // the face did move: the test can tell
  std::printf("face grown by %.4f m; sigma_xx / p = %.9f; %u Newton iterations\n", grown,
              s[0][0] / p, r.iterations);
  EXPECT_NEAR(area, (1 + solid.displacement_near(dealii::Point<2>(1, 1))[0]) * (1 + grown), 1e-9);
}

// A block prestressed by sigma_xx = -p, turned rigidly by 90 degrees in N steps on every
// boundary: its stress turns with it (Hughes & Winget) to sigma_yy = -p. The scheme's error
// (the sym(R - I) each step reads as a strain) is of first order: it halves with the step.
TEST(UpdatedLagrangian, RigidRotationTurnsThePrestress) {
  const double E = 1e5, nu = 0.25, p = 1e5, pi = std::acos(-1.0);
  std::vector<double> error;
  for (const unsigned steps : {90u, 180u}) {
    Triangulation tria(MPI_COMM_WORLD);
    make_rectangle(tria, 1.0, 1.0, 1, 1);
    const LinearElastic law(E, nu);
    double angle = 0;
    const auto turned = [&angle](const dealii::Point<2>& x) {
      Vec2 u;
      u[0] = (std::cos(angle) - 1) * x[0] - std::sin(angle) * x[1];
      u[1] = std::sin(angle) * x[0] + (std::cos(angle) - 1) * x[1];
      return u;
    };
    std::vector<DisplacementBC> bcs;
    for (unsigned id : {kLeft, kRight, kBottom, kSurface})
      bcs.push_back({id, true, true, turned, {}});
    QuasiStaticSolid solid(tria, law, 0.0, 1, bcs, {});
    solid.set_updated_lagrangian(true);
    solid.set_initial_states(
        [p](const dealii::Point<2>&, MaterialState& m) { m.stress[0][0] = -p; });
    for (unsigned n = 1; n <= steps; ++n) {
      angle = 0.5 * pi * n / steps;
      const StepReport r = solid.solve(Vec2());
      ASSERT_TRUE(r.converged) << r.failure;
      solid.commit();
    }
    const Tensor2 s = mean_stress(solid).first;
    EXPECT_NEAR(s[1][1], -p, 0.05 * p) << steps;
    EXPECT_NEAR(s[0][0], 0.0, 0.05 * p) << steps;
    error.push_back(std::hypot(s[1][1] + p, s[0][0], s[0][1]) / p);
  }
  std::printf("turned in 90 steps: error %.4f p; in 180: %.4f p\n", error[0], error[1]);
  EXPECT_GT(error[0], 0.0);
  EXPECT_NEAR(error[1] / error[0], 0.5, 0.1);
}

// The updated-Lagrangian tangent (material, initial-stress and spin parts) against central
// finite differences of the residual, after ten committed steps that sheared and squeezed the
// block by 5 % (F_n far from I), a pressure on one face that varies along it. Elastic with a
// prestress of 2-5 % of E: without the spin part the error was 3e-2. Drucker-Prager, every point
// plastic after the shear: its spin part goes through the return (C_t : C_e^-1); the law's own
// tangent is exact to about 1e-6 here (the same check under small strain), against 4e-3 without the
// spin part.
TEST(UpdatedLagrangian, TangentMatchesFiniteDifferencesOfTheResidual) {
  if (dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) != 1) GTEST_SKIP() << "one rank";
  const double E = 1e7, nu = 0.3;
  const LinearElastic elastic(E, nu);
  DruckerPragerParameters dp;
  dp.young = E, dp.poisson = nu, dp.cohesion = 2e4, dp.friction_deg = 30, dp.dilatancy_deg = 10;
  const DruckerPrager plastic(dp);
  for (const ConstitutiveLaw* law : {static_cast<const ConstitutiveLaw*>(&elastic),
                                     static_cast<const ConstitutiveLaw*>(&plastic)}) {
    const bool elastic_law = law == &elastic;
    double error[2] = {0, 0}; // small strain, updated Lagrangian
    for (const bool ul : {false, true}) {
      Triangulation tria(MPI_COMM_WORLD);
      make_rectangle(tria, 1.0, 1.0, 2, 2);
      Vec2 top;
      std::vector<DisplacementBC> bcs{
          {kBottom, true, true, {}, {}},
          {kSurface, true, true, [&top](const dealii::Point<2>&) { return top; }, {}}};
      QuasiStaticSolid solid(tria, *law, 2000.0, 2, bcs, {});
      solid.set_updated_lagrangian(ul);
      // A pressure on the right face that grows with height: on the moved face it follows
      // the normal and the point (the follower part of the tangent).
      const double p = elastic_law ? 0.01 * E : 1e4;
      solid.set_tractions({{kRight, [p](const dealii::Point<2>& x, const Vec2& normal) {
                              return -p * (1 + 0.5 * x[1]) * normal;
                            }}});
      if (elastic_law)
        solid.set_initial_states([&](const dealii::Point<2>&, MaterialState& m) {
          m.stress[0][0] = -0.02 * E, m.stress[1][1] = -0.05 * E, m.stress[0][1] = 0.01 * E;
          m.stress[2][2] = -0.03 * E;
        });
      const Vec2 g({0, -10});
      for (unsigned k = 1; k <= 10; ++k) {
        top[0] = 0.005 * k, top[1] = -0.005 * k;
        const StepReport step = solid.solve(g);
        ASSERT_TRUE(step.converged) << step.failure << ", step " << k;
        solid.commit();
      }
      // An increment of about 1 % strain, different at every dof (stretch, shear and spin).
      const unsigned n = solid.n_dofs();
      dealii::Vector<double> du(n), r0, rp, rm;
      for (unsigned i = 0; i < n; ++i)
        du[i] = 0.01 * std::sin(1.7 * i + 0.3) * (i % 2 ? 1 : -0.5);
      dealii::FullMatrix<double> K, unused;
      solid.linearise(du, g, r0, K);
      double worst = 0, scale = 0;
      const double h = 1e-7; // the error stays the same from 1e-5 to 1e-9
      for (unsigned j = 0; j < n; ++j) {
        dealii::Vector<double> d = du;
        d[j] += h;
        solid.linearise(d, g, rp, unused);
        d[j] -= 2 * h;
        solid.linearise(d, g, rm, unused);
        for (unsigned i = 0; i < n; ++i) {
          const double fd = -(rp[i] - rm[i]) / (2 * h); // d f_int / d du
          worst = std::max(worst, std::abs(fd - K(i, j)));
          scale = std::max(scale, std::abs(K(i, j)));
        }
      }
      error[ul] = worst / scale;
    }
    std::printf("%s: |K - K_fd| / max |K| = %.2e (small strain: %.2e)\n", law->name().c_str(),
                error[1], error[0]);
    EXPECT_LT(error[1], elastic_law ? 1e-8 : 1e-5) << law->name();
    EXPECT_LT(error[0], elastic_law ? 1e-8 : 1e-5) << law->name();
  }
}

// A dilatant plastic flow changes the geometry it flows in: a plane-strain block of associated
// Drucker-Prager (matched to Mohr-Coulomb, phi = psi = 30 degrees) squeezed between smooth
// platens, its right side free, flows at Mohr-Coulomb's unconfined strength
// sigma_yy = -2 c cos(phi) / (1 - sin(phi)) with D_xx / D_yy = r = -(1 + sin psi) / (1 - sin psi)
// = -3 once the out-of-plane stress is steady. So each step widens it by
// w_{n+1} / w_n = 1 - r d / h_n, and the platen force rises with the width: from 5 to 20 % the
// width grows 1.665 times, where small strain (linear in the reference lengths) gives 1.390.
TEST(UpdatedLagrangian, DilatantPlasticFlowWidensTheBlockAsItsFlowRuleSays) {
  DruckerPragerParameters dp;
  dp.young = 1e8, dp.poisson = 0.3, dp.cohesion = 1e5, dp.friction_deg = 30, dp.dilatancy_deg = 30;
  const DruckerPrager law(dp);
  const double pi = std::acos(-1.0), sin_phi = std::sin(pi / 6);
  const double strength = 2 * dp.cohesion * std::cos(pi / 6) / (1 - sin_phi);
  const double r = -(1 + sin_phi) / (1 - sin_phi);
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 1.0, 1.0, 2, 2);
  double top = 0;
  QuasiStaticSolid solid(tria, law, 0.0, 2, rollers_and_top(top), {});
  solid.set_updated_lagrangian(true);
  const double d = 0.005; // per step, m
  double w1 = 0, h1 = 0, force1 = 0, product = 1;
  for (unsigned n = 1; n <= 40; ++n) {
    const double h_before = 1 - (n - 1) * d;
    top = -double(n) * d;
    const StepReport step = solid.solve(Vec2());
    ASSERT_TRUE(step.converged) << step.failure << " at step " << n;
    solid.commit();
    const double w = 1 + solid.displacement_near(dealii::Point<2>(1, 1))[0], h = 1 + top;
    const Tensor2 s = mean_stress(solid).first;
    if (n >= 10) {
      EXPECT_NEAR(s[1][1], -strength, 1e-6 * strength) << "step " << n;
      EXPECT_NEAR(s[0][0], 0.0, 1e-6 * strength) << "step " << n;
    }
    if (n == 10) w1 = w, h1 = h, force1 = -s[1][1] * w; // 5 %
    if (n > 10) product *= 1 - r * d / h_before;
    if (n == 40) {
      const double grown = w / w1, force = -s[1][1] * w, small = (w1 - r * (h1 - h)) / w1;
      std::printf("from 5 to 20 %%: width %.6f -> %.6f (x %.6f; 1 - r d / h_n: x %.6f; small "
                  "strain x %.6f); platen force x %.6f; sigma_yy = %.1f Pa\n",
                  w1, w, grown, product, small, force / force1, s[1][1]);
      EXPECT_NEAR(grown, product, 1e-6);
      EXPECT_GT(std::abs(grown - small), 0.2); // what small strain would give is far off
      EXPECT_NEAR(force / force1, grown, 1e-6 * grown);
    }
  }
}
