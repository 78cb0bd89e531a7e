#include "dem/integrator.hpp"

#include <cmath>

namespace mesogran::dem {

namespace {

inline double sgn(double v) { return static_cast<double>((v > 0) - (v < 0)); }

// One degree of freedom: returns the new half-step velocity; f is the undamped resultant.
// Damping (2.29): dF = -lambda sign(F (v + a dt/2)) F.
inline double advance_dof(double v, double f, double inv_mass, double lambda, double dt,
                          double& damping_power_dt, double& vbar) {
  const double fd = f * (1.0 - lambda * sgn(f * (v + 0.5 * dt * f * inv_mass)));
  const double vnew = v + dt * fd * inv_mass; // (2.22), (2.25)
  vbar = 0.5 * (v + vnew);
  damping_power_dt += (f - fd) * vbar * dt;
  return vnew;
}

} // namespace

void leapfrog(Grains& g, const Cell& cell, const Eigen::Vector2d& gravity, double lambda, double dt,
              IntegrationTally& tally) {
  const std::size_t n = g.size();
  const bool affine = cell.deforming();
  const double gx = gravity.x(), gy = gravity.y();
  double kinetic = 0, damping = 0, wg = 0, wimp = 0, resultant = 0;
  long free_grains = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double m = g.m[i], inv_m = 1.0 / m, inv_J = 1.0 / g.J[i];
    const std::uint8_t b = g.blocked[i];
    const double fx = g.fx[i] + m * gx, fy = g.fy[i] + m * gy, tq = g.tq[i];
    double vbx, vby, vbw;
    if (!(b & kBlockX)) {
      g.vx[i] = advance_dof(g.vx[i], fx, inv_m, lambda, dt, damping, vbx);
      wg += m * gx * vbx * dt;
    } else {
      vbx = g.vx[i];
      wimp -= g.fx[i] * vbx * dt; // the driver pushes against the contacts
    }
    if (!(b & kBlockY)) {
      g.vy[i] = advance_dof(g.vy[i], fy, inv_m, lambda, dt, damping, vby);
      wg += m * gy * vby * dt;
    } else {
      vby = g.vy[i];
      wimp -= g.fy[i] * vby * dt;
    }
    if (!(b & kBlockRot)) {
      g.w[i] = advance_dof(g.w[i], tq, inv_J, lambda, dt, damping, vbw);
    } else {
      vbw = g.w[i];
      wimp -= tq * vbw * dt;
    }
    if (b == kFree) {
      resultant += std::sqrt(fx * fx + fy * fy);
      ++free_grains;
    }
    kinetic += 0.5 * m * (vbx * vbx + vby * vby) + 0.5 * g.J[i] * vbw * vbw; // (3.9)
    double ux = g.vx[i], uy = g.vy[i];
    if (affine) { // grains ride the cell's affine field, v = v' + L (x - origin)
      const double rx = g.x[i] - cell.origin.x(), ry = g.y[i] - cell.origin.y();
      ux += cell.L(0, 0) * rx + cell.L(0, 1) * ry;
      uy += cell.L(1, 0) * rx + cell.L(1, 1) * ry;
    }
    g.x[i] += ux * dt; // (2.23)
    g.y[i] += uy * dt;
    g.theta[i] += g.w[i] * dt;
  }
  tally.kinetic += kinetic;
  tally.damping += damping;
  tally.work_gravity += wg;
  tally.work_imposed += wimp;
  tally.sum_resultant += resultant;
  tally.free_grains += free_grains;
}

} // namespace mesogran::dem
