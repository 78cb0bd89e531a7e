// The plane-strain solver against exact solutions: the patch test (an affine displacement on
// a distorted mesh gives the uniform stress at every point, for Q1 and Q2) and the elastic
// column under gravity (Q2 holds the quadratic settlement exactly: the stress is linear in
// depth, sigma_xx = nu / (1 - nu) sigma_yy), and displacement control through the collapse of
// a Mohr-Coulomb infinite slope, and the Anderson-accelerated initial-stiffness iteration
// against the consistent tangent through a softening peak. Run serial and with mpirun -n 2.
#include <gtest/gtest.h>

#include <deal.II/base/mpi.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "fem/constitutive.hpp"
#include "fem/geometry.hpp"
#include "fem/mohr_coulomb.hpp"
#include "fem/solid.hpp"
#include "initial_stiffness.hpp"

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

// An initial state out of equilibrium (the column weightless at u = 0 under gravity) held as an
// imbalance and brought on in four steps: at scale 1 nothing moves, at scale s the settlement
// is (1 - s) of the analytic one (linear), at 0 the analytic one; the imbalance survives a
// checkpoint, so a solid loaded half-way ends where the first one does.
TEST(ElasticColumn, HeldImbalanceIsBroughtOnInSteps) {
  const double H = 10, rho = 2000, g = 9.81, E = 1e7, nu = 0.3;
  const double M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)), full = -rho * g * H * H / (2 * M);
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 1.0, H, 2, 10);
  const LinearElastic law(E, nu);
  std::vector<DisplacementBC> bcs{
      {kLeft, true, false, {}, {}}, {kRight, true, false, {}, {}}, {kBottom, true, true, {}, {}}};
  Vec2 gravity;
  gravity[1] = -g;
  const dealii::Point<2> top(0.5, H);
  const std::string file =
      "held_imbalance_" + std::to_string(dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD)) +
      "_" + std::to_string(dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD));
  QuasiStaticSolid solid(tria, law, rho, 2, bcs, {});
  solid.hold_imbalance(gravity);
  solid.set_imbalance_scale(1);
  StepReport r = solid.solve(gravity);
  ASSERT_TRUE(r.converged) << r.failure;
  solid.commit();
  EXPECT_EQ(solid.displacement_near(top)[1], 0.0);
  for (const double scale : {0.75, 0.5, 0.25, 0.0}) {
    solid.set_imbalance_scale(scale);
    r = solid.solve(gravity);
    ASSERT_TRUE(r.converged) << r.failure;
    solid.commit();
    EXPECT_NEAR(solid.displacement_near(top)[1], (1 - scale) * full, 1e-9 * std::fabs(full));
    if (scale == 0.5) solid.save(file);
  }
  QuasiStaticSolid again(tria, law, rho, 2, bcs, {});
  std::vector<std::string> files;
  for (unsigned k = 0; k < dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD); ++k)
    files.push_back(file.substr(0, file.rfind('_') + 1) + std::to_string(k));
  again.load(files);
  for (const double scale : {0.25, 0.0}) {
    again.set_imbalance_scale(scale);
    ASSERT_TRUE(again.solve(gravity).converged);
    again.commit();
    EXPECT_NEAR(again.displacement_near(top)[1], (1 - scale) * full, 1e-9 * std::fabs(full));
  }
  MPI_Barrier(MPI_COMM_WORLD);
  std::remove(file.c_str());
}

// An infinite slope (a periodic layer of depth H on a rough base, tilted by beta) under a
// growing gravity lambda g. Its shear stress at depth H - y is lambda rho g sin(beta) (H - y).
// A Mohr-Coulomb layer with psi = 0 flows in simple shear once the base carries
// tau = c* + sigma_n tan(phi*), with c* = c cos(phi), tan(phi*) = sin(phi) (Davis 1968), so
// lambda* = c cos(phi) / (rho g H (sin(beta) - cos(beta) sin(phi))). Driving the surface
// downslope step by step, displacement control must give the elastic load factor on the way
// up, rise to a plateau and hold it while the surface keeps moving, where load control
// fails. The plateau converges to lambda* at first order in the cell size (measured: 5.9, 2.9,
// 1.4, 0.7 % above it for 5, 10, 20, 40 cells over the depth).
namespace {

struct LayerRun {
  double first = 0, last = 0, before_last = 0; // load factors
  double collapse = 0, elastic = 0;            // lambda*, first step's elastic load factor
  bool monotone = true;
};

const double H = 5, rho = 2000, g = 9.81, E = 1e7, nu = 0.3, c = 1e4, phi = 30, beta = 35;
const double pi = std::acos(-1.0), sb = std::sin(beta * pi / 180), cb = std::cos(beta * pi / 180);

Vec2 tilted(double lambda) {
  Vec2 v;
  v[0] = lambda * g * sb, v[1] = -lambda * g * cb;
  return v;
}

LayerRun drive_layer(unsigned cells, Triangulation& tria, const MohrCoulomb& law) {
  LayerRun out;
  make_layer(tria, 1.0, H, 2, cells);
  const std::vector<DisplacementBC> bcs{{kBottom, true, true, {}, {}}};
  QuasiStaticSolid solid(tria, law, rho, 2, bcs, {}, true);
  out.collapse =
      c * std::cos(phi * pi / 180) / (rho * g * H * (sb - cb * std::sin(phi * pi / 180)));
  // Elastic surface displacement downslope per unit load factor: integral of tau / G.
  const double G = E / (2 * (1 + nu)), per_lambda = rho * g * sb * H * H / (2 * G);
  const double du = 0.25 * out.collapse * per_lambda; // four elastic steps to lambda*
  const dealii::Point<2> top(0.5, H);
  const DisplacementControl control{top, 0, du, {}};
  out.elastic = du / per_lambda;
  double lambda = 0;
  for (unsigned step = 0; step < 24; ++step) { // to 6 times the elastic displacement
    const double before = lambda;
    const StepReport r = solid.solve(tilted, lambda, control);
    EXPECT_TRUE(r.converged) << cells << " cells, step " << step << ": " << r.failure;
    if (!r.converged) return out;
    solid.commit();
    // The controlled dof moved as prescribed; the load factor took what equilibrium needs.
    EXPECT_NEAR(solid.displacement_near(top)[0], (step + 1) * du, 1e-9 * du);
    if (step == 0) out.first = lambda;
    out.monotone = out.monotone && lambda >= before * (1 - 1e-9); // no softening
    out.before_last = before;
    out.last = lambda;
  }
  return out;
}

} // namespace

TEST(DisplacementControl, FollowsAnInfiniteSlopeThroughItsCollapse) {
  const MohrCoulomb law({E, nu, c, phi, 0.0});
  Triangulation coarse(MPI_COMM_WORLD), fine(MPI_COMM_WORLD);
  const LayerRun a = drive_layer(10, coarse, law), b = drive_layer(20, fine, law);
  EXPECT_NEAR(a.first, a.elastic, 1e-8 * a.elastic); // elastic, exact for Q2
  EXPECT_TRUE(a.monotone && b.monotone);
  EXPECT_LT(std::fabs(a.last - a.before_last), 1e-3 * a.last); // on the plateau
  const double ea = a.last / a.collapse - 1, eb = b.last / b.collapse - 1;
  EXPECT_GT(eb, 0.0);
  EXPECT_LT(eb, 0.02);
  EXPECT_NEAR(ea / eb, 2.0, 0.3) << "excess over lambda*: " << ea << " and " << eb;
  // Load control converges below the plateau and fails above it.
  const std::vector<DisplacementBC> bcs{{kBottom, true, true, {}, {}}};
  QuasiStaticSolid loaded(coarse, law, rho, 2, bcs, {}, true);
  EXPECT_TRUE(loaded.solve(tilted(0.95 * a.collapse)).converged);
  EXPECT_FALSE(loaded.solve(tilted(1.02 * a.last)).converged);
}

namespace {

struct UnconfinedRun {
  std::vector<double> stress; // sigma_yy at every step, Pa
  std::vector<double> noise;  // measured relative noise floor of each step (0: not measured)
  unsigned iterations = 0;    // all steps
  unsigned accelerated = 0;   // iterations the Anderson mixer combined
  unsigned at_floor = 0;      // steps accepted by the noise criterion
  bool converged = true;
};

// Unconfined compression of a 1 x 2 m softening sample (2 x 4 Q1, base on rollers, its left
// corner pinned, the top pushed down by 1e-4 m a step): a homogeneous path through the peak.
UnconfinedRun compress(const ConstitutiveLaw& law, NewtonSettings newton, unsigned steps) {
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, 1.0, 2.0, 2, 4);
  double level = 0;
  const std::vector<DisplacementBC> bcs{
      {kBottom, false, true, {}, {}},
      {kSurface,
       false,
       true,
       [&level](const dealii::Point<2>&) {
         return Vec2({0.0, -level});
       },
       {}},
      {kBottom, true, false, {}, [](const dealii::Point<2>& p) { return p[0] < 1e-9; }}};
  QuasiStaticSolid solid(tria, law, 0.0, 1, bcs, newton);
  UnconfinedRun out;
  for (unsigned k = 1; k <= steps && out.converged; ++k) {
    level = 1e-4 * k;
    const StepReport r = solid.solve(Vec2());
    out.iterations += r.iterations;
    out.accelerated += r.accelerated;
    out.converged = r.converged;
    if (!r.converged) break;
    out.noise.push_back(r.noise);
    out.at_floor += r.at_noise_floor;
    solid.commit();
    double s = 0, area = 0;
    solid.for_each_point([&](const dealii::Point<2>&, double jxw, const MaterialState& m) {
      s += m.stress[1][1] * jxw, area += jxw;
    });
    out.stress.push_back(dealii::Utilities::MPI::sum(s, MPI_COMM_WORLD) /
                         dealii::Utilities::MPI::sum(area, MPI_COMM_WORLD));
  }
  return out;
}

} // namespace

// The initial-stiffness iteration, accelerated, converges to the consistent-tangent solution
// through a softening peak in far fewer iterations than plain (fem/anderson.hpp).
TEST(AndersonAcceleration, InitialStiffnessIterationReachesTheConsistentSolutionFaster) {
  const DruckerPrager dp(softening_sample());
  const InitialStiffness stiff(dp);
  NewtonSettings newton;
  newton.tolerance = 1e-9, newton.max_iterations = 200, newton.line_search = false;
  const unsigned steps = 16; // the peak comes at about 7e-4, step 7
  const UnconfinedRun exact = compress(dp, newton, steps);
  const UnconfinedRun plain = compress(stiff, newton, steps);
  newton.anderson_depth = 5;
  const UnconfinedRun fast = compress(stiff, newton, steps);
  ASSERT_TRUE(exact.converged);
  ASSERT_TRUE(fast.converged);
  ASSERT_EQ(fast.stress.size(), steps);
  EXPECT_EQ(plain.accelerated, 0u);
  EXPECT_GT(fast.accelerated, fast.iterations / 2); // the mixer did the work
  double peak = 0;
  for (unsigned k = 0; k < steps; ++k) {
    peak = std::min(peak, exact.stress[k]);
    EXPECT_NEAR(fast.stress[k], exact.stress[k], 1e-6 * std::fabs(exact.stress[k])) << k;
  }
  EXPECT_GT(exact.stress.back(), 1.05 * peak); // it softened past the peak (compression < 0)
  // The plain iteration needs several times the accelerated one's iterations, or fails.
  EXPECT_TRUE(!plain.converged || plain.iterations > 3 * fast.iterations)
      << plain.iterations << " against " << fast.iterations;
  std::printf("iterations over %u steps: consistent %u, initial stiffness %u%s, accelerated %u\n",
              steps, exact.iterations, plain.iterations, plain.converged ? "" : " (failed)",
              fast.iterations);
}

namespace {

// Linear elasticity plus a deterministic "chaotic" stress: each component moves by up to
// amplitude (Pa), a hash of the strain increment's bits, as an REV's stress does with its
// strain (no smaller for a smaller change).
class RoughElastic final : public ConstitutiveLaw {
public:
  RoughElastic(double young, double poisson, double amplitude)
      : elastic_(young, poisson), amplitude_(amplitude) {}
  MaterialResponse update(const MaterialState& committed, const Tensor2& de) const override {
    MaterialResponse r = elastic_.update(committed, de);
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (unsigned i = 0; i < 2; ++i)
      for (unsigned j = 0; j < 2; ++j) {
        std::uint64_t bits = 0;
        const double x = de[i][j];
        std::memcpy(&bits, &x, sizeof bits);
        h = mix(h ^ bits);
      }
    const auto unit = [&h] {
      return static_cast<double>(h = mix(h)) * 0x1p-64 * 2.0 - 1.0;
    }; // in [-1, 1)
    const double xy = amplitude_ * unit();
    r.state.stress[0][0] += amplitude_ * unit();
    r.state.stress[1][1] += amplitude_ * unit();
    r.state.stress[0][1] += xy, r.state.stress[1][0] += xy;
    return r;
  }
  Tensor4 elastic_tangent() const override { return elastic_.elastic_tangent(); }
  std::string name() const override { return "rough elastic"; }

private:
  static std::uint64_t mix(std::uint64_t z) { // splitmix64's finaliser
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  LinearElastic elastic_;
  double amplitude_;
};

// sigma = C : eps + (young / e1) (tr eps)^2 I: smooth, quadratic in the strain (eps kept in
// plastic_strain); its pressure term moves the lateral strain of an unconfined sample away from
// Hooke's, so that Newton with the elastic tangent iterates.
class Quadratic final : public ConstitutiveLaw {
public:
  Quadratic(double young, double poisson, double e1)
      : stiffness_(elastic_stiffness(young, poisson)), modulus_(young / e1) {}
  MaterialResponse update(const MaterialState& committed, const Tensor2& de) const override {
    MaterialResponse r;
    r.state.plastic_strain = committed.plastic_strain + de;
    const Tensor2& e = r.state.plastic_strain;
    const double t = dealii::trace(e);
    r.state.stress = stiffness_ * e + modulus_ * t * t * dealii::unit_symmetric_tensor<3>();
    r.tangent = stiffness_;
    return r;
  }
  Tensor4 elastic_tangent() const override { return stiffness_; }
  std::string name() const override { return "quadratic"; }

private:
  Tensor4 stiffness_;
  double modulus_;
};

} // namespace

// A law with a rough stress (as an REV's) leaves Newton a residual it cannot lower; the noise
// criterion measures that floor, in proportion to the roughness, accepts the steps there, and
// the response stays within the roughness of the smooth one. On a smooth law it accepts
// nothing early: the softening peak is reached as without it.
TEST(NoiseFloor, RoughResponseIsAcceptedAtItsMeasuredNoiseAndSmoothOneIsNot) {
  const double E = 50e6, nu = 0.3, step_stress = E * 1e-4 / 2; // ~2.5 kPa of sigma_yy a step
  NewtonSettings newton;
  newton.tolerance = 1e-10, newton.max_iterations = 20, newton.line_search = false;
  const unsigned steps = 6;
  const RoughElastic smooth(E, nu, 0.0), rough(E, nu, 1e-3 * step_stress),
      rougher(E, nu, 1e-2 * step_stress);
  const UnconfinedRun exact = compress(smooth, newton, steps);
  ASSERT_TRUE(exact.converged);
  EXPECT_FALSE(compress(rough, newton, steps).converged); // stuck at its floor
  newton.noise_factor = 2;
  const UnconfinedRun a = compress(rough, newton, steps), b = compress(rougher, newton, steps);
  ASSERT_TRUE(a.converged);
  ASSERT_TRUE(b.converged);
  EXPECT_EQ(a.at_floor, steps);
  EXPECT_EQ(b.at_floor, steps);
  for (unsigned k = 0; k < steps; ++k) {
    // Ten times the roughness, ten times the floor (within the scatter of 3 x 8 points).
    EXPECT_GT(a.noise[k], 0.0) << k;
    EXPECT_GT(b.noise[k] / a.noise[k], 4.0) << k;
    EXPECT_LT(b.noise[k] / a.noise[k], 25.0) << k;
    EXPECT_NEAR(b.stress[k], exact.stress[k], 0.05 * step_stress * (k + 1)) << k;
    std::printf("step %u: noise floor %.2e (roughness 1e-3 of a step), %.2e (1e-2)\n", k + 1,
                a.noise[k], b.noise[k]);
  }

  // A smooth law with a quadratic response and its initial stiffness as tangent: many
  // iterations, and a floor of zero (the third difference cancels the quadratic part, where a
  // second difference read 1e-8 of the forces), so nothing is accepted early.
  const Quadratic quadratic(E, nu, 1e-3);
  newton.noise_factor = 0, newton.tolerance = 1e-11, newton.max_iterations = 100;
  const UnconfinedRun plain = compress(quadratic, newton, steps);
  newton.noise_factor = 2;
  const UnconfinedRun probed = compress(quadratic, newton, steps);
  ASSERT_TRUE(plain.converged);
  ASSERT_TRUE(probed.converged);
  EXPECT_EQ(probed.at_floor, 0u);
  for (unsigned k = 0; k < steps; ++k) {
    EXPECT_EQ(probed.stress[k], plain.stress[k]) << k;
    EXPECT_LT(probed.noise[k], 1e-12) << k;
  }
  EXPECT_GT(probed.iterations, steps * kNoiseProbeIteration); // it probed every step
}

int main(int argc, char** argv) {
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) != 0)
    delete ::testing::UnitTest::GetInstance()->listeners().Release(
        ::testing::UnitTest::GetInstance()->listeners().default_result_printer());
  return RUN_ALL_TESTS();
}
