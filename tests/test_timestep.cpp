// Critical time step: the Gershgorin bound (2.26-2.27) must not exceed the true limit 2/w_max,
// computed here from the assembled stiffness of a small packing, and must scale as 1/sqrt(kn).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "dem/packing.hpp"
#include "dem/timestep.hpp"

using namespace mesogran::dem;

// Dense 3-DOF-per-grain stiffness of the current contacts (free grains, walls fixed).
static double true_critical_dt(const Simulation& sim) {
  const auto& g = sim.grains;
  const int n = static_cast<int>(g.size());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  const double alpha = sim.law.tangential.stiffness_ratio;
  auto add = [&](int i, int j, double kn, double nx, double ny, double ai, double aj) {
    // Relative displacement of j wrt i at the contact: B q; energy 1/2 q^T B^T k B q.
    const double tx = -ny, ty = nx, kt = alpha * kn;
    Eigen::VectorXd bn = Eigen::VectorXd::Zero(3 * n), bt = Eigen::VectorXd::Zero(3 * n);
    bn(3 * i) = -nx;
    bn(3 * i + 1) = -ny;
    bt(3 * i) = -tx;
    bt(3 * i + 1) = -ty;
    bt(3 * i + 2) = -ai;
    if (j >= 0) {
      bn(3 * j) = nx;
      bn(3 * j + 1) = ny;
      bt(3 * j) = tx;
      bt(3 * j + 1) = ty;
      bt(3 * j + 2) = -aj;
    }
    K += kn * bn * bn.transpose() + kt * bt * bt.transpose();
  };
  for (int i = 0; i < n; ++i)
    for (std::uint32_t k = sim.pairs.start[i]; k < sim.pairs.start[i + 1]; ++k) {
      const int j = static_cast<int>(sim.pairs.j[k]);
      const double dx = g.x[j] - g.x[i], dy = g.y[j] - g.y[i], d = std::hypot(dx, dy);
      if (d >= g.r[i] + g.r[j]) continue;
      add(i, j, sim.law.normal.stiffness(g.r[i], g.r[j]), dx / d, dy / d, g.r[i], g.r[j]);
    }
  for (const Wall& w : sim.walls)
    for (std::uint32_t i : w.candidates) {
      const double c = w.axis == 0 ? g.x[i] : g.y[i];
      if (g.r[i] - w.side * (c - w.position) <= 0) continue;
      add(static_cast<int>(i), -1, sim.law.normal.wall_stiffness(g.r[i]),
          w.axis == 0 ? -w.side : 0.0, w.axis == 1 ? -w.side : 0.0, g.r[i], 0);
    }
  Eigen::VectorXd minv(3 * n);
  for (int i = 0; i < n; ++i) {
    minv(3 * i) = minv(3 * i + 1) = 1.0 / std::sqrt(g.m[i]);
    minv(3 * i + 2) = 1.0 / std::sqrt(g.J[i]);
  }
  const Eigen::MatrixXd A = minv.asDiagonal() * K * minv.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A);
  return 2.0 / std::sqrt(es.eigenvalues().maxCoeff());
}

TEST(TimeStep, GershgorinBoundIsSafeAndNotTooPessimistic) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 120;
  Box box = make_cloud(sim, spec);
  add_box_walls(sim, box, 0.0);
  sim.local_damping = 0.3;
  sim.initialize();
  compress_isotropic(sim, 2e5, 0.05, 0.05, 20000);
  build_neighbors(sim.grains, sim.walls, sim.cell, sim.pairs, sim.neighbor);
  const double bound = gershgorin_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
  const double exact = true_critical_dt(sim);
  EXPECT_LE(bound, exact);
  EXPECT_GT(bound, 0.3 * exact);
}

TEST(TimeStep, ScalesWithInverseSquareRootOfStiffness) {
  Simulation a, b;
  CloudSpec spec;
  spec.count = 50;
  make_cloud(a, spec);
  make_cloud(b, spec);
  b.law.normal.young *= 1000;
  const double ta = pwave_timestep(a.grains, a.law.normal),
               tb = pwave_timestep(b.grains, b.law.normal);
  EXPECT_NEAR(ta / tb, std::sqrt(1000.0), 1e-9);
}
