#include "coupling/rev.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "analysis/bursts.hpp"
#include "base/error.hpp"
#include "dem/contacts.hpp"

namespace mesogran::coupling {

Eigen::Vector3d voigt(const Matrix2& s) {
  return {s(0, 0), s(1, 1), 0.5 * (s(0, 1) + s(1, 0))};
}

double deviator_q(const Matrix2& s) {
  const double half = 0.5 * (s(0, 0) - s(1, 1)), shear = 0.5 * (s(0, 1) + s(1, 0));
  return 2 * std::sqrt(half * half + shear * shear);
}

double pressure_p(const Matrix2& s) {
  return -0.5 * (s(0, 0) + s(1, 1));
}

Matrix2 from_voigt(const Eigen::Vector3d& v) {
  Matrix2 m;
  m << v(0), v(2), v(2), v(1);
  return m;
}

Rev::Rev(dem::Simulation s) : sim(std::move(s)) {
  MESOGRAN_REQUIRE(sim.cell.periodic_x && sim.cell.periodic_y,
                   "an REV must be a fully periodic cell");
  sim.cell.L.setZero();
  // Every call ends on a measured step, which checks for blow-up before the stress is used;
  // the periodic measured steps in between (4 % of a call) would add nothing.
  sim.diagnostics_interval = std::numeric_limits<long>::max();
}

RevCall Rev::deform(const Matrix2& dgrad, const RevDriving& d) {
  const auto t0 = std::chrono::steady_clock::now();
  RevCall call;
  MESOGRAN_REQUIRE(dgrad.allFinite(), "REV strain increment is not finite");
  const double largest = dgrad.cwiseAbs().maxCoeff();
  if (largest > 0) {
    const long n =
        std::max(d.min_steps, static_cast<long>(std::ceil(d.steps_per_strain * largest)));
    if (n > d.max_steps)
      throw NumericalError("REV strain increment " + std::to_string(largest) + " needs " +
                           std::to_string(n) + " DEM steps (max " + std::to_string(d.max_steps) +
                           "): the load step is too large");
    for (long k = 0; k < n; ++k) {
      // Rate from the current dt, so that sum dt L = dgrad even if dt is re-evaluated.
      sim.cell.L = dgrad / (static_cast<double>(n) * sim.dt);
      sim.advance(false);
    }
    sim.cell.L.setZero();
    call.strain_steps = n;
    strain_ += 0.5 * (dgrad + dgrad.transpose());
  }
  // Forces of a step are those of the positions before its move: one measured step at rest
  // gives the stress of the strained configuration.
  sim.advance(true);
  call.relax_steps = 1;
  if (d.relax_max_steps > 0) {
    call.steady = false;
    Matrix2 previous = stress(d.kinetic_stress);
    const long every = std::max(1L, d.check_interval);
    while (call.relax_steps < d.relax_max_steps) {
      for (long k = 0; k < every; ++k)
        sim.advance(k + 1 == every);
      call.relax_steps += every;
      const Matrix2 now = stress(d.kinetic_stress);
      const bool stress_steady = (now - previous).norm() <= d.stress_tolerance * now.norm();
      previous = now;
      if (stress_steady && sim.unbalanced_force() <= d.unbalanced_tolerance) {
        call.steady = true;
        break;
      }
    }
  }
  const Matrix2 s = stress(d.kinetic_stress);
  if (!s.allFinite()) throw NumericalError("REV stress is not finite");
  call.kinetic = kinetic_energy();
  call.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return call;
}

Matrix2 Rev::stress(bool kinetic) const {
  const Matrix2 s = sim.stress(kinetic); // compression positive
  return -0.5 * (s + s.transpose());
}

double Rev::kinetic_energy() const {
  const std::vector<double> ek = analysis::grain_kinetic_energies(sim.grains); // (3.9)
  return std::accumulate(ek.begin(), ek.end(), 0.0);
}

Tangent3 Rev::contact_tangent(bool exclude_sliding) const {
  const dem::ContactList c = dem::active_contacts(sim);
  // C_ijkl = sum_c (kn n_i n_k + kt t_i t_k) l_j l_l / V: an affine increment moves the
  // contact by d grad u . l and the contact answers with its normal and tangential stiffness.
  double C[2][2][2][2] = {};
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.j[k] < 0) continue; // an REV has no walls
    const Eigen::Vector2d n(c.nx[k], c.ny[k]), t(-c.ny[k], c.nx[k]);
    const Eigen::Vector2d l = (c.ai[k] + c.aj[k]) * n;
    const bool sliding =
        exclude_sliding && std::fabs(c.ft[k]) >= sim.law.friction * c.fn[k] * (1 - 1e-9);
    const double kt = sliding ? 0.0 : c.kt[k];
    const Eigen::Matrix2d A = c.kn[k] * n * n.transpose() + kt * t * t.transpose();
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int a = 0; a < 2; ++a)
          for (int b = 0; b < 2; ++b)
            C[i][j][a][b] += A(i, a) * l(j) * l(b);
  }
  const double volume = sim.cell.area() * sim.thickness;
  const int ii[3] = {0, 1, 0}, jj[3] = {0, 1, 1};
  Tangent3 m;
  for (int r = 0; r < 3; ++r)
    for (int s = 0; s < 3; ++s) {
      const int i = ii[r], j = jj[r], k = ii[s], l = jj[s];
      const double row = 0.5 * (C[i][j][k][l] + C[j][i][k][l]);
      const double row_t = 0.5 * (C[i][j][l][k] + C[j][i][l][k]);
      m(r, s) = (k == l ? row : row + row_t) / volume;
    }
  return m;
}

Tangent3 perturbation_tangent(const Rev& rev, const Matrix2& dgrad, const RevDriving& driving,
                              double delta) {
  MESOGRAN_REQUIRE(delta != 0, "perturbation size must not be zero");
  Rev base = rev;
  base.deform(dgrad, driving);
  const Eigen::Vector3d s0 = voigt(base.stress(driving.kinetic_stress));
  Tangent3 m;
  for (int b = 0; b < 3; ++b) {
    Matrix2 e = Matrix2::Zero();
    if (b < 2)
      e(b, b) = delta;
    else
      e(0, 1) = e(1, 0) = delta;
    Rev probe = rev;
    probe.deform(dgrad + e, driving);
    m.col(b) = (voigt(probe.stress(driving.kinetic_stress)) - s0) / delta;
  }
  return m;
}

} // namespace mesogran::coupling
