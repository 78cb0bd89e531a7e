#include "apps/verify/fem_cases.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "fem/constitutive.hpp"
#include "fem/geometry.hpp"
#include "fem/solid.hpp"

namespace mesogran::app {

// u_x = u_y = A sin(pi x) sin(pi y) on [0, 1]^2, fixed boundary, linear elasticity in plane
// strain; the body force is f = -mu Laplace(u) - (lambda + mu) grad div u, so that the exact
// solution is known. Q1 and Q2 on 4 to 32 cells a side: L2 rate p + 1, energy rate p.
VerifyResult case_manufactured_solution() {
  const double A = 1e-3, E = 1e7, nu = 0.3, pi = M_PI;
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  const auto exact = [=](const dealii::Point<2>& p) {
    fem::Vec2 u;
    u[0] = u[1] = A * std::sin(pi * p[0]) * std::sin(pi * p[1]);
    return u;
  };
  const auto strain = [=](const dealii::Point<2>& p) {
    const double sx = std::sin(pi * p[0]), sy = std::sin(pi * p[1]);
    const double cx = std::cos(pi * p[0]), cy = std::cos(pi * p[1]);
    dealii::SymmetricTensor<2, 2> e;
    e[0][0] = A * pi * cx * sy, e[1][1] = A * pi * sx * cy;
    e[0][1] = 0.5 * A * pi * (sx * cy + cx * sy);
    return e;
  };
  const auto force = [=](const dealii::Point<2>& p) {
    const double sx = std::sin(pi * p[0]), sy = std::sin(pi * p[1]);
    const double cx = std::cos(pi * p[0]), cy = std::cos(pi * p[1]);
    fem::Vec2 f;
    f[0] = f[1] = A * pi * pi * (2 * mu * sx * sy - (lambda + mu) * (cx * cy - sx * sy));
    return f;
  };
  const fem::LinearElastic law(E, nu);
  VerifyResult res;
  std::string rates;
  for (unsigned degree : {1u, 2u}) {
    double previous[2] = {0, 0}, rate[2] = {0, 0};
    for (unsigned n : {4u, 8u, 16u, 32u}) {
      const auto t0 = std::chrono::steady_clock::now();
      fem::Triangulation tria(MPI_COMM_WORLD);
      fem::make_rectangle(tria, 1.0, 1.0, n, n);
      std::vector<fem::DisplacementBC> bcs;
      for (unsigned id : {fem::kLeft, fem::kRight, fem::kBottom, fem::kSurface})
        bcs.push_back({id, true, true, {}, {}});
      fem::QuasiStaticSolid solid(tria, law, 0.0, degree, bcs, {});
      solid.set_body_force(force);
      const fem::StepReport r = solid.solve(fem::Vec2());
      if (!r.converged) {
        res.passed = false;
        res.verdict = "Newton failed: " + r.failure;
        return res;
      }
      solid.commit();
      const auto [l2, energy] = solid.errors(exact, strain);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double err[2] = {l2, energy};
      const char* name[2] = {"L2 error of u", "energy error"};
      // Relative to the norms of the discrete solution itself.
      const auto [u_l2, u_energy] =
          solid.errors([](const dealii::Point<2>&) { return fem::Vec2(); },
                       [](const dealii::Point<2>&) { return dealii::SymmetricTensor<2, 2>(); });
      const double norm[2] = {u_l2, u_energy};
      for (int k = 0; k < 2; ++k) {
        rate[k] = previous[k] > 0 ? std::log2(previous[k] / err[k]) : 0.0;
        previous[k] = err[k];
        char q[64], h[32];
        std::snprintf(q, sizeof q, "Q%u %s (rate %.2f)", degree, name[k], rate[k]);
        std::snprintf(h, sizeof h, "%ux%u cells", n, n);
        res.rows.push_back({"i", q, h, err[k], 0.0, err[k] / norm[k], seconds});
      }
    }
    const double want[2] = {degree + 1.0, static_cast<double>(degree)};
    char buf[96];
    std::snprintf(buf, sizeof buf, "Q%u: L2 %.3f (optimal %.0f), energy %.3f (optimal %.0f); ",
                  degree, rate[0], want[0], rate[1], want[1]);
    rates += buf;
    for (int k = 0; k < 2; ++k)
      if (std::fabs(rate[k] - want[k]) > 0.1) res.passed = false;
  }
  res.verdict = "rates between 16 and 32 cells a side: " + rates + "tolerance 0.1";
  return res;
}

} // namespace mesogran::app
