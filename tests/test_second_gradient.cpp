// The local second-gradient solid (fem/second_gradient.hpp) against exact solutions: an
// affine displacement (v = grad u uniform, lambda = 0, the first-gradient stress at every
// point on a distorted mesh) and the elastic column under gravity, whose settlement the
// second gradient must keep while its strain grows a boundary layer with D.
#include <gtest/gtest.h>

#include <petscsys.h>

#include <deal.II/base/mpi.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "fem/geometry.hpp"
#include "fem/second_gradient.hpp"
#include "fem/solid.hpp"
#include "initial_stiffness.hpp"

using namespace mesogran::fem;

TEST(SecondGradient, AffineDisplacementGivesTheUniformFirstGradientState) {
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 2.0, 1.0, 4, 3, 0.25);
  const LinearElastic law(1e7, 0.3);
  const double A[2][2] = {{1e-3, 2e-4}, {-5e-4, -1e-3}}; // displacement gradient
  auto affine = [A](const dealii::Point<2>& p) {
    Vec2 u;
    for (int i = 0; i < 2; ++i)
      u[i] = A[i][0] * p[0] + A[i][1] * p[1];
    return u;
  };
  std::vector<DisplacementBC> bcs;
  for (unsigned id : {kLeft, kRight, kBottom, kSurface})
    bcs.push_back({id, true, true, affine, {}});
  SecondGradientSolid solid(tria, law, 0.0, 1e4, bcs, {});
  const StepReport r = solid.solve(Vec2());
  ASSERT_TRUE(r.converged) << r.failure;
  solid.commit();
  // Its MUMPS workspace option lasted for its own factorisations only.
  PetscBool left = PETSC_TRUE;
  PetscOptionsHasName(nullptr, nullptr, "-mat_mumps_icntl_14", &left);
  EXPECT_FALSE(left) << "the solver left a global PETSc option behind";
  Tensor2 e;
  e[0][0] = A[0][0], e[1][1] = A[1][1], e[0][1] = 0.5 * (A[0][1] + A[1][0]);
  const Tensor2 exact = law.elastic_tangent() * e;
  double stress = 0, gradient = 0, multiplier = 0;
  solid.for_each_point([&](const dealii::Point<2>&, double, const MaterialState& s,
                           const dealii::Tensor<2, 2>& gu, const dealii::Tensor<2, 2>& v,
                           const dealii::Tensor<2, 2>& lambda) {
    stress = std::max(stress, (s.stress - exact).norm() / exact.norm());
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        gradient =
            std::max({gradient, std::fabs(gu[i][j] - A[i][j]), std::fabs(v[i][j] - A[i][j])});
    multiplier = std::max(multiplier, lambda.norm() / exact.norm());
  });
  EXPECT_LT(dealii::Utilities::MPI::max(stress, MPI_COMM_WORLD), 1e-9);
  EXPECT_LT(dealii::Utilities::MPI::max(gradient, MPI_COMM_WORLD), 1e-12);
  EXPECT_LT(dealii::Utilities::MPI::max(multiplier, MPI_COMM_WORLD), 1e-9);
}

// Arc-length control (fem/second_gradient_path.cpp) on a linear solid whose response is
// proportional to the platen's motion: a clamped block (a non-uniform field, so v and lambda
// take part) pressed by one displacement step, then one arc-length step as long as it: the
// motion found is twice the first, the displacement everywhere twice the first step's, and
// the committed step as long as asked.
TEST(SecondGradient, ArcLengthStepOfALinearSolidRepeatsTheDisplacementStep) {
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 1.0, 2.0, 2, 4);
  const LinearElastic law(1e7, 0.3);
  double target = -1e-3;
  std::vector<DisplacementBC> bcs{{kBottom, true, true, {}, {}},
                                  {kSurface,
                                   false,
                                   true,
                                   [&target](const dealii::Point<2>&) {
                                     return Vec2({0, target});
                                   },
                                   {}}};
  SecondGradientSolid solid(tria, law, 0.0, 1e3, bcs, {});
  ASSERT_TRUE(solid.solve(Vec2()).converged);
  solid.commit();
  const dealii::Point<2> corner(1.0, 2.0), side(1.0, 1.0);
  const Vec2 u_corner = solid.displacement_near(corner), u_side = solid.displacement_near(side);
  const double rms = solid.last_step_rms();
  ArcLengthControl c;
  c.boundary = 1, c.direction = Vec2({0, 1}), c.length = rms;
  double motion = target;
  const StepReport r = solid.solve(motion, c);
  ASSERT_TRUE(r.converged) << r.failure;
  solid.commit();
  target = motion;
  EXPECT_NEAR(motion, -2e-3, 1e-12);
  EXPECT_NEAR(solid.last_step_rms(), rms, 1e-9 * rms);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(solid.displacement_near(corner)[i], 2 * u_corner[i], 1e-9 * u_corner.norm());
    EXPECT_NEAR(solid.displacement_near(side)[i], 2 * u_side[i], 1e-9 * u_side.norm());
  }
  EXPECT_GT(std::fabs(u_side[0]), 1e-6); // the clamped block bulges: not a uniform field
  ArcLengthControl bad = c;
  bad.boundary = 2;
  EXPECT_THROW(solid.solve(motion, bad), mesogran::InputError);
}

// A column on rollers under gravity. The second gradient only moves strain along the column:
// sigma_yy - lambda_yy carries the weight, and lambda_yy = dSigma_yyy/dy integrates to zero
// over the height because the double traction vanishes at both ends, so the settlement stays
// the first-gradient rho g H^2 / (2 M) for every D while the strain departs from
// -rho g (H - y) / M in a boundary layer of length ~ sqrt(D / M), more for a larger D.
TEST(SecondGradient, ColumnKeepsItsSettlementAndGrowsABoundaryLayerWithD) {
  const double H = 10, rho = 2000, g = 9.81, E = 1e7, nu = 0.3;
  const double M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu));
  const double exact = -rho * g * H * H / (2 * M), strain_scale = rho * g * H / M;
  Vec2 gravity;
  gravity[1] = -g;
  const LinearElastic law(E, nu);
  std::vector<DisplacementBC> bcs{
      {kLeft, true, false, {}, {}}, {kRight, true, false, {}, {}}, {kBottom, true, true, {}, {}}};
  std::vector<double> departure, errors;
  const double ratio = 1e-2, l = std::sqrt(ratio) * H; // D / (M H^2): a layer of 1 m
  for (unsigned cells : {25u, 50u, 100u, 200u}) {
    Triangulation tria(MPI_COMM_WORLD);
    make_rectangle(tria, 1.0, H, 1, cells);
    SecondGradientSolid solid(tria, law, rho, ratio * M * H * H, bcs, {});
    const StepReport r = solid.solve(gravity);
    ASSERT_TRUE(r.converged) << r.failure;
    EXPECT_LE(r.iterations, 2u); // linear
    solid.commit();
    const double top = solid.displacement_near(dealii::Point<2>(0.5, H))[1];
    EXPECT_NEAR(top, exact, 1e-9 * std::fabs(exact));
    // M e - D e'' = -rho g (H - y), e' = 0 at both ends (no double traction): the strain is
    // the first-gradient one plus l rho g / M (exp(-y / l) - exp(-(H - y) / l)), l = sqrt(D/M).
    double worst = 0, error = 0;
    solid.for_each_point([&](const dealii::Point<2>& x, double, const MaterialState&,
                             const dealii::Tensor<2, 2>& gu, const dealii::Tensor<2, 2>&,
                             const dealii::Tensor<2, 2>&) {
      const double first = -rho * g * (H - x[1]) / M;
      const double layer = l * rho * g / M * (std::exp(-x[1] / l) - std::exp(-(H - x[1]) / l));
      worst = std::max(worst, std::fabs(gu[1][1] - first) / strain_scale);
      error = std::max(error, std::fabs(gu[1][1] - first - layer) / (l / H * strain_scale));
    });
    departure.push_back(dealii::Utilities::MPI::max(worst, MPI_COMM_WORLD));
    error = dealii::Utilities::MPI::max(error, MPI_COMM_WORLD);
    errors.push_back(error);
    std::printf("%u cells, l = %.3f m: settlement %.6e m (first gradient %.6e), largest strain "
                "departure %.3e of rho g H / M (analytic at the ends %.3e), error against the "
                "analytic layer %.2e of its height\n",
                cells, l, top, exact, departure.back(), l / H, error);
    EXPECT_GT(departure.back(), 0.5 * l / H); // a real boundary layer, not round-off
  }
  for (std::size_t k = 1; k < errors.size(); ++k)
    EXPECT_LT(errors[k], 0.6 * errors[k - 1]) << "no convergence to the analytic layer";
  EXPECT_LT(errors.back(), 0.02);
}

// An initial stress out of equilibrium (a uniform pressure in a block with a free top, as REVs
// prepared at rest): held as an imbalance (fem/second_gradient.hpp) a solve at scale 1 stays
// where it is, and on a linear solid taking it off in four steps ends where one solve of the
// true problem from the same state ends, with the imbalance kept through a save and load.
TEST(SecondGradient, HeldImbalanceTakenOffInStepsEndsAtTheTrueSolution) {
  const LinearElastic law(1e7, 0.3);
  const Vec2 gravity({0.0, -9.81});
  std::vector<DisplacementBC> bcs{
      {kBottom, true, true, {}, {}}, {kLeft, true, false, {}, {}}, {kRight, true, false, {}, {}}};
  const auto prestress = [](const dealii::Point<2>& x, MaterialState& m) {
    m.stress = -(1e5 + 2e4 * x[0]) * dealii::unit_symmetric_tensor<3>();
  };
  const dealii::Point<2> top(1.0, 2.0), middle(0.5, 1.0);
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 1.0, 2.0, 2, 4, 0.2);
  SecondGradientSolid truth(tria, law, 2000, 1e3, bcs, {});
  truth.set_initial_states(prestress);
  ASSERT_TRUE(truth.solve(gravity).converged);
  truth.commit();
  const Vec2 exact = truth.displacement_near(top), inside = truth.displacement_near(middle);
  ASSERT_GT(exact.norm(), 1e-4); // the free top rises: far from equilibrium at rest

  SecondGradientSolid held(tria, law, 2000, 1e3, bcs, {});
  held.set_initial_states(prestress);
  held.hold_imbalance(gravity);
  held.set_imbalance_scale(1);
  ASSERT_TRUE(held.solve(gravity).converged);
  held.commit();
  EXPECT_LT(held.displacement_near(top).norm(), 1e-12 * exact.norm());
  for (const double scale : {0.75, 0.5}) {
    held.set_imbalance_scale(scale);
    ASSERT_TRUE(held.solve(gravity).converged);
    held.commit();
  }
  const std::string file = "second_gradient_imbalance_" +
                           std::to_string(dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD));
  held.save(file);
  SecondGradientSolid again(tria, law, 2000, 1e3, bcs, {});
  again.load({file});
  std::remove(file.c_str());
  EXPECT_NEAR((again.displacement_near(top) - held.displacement_near(top)).norm(), 0.0,
              1e-15 * exact.norm());
  for (const double scale : {0.25, 0.0}) {
    again.set_imbalance_scale(scale);
    ASSERT_TRUE(again.solve(gravity).converged);
    again.commit();
  }
  EXPECT_NEAR((again.displacement_near(top) - exact).norm(), 0.0, 1e-6 * exact.norm());
  EXPECT_NEAR((again.displacement_near(middle) - inside).norm(), 0.0, 1e-6 * exact.norm());
}

namespace {

struct PathRun {
  std::vector<double> stress; // mean sigma_yy at every step, Pa
  unsigned iterations = 0, accelerated = 0;
  bool converged = true;
};

// Unconfined compression of a softening 1 x 2 m block in the second-gradient solid (2 x 4
// cells, base on rollers, a corner pinned): one platen step of 1e-4 m, then arc-length steps
// as long as it, the platen's motion the unknown, through the peak.
PathRun follow(const ConstitutiveLaw& law, NewtonSettings newton, unsigned steps) {
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 1.0, 2.0, 2, 4);
  double target = -1e-4;
  const std::vector<DisplacementBC> bcs{
      {kBottom, false, true, {}, {}},
      {kSurface,
       false,
       true,
       [&target](const dealii::Point<2>&) {
         return Vec2({0.0, target});
       },
       {}},
      {kBottom, true, false, {}, [](const dealii::Point<2>& p) { return p[0] < 1e-9; }}};
  SecondGradientSolid solid(tria, law, 0.0, 1e3, bcs, newton);
  PathRun out;
  const auto record = [&] {
    double sum = 0, area = 0;
    solid.for_each_point(
        [&](const dealii::Point<2>&, double w, const MaterialState& m, const dealii::Tensor<2, 2>&,
            const dealii::Tensor<2, 2>&,
            const dealii::Tensor<2, 2>&) { sum += m.stress[1][1] * w, area += w; });
    out.stress.push_back(dealii::Utilities::MPI::sum(sum, MPI_COMM_WORLD) /
                         dealii::Utilities::MPI::sum(area, MPI_COMM_WORLD));
  };
  StepReport r = solid.solve(Vec2());
  out.converged = r.converged;
  if (!r.converged) return out;
  solid.commit();
  record();
  ArcLengthControl c;
  c.boundary = 1, c.direction = Vec2({0.0, 1.0}), c.length = solid.last_step_rms();
  for (unsigned k = 1; k < steps; ++k) {
    double motion = target;
    r = solid.solve(motion, c);
    out.iterations += r.iterations, out.accelerated += r.accelerated;
    out.converged = r.converged;
    if (!r.converged) return out;
    solid.commit();
    target = motion;
    record();
  }
  return out;
}

} // namespace

// Arc length with Anderson mixing of the pair (step, platen motion) (fem/arc_length.cpp): the
// initial-stiffness iteration, a tangent stiffer than the material as an REV's contact tangent
// is, follows the consistent-tangent path through a softening peak in far fewer iterations
// than plain.
TEST(SecondGradient, AndersonMixedArcLengthFollowsTheConsistentPathThroughThePeak) {
  const DruckerPrager dp(softening_sample());
  const InitialStiffness stiff(dp);
  NewtonSettings newton;
  newton.tolerance = 1e-9, newton.max_iterations = 300, newton.line_search = false;
  const unsigned steps = 16;
  const PathRun exact = follow(dp, newton, steps);
  const PathRun plain = follow(stiff, newton, steps);
  newton.anderson_depth = 5;
  const PathRun fast = follow(stiff, newton, steps);
  ASSERT_TRUE(exact.converged);
  ASSERT_TRUE(fast.converged);
  ASSERT_EQ(fast.stress.size(), steps);
  EXPECT_EQ(plain.accelerated, 0u);
  EXPECT_GE(fast.accelerated, steps / 2); // mixed in most steps (from each one's second iteration)
  double peak = 0;
  for (unsigned k = 0; k < steps; ++k) {
    peak = std::min(peak, exact.stress[k]);
    EXPECT_NEAR(fast.stress[k], exact.stress[k], 1e-6 * std::fabs(exact.stress[k])) << k;
  }
  EXPECT_GT(exact.stress.back(), 1.05 * peak); // past the peak (compression < 0)
  EXPECT_TRUE(!plain.converged || plain.iterations > 3 * fast.iterations)
      << plain.iterations << " against " << fast.iterations;
  std::printf("arc length, iterations over %u steps: consistent %u, initial stiffness %u%s, "
              "accelerated %u\n",
              steps, exact.iterations, plain.iterations, plain.converged ? "" : " (failed)",
              fast.iterations);
}

int main(int argc, char** argv) {
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
