// Arc-length control with the body load's factor as the unknown (fem/solid.hpp,
// LoadArcLengthControl), on the infinite slope of test_solid.cpp (a periodic layer on a rigid
// base under gravity tilted by beta, its factor lambda the load): elastic steps are exact, a
// perfectly plastic layer is taken to the plateau that displacement control of its surface
// finds, and a layer with cohesion softening is followed past its peak to twice the surface
// displacement there, on to its residual strength, also when past the limit point the surface's
// advance is prescribed instead (Past peak control). Run serial and with mpirun -n 2.
#include <gtest/gtest.h>

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "fem/constitutive.hpp"
#include "fem/geometry.hpp"
#include "fem/mohr_coulomb.hpp"
#include "fem/solid.hpp"

using namespace mesogran::fem;

namespace {

const double H = 5, rho = 2000, g = 9.81, E = 1e7, nu = 0.3, c = 1e4, phi = 30, beta = 35;
const double pi = std::acos(-1.0), sb = std::sin(beta * pi / 180), cb = std::cos(beta * pi / 180);
const dealii::Point<2> top(0.5, H);

Vec2 tilted(double lambda) {
  Vec2 v;
  v[0] = lambda * g * sb, v[1] = -lambda * g * cb;
  return v;
}

// Elastic surface displacement downslope per unit load factor: integral of tau / G.
double per_lambda() {
  return rho * g * sb * H * H / (2 * (E / (2 * (1 + nu))));
}

struct Path {
  std::vector<double> lambda, u; // load factor and downslope surface displacement per step
  bool converged = true;
  std::size_t peak() const {
    return std::max_element(lambda.begin(), lambda.end()) - lambda.begin();
  }
};

// The first step under load control at lambda0, then arc-length steps of length (m, rms)
// until the surface has moved u_end or steps are done.
Path follow(const ConstitutiveLaw& law, unsigned cells, double lambda0, double length, double u_end,
            unsigned steps) {
  Triangulation tria(MPI_COMM_WORLD);
  make_layer(tria, 1.0, H, 2, cells);
  const std::vector<DisplacementBC> bcs{{kBottom, true, true, {}, {}}};
  QuasiStaticSolid solid(tria, law, rho, 2, bcs, {}, true);
  Path p;
  double lambda = lambda0, before = 0;
  StepReport r = solid.solve(tilted(lambda));
  for (unsigned k = 0; r.converged; ++k) {
    solid.commit();
    p.lambda.push_back(lambda);
    p.u.push_back(solid.displacement_near(top)[0]);
    if (k == steps || p.u.back() >= u_end) return p;
    const double increment = lambda - before;
    before = lambda;
    r = solid.solve(tilted, lambda, LoadArcLengthControl{length, increment});
  }
  ADD_FAILURE() << "step " << p.lambda.size() << ": " << r.failure;
  p.converged = false;
  return p;
}

// The same path, but once the load fell 0.1 % below its peak each step prescribes the surface's
// advance by du along its motion since the peak, starting from the last step (the scenes'
// Past peak control = displacement).
Path follow_then_advance(const ConstitutiveLaw& law, unsigned cells, double lambda0, double length,
                         double du, double u_end, unsigned steps) {
  Triangulation tria(MPI_COMM_WORLD);
  make_layer(tria, 1.0, H, 2, cells);
  const std::vector<DisplacementBC> bcs{{kBottom, true, true, {}, {}}};
  QuasiStaticSolid solid(tria, law, rho, 2, bcs, {}, true);
  Path p;
  double lambda = lambda0, before = 0, peak = 0;
  Vec2 at_peak;
  StepReport r = solid.solve(tilted(lambda));
  for (unsigned k = 0; r.converged; ++k) {
    solid.commit();
    p.lambda.push_back(lambda);
    const Vec2 u = solid.displacement_near(top);
    p.u.push_back(u[0]);
    if (lambda > peak) peak = lambda, at_peak = u;
    if (k == steps || p.u.back() >= u_end) return p;
    const double increment = lambda - before;
    before = lambda;
    if (lambda < (1 - 1e-3) * peak) {
      DisplacementControl c{top, 0, du, u - at_peak};
      c.from_last_step = true, c.last_load_increment = increment;
      r = solid.solve(tilted, lambda, c);
    } else {
      r = solid.solve(tilted, lambda, LoadArcLengthControl{length, increment});
    }
  }
  ADD_FAILURE() << "step " << p.lambda.size() << ": " << r.failure;
  p.converged = false;
  return p;
}

// The largest load factor that displacement control of the surface reaches, steps of du.
double plateau_by_displacement(const ConstitutiveLaw& law, unsigned cells, double du,
                               unsigned steps) {
  Triangulation tria(MPI_COMM_WORLD);
  make_layer(tria, 1.0, H, 2, cells);
  const std::vector<DisplacementBC> bcs{{kBottom, true, true, {}, {}}};
  QuasiStaticSolid solid(tria, law, rho, 2, bcs, {}, true);
  double lambda = 0, best = 0;
  for (unsigned k = 0; k < steps; ++k) {
    const StepReport r = solid.solve(tilted, lambda, DisplacementControl{top, 0, du, {}});
    if (!r.converged) break;
    solid.commit();
    best = std::max(best, lambda);
  }
  return best;
}

// rms nodal displacement of an elastic step of the layer from 0 to lambda (m): the length
// unit of the arc, about a third of the surface displacement (linear in depth, two
// components).
double elastic_rms(double lambda) {
  return 0.4 * lambda * per_lambda();
}

// The layer whose cohesion softens from c to 0.3 c, the residual plateau lambda_r of the
// perfectly plastic law with 0.3 c (displacement control) and a first load factor below it.
struct SofteningLayer {
  static DruckerPragerParameters parameters(double cohesion, double softening) {
    DruckerPragerParameters p{E, nu, cohesion, phi, 0.0};
    p.softening = softening, p.residual_cohesion = 0.3 * c;
    return p;
  }
  DruckerPrager soft{parameters(c, 2e5)};
  double lambda_r = plateau_by_displacement(DruckerPrager(parameters(0.3 * c, 0)), 10, 2e-3, 40);
  double lambda0 = 0.25 * lambda_r / 0.3;
};

} // namespace

TEST(LoadArcLength, ElasticStepsAreExactAndThePlasticPlateauIsDisplacementControls) {
  const MohrCoulomb law({E, nu, c, phi, 0.0});
  const double collapse =
      c * std::cos(phi * pi / 180) / (rho * g * H * (sb - cb * std::sin(phi * pi / 180)));
  const double lambda0 = 0.25 * collapse;
  const Path p = follow(law, 10, lambda0, elastic_rms(lambda0), 6 * collapse * per_lambda(), 80);
  ASSERT_TRUE(p.converged);
  // The second step is elastic: u / lambda is the first step's (Q2 holds it exactly).
  ASSERT_GE(p.lambda.size(), 3u);
  EXPECT_GT(p.lambda[1], p.lambda[0]);
  EXPECT_NEAR(p.u[1] / p.lambda[1], p.u[0] / p.lambda[0], 1e-8 * p.u[0] / p.lambda[0]);
  // Then the plateau: no softening, so lambda never falls, and it levels at what displacement
  // control of the surface finds on the same mesh (both about 2.9 % above Davis's lambda*).
  for (std::size_t k = 1; k < p.lambda.size(); ++k)
    EXPECT_GE(p.lambda[k], p.lambda[k - 1] * (1 - 1e-6)) << "step " << k;
  const double by_u = plateau_by_displacement(law, 10, 0.25 * collapse * per_lambda(), 24);
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    std::printf("plateau %.6f (arc length, %zu steps), %.6f (displacement control), lambda* %.6f\n",
                p.lambda.back(), p.lambda.size(), by_u, collapse);
  EXPECT_NEAR(p.lambda.back(), by_u, 1e-3 * by_u);
  EXPECT_GT(p.u.back(), 5 * collapse * per_lambda());
}

TEST(LoadArcLength, FollowsASofteningLayerPastItsPeakToItsResidualStrength) {
  const SofteningLayer layer;
  const DruckerPrager& soft = layer.soft;
  const double lambda_r = layer.lambda_r, lambda0 = layer.lambda0;
  const Path p = follow(soft, 10, lambda0, 0.5 * elastic_rms(lambda0), 0.06, 80);
  ASSERT_TRUE(p.converged);
  const std::size_t k = p.peak();
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    std::printf("peak %.6f at u = %.5f m (step %zu); end %.6f at u = %.5f m after %zu steps; "
                "residual plateau %.6f\n",
                p.lambda[k], p.u[k], k, p.lambda.back(), p.u.back(), p.lambda.size(), lambda_r);
  // A peak inside the path, then the load falls (by half: c_r is 0.3 c) while the surface
  // moves on, to at least twice its displacement at the peak.
  ASSERT_GT(k, 0u);
  ASSERT_LT(k + 1, p.lambda.size());
  EXPECT_LT(p.lambda.back(), 0.6 * p.lambda[k]);
  EXPECT_GE(p.u.back(), 2 * p.u[k]);
  for (std::size_t i = 1; i < p.u.size(); ++i)
    EXPECT_GT(p.u[i], p.u[i - 1]) << "step " << i; // no snap-back of the surface here
  // Where the base has softened to c_r the layer carries what the perfectly plastic law with
  // c_r carries (its plateau under displacement control).
  EXPECT_NEAR(p.lambda.back(), lambda_r, 1e-3 * lambda_r);
}

// Past the limit point the surface's prescribed advance (along its motion since the peak, from
// the last step) takes the layer down its softening branch to the same residual strength as
// arc length, the surface moving on at every step. (The branch in between is not compared point
// by point: which base points soften and which unload depends on the steps, as a finer arc
// length moves the peak itself by 2 %.)
TEST(LoadArcLength, PastTheLimitPointAnAdvanceOfTheSurfaceFollowsTheSameBranch) {
  const SofteningLayer layer;
  const DruckerPrager& soft = layer.soft;
  const double lambda_r = layer.lambda_r, lambda0 = layer.lambda0;
  const double length = 0.5 * elastic_rms(lambda0);
  const Path a = follow(soft, 10, lambda0, length, 0.06, 80);
  const Path b = follow_then_advance(soft, 10, lambda0, length, 2e-3, 0.06, 80);
  ASSERT_TRUE(a.converged && b.converged);
  const std::size_t k = b.peak();
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    std::printf("advance past the limit: peak %.6f (arc length %.6f), end %.6f at u = %.5f m "
                "after %zu steps (arc length: %.6f after %zu)\n",
                b.lambda[k], a.lambda[a.peak()], b.lambda.back(), b.u.back(), b.lambda.size(),
                a.lambda.back(), a.lambda.size());
  // The same steps up to the limit point, so the same peak.
  EXPECT_NEAR(b.lambda[k], a.lambda[a.peak()], 1e-9 * a.lambda[a.peak()]);
  ASSERT_GT(k, 0u);
  EXPECT_GE(b.u.back(), 2 * b.u[k]);
  for (std::size_t i = 1; i < b.u.size(); ++i)
    EXPECT_GT(b.u[i], b.u[i - 1]) << "step " << i;
  for (std::size_t i = k + 1; i < b.u.size(); ++i)
    EXPECT_LT(b.lambda[i], b.lambda[k]) << "step " << i;
  EXPECT_NEAR(b.lambda.back(), lambda_r, 1e-3 * lambda_r);
}
