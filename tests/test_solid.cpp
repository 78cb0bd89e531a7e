// The plane-strain solver against exact solutions: the patch test (an affine displacement on
// a distorted mesh gives the uniform stress at every point, for Q1 and Q2) and the elastic
// column under gravity (Q2 holds the quadratic settlement exactly: the stress is linear in
// depth, sigma_xx = nu / (1 - nu) sigma_yy). Run serial and with mpirun -n 2 (ctest).
#include <gtest/gtest.h>

#include <deal.II/base/mpi.h>

#include <cmath>

#include "fem/geometry.hpp"
#include "fem/solid.hpp"

using namespace mesogran::fem;

class PatchTest : public ::testing::TestWithParam<unsigned> {};

TEST_P(PatchTest, AffineDisplacementGivesUniformStressOnADistortedMesh) {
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
  QuasiStaticSolid solid(tria, law, 0.0, GetParam(), bcs, {});
  const StepReport r = solid.solve(Vec2());
  ASSERT_TRUE(r.converged) << r.failure;
  solid.commit();
  Tensor2 e;
  e[0][0] = A[0][0], e[1][1] = A[1][1], e[0][1] = 0.5 * (A[0][1] + A[1][0]);
  const Tensor2 exact = law.elastic_tangent() * e;
  double worst = 0;
  solid.for_each_point([&](const dealii::Point<2>&, double, const MaterialState& s) {
    worst = std::max(worst, (s.stress - exact).norm() / exact.norm());
  });
  worst = dealii::Utilities::MPI::max(worst, MPI_COMM_WORLD);
  EXPECT_LT(worst, 1e-10);
  const dealii::Point<2> p(1.0, 0.5); // an interior vertex (moved by the distortion)
  const Vec2 u = solid.displacement_near(p);
  EXPECT_LT(u.norm(), 3e-3);
}

INSTANTIATE_TEST_SUITE_P(Degrees, PatchTest, ::testing::Values(1u, 2u));

TEST(ElasticColumn, StressUnderGravityIsTheAnalyticOne) {
  const double H = 10, rho = 2000, g = 9.81, E = 1e7, nu = 0.3;
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 1.0, H, 2, 10);
  const LinearElastic law(E, nu);
  std::vector<DisplacementBC> bcs{
      {kLeft, true, false, {}, {}}, {kRight, true, false, {}, {}}, {kBottom, true, true, {}, {}}};
  QuasiStaticSolid solid(tria, law, rho, 2, bcs, {});
  Vec2 gravity;
  gravity[1] = -g;
  const StepReport r = solid.solve(gravity);
  ASSERT_TRUE(r.converged) << r.failure;
  EXPECT_LE(r.iterations, 2u); // linear: one correction, one check
  solid.commit();
  double worst = 0;
  solid.for_each_point([&](const dealii::Point<2>& x, double, const MaterialState& s) {
    const double syy = -rho * g * (H - x[1]), sxx = nu / (1 - nu) * syy;
    worst = std::max({worst, std::fabs(s.stress[1][1] - syy), std::fabs(s.stress[0][0] - sxx),
                      std::fabs(s.stress[2][2] - sxx), std::fabs(s.stress[0][1])});
  });
  worst = dealii::Utilities::MPI::max(worst, MPI_COMM_WORLD);
  EXPECT_LT(worst, 1e-9 * rho * g * H);
  // Settlement of the top: rho g H^2 / (2 M), M the oedometric modulus.
  const double M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu));
  const Vec2 top = solid.displacement_near(dealii::Point<2>(0.5, H));
  EXPECT_NEAR(top[1], -rho * g * H * H / (2 * M), 1e-9 * rho * g * H * H / M);
}

int main(int argc, char** argv) {
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) != 0)
    delete ::testing::UnitTest::GetInstance()->listeners().Release(
        ::testing::UnitTest::GetInstance()->listeners().default_result_printer());
  return RUN_ALL_TESTS();
}
