#include "dem/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <omp.h>
#include <type_traits>

#include "dem/neighbor_list.hpp"

namespace mesogran::dem {

namespace {

// One degree of freedom: returns the new half-step velocity; f is the undamped resultant.
// Damping (2.29): dF = -lambda sign(F (v + a dt/2)) F. vbar is the force-time velocity.
inline double advance_dof(double v, double f, double inv_mass, double lambda, double dt,
                          double& damping_work, double& vbar) {
  // copysign instead of sign(): branch-free, so the loop vectorises. They differ only when
  // F (v + a dt/2) = 0 exactly, i.e. F = 0, where both give dF = 0.
  const double fd = f * (1.0 - lambda * std::copysign(1.0, f * (v + 0.5 * dt * f * inv_mass)));
  const double vnew = v + dt * fd * inv_mass; // (2.22), (2.25)
  vbar = 0.5 * (v + vnew);
  damping_work += (f - fd) * vbar * dt;
  return vnew;
}

// The all-free loop. Full adds gravity, kinetic energy and resultants; Affine moves the
// grains with the cell's velocity gradient L about origin o as well (an REV being strained).
struct AffineField {
  double l00 = 0, l01 = 0, l10 = 0, l11 = 0, ox = 0, oy = 0;
};
template <bool Full, bool Affine>
void free_fast(const double* __restrict m, const double* __restrict J,
               const double* __restrict inv_m, const double* __restrict inv_J,
               const double* __restrict fxs, const double* __restrict fys,
               const double* __restrict tqs, double* __restrict vx, double* __restrict vy,
               double* __restrict w, double* __restrict x, double* __restrict y,
               double* __restrict theta, double gx, double gy, double lambda, double dt,
               std::size_t i0, std::size_t i1, double& kinetic_out, double& damping_out,
               double& wg_out, double& resultant_out, AffineField a) {
  double kinetic = 0, damping = 0, wg = 0, resultant = 0;
#pragma omp simd reduction(+ : kinetic, damping, wg, resultant)
  for (std::size_t i = i0; i < i1; ++i) {
    double fx = fxs[i], fy = fys[i];
    if constexpr (Full) {
      fx += m[i] * gx;
      fy += m[i] * gy;
    }
    const double tq = tqs[i];
    double vbx, vby, vbw, dx = 0, dy = 0, dw = 0;
    vx[i] = advance_dof(vx[i], fx, inv_m[i], lambda, dt, dx, vbx);
    vy[i] = advance_dof(vy[i], fy, inv_m[i], lambda, dt, dy, vby);
    w[i] = advance_dof(w[i], tq, inv_J[i], lambda, dt, dw, vbw);
    damping += dx + dy + dw;
    if constexpr (Full) {
      wg += m[i] * (gx * vbx + gy * vby) * dt;
      resultant += std::sqrt(fx * fx + fy * fy);
      kinetic += 0.5 * m[i] * (vbx * vbx + vby * vby) + 0.5 * J[i] * vbw * vbw; // (3.9)
    }
    double ux = vx[i], uy = vy[i];
    if constexpr (Affine) { // v = v' + L (x - origin)
      const double rx = x[i] - a.ox, ry = y[i] - a.oy;
      ux += a.l00 * rx + a.l01 * ry;
      uy += a.l10 * rx + a.l11 * ry;
    }
    x[i] += ux * dt; // (2.23)
    y[i] += uy * dt;
    theta[i] += w[i] * dt;
  }
  kinetic_out += kinetic;
  damping_out += damping;
  wg_out += wg;
  resultant_out += resultant;
}

// Grains [i0, i1), some of them blocked: one branch per grain.
void mixed_range(Grains& g, const Cell& cell, const Eigen::Vector2d& gravity, double lambda,
                 double dt, IntegrationTally& tally, bool measure, std::size_t i0, std::size_t i1) {
  const bool affine = cell.deforming();
  const double gx = gravity.x(), gy = gravity.y();
  double* __restrict x = g.x.data();
  double* __restrict y = g.y.data();
  double* __restrict vx = g.vx.data();
  double* __restrict vy = g.vy.data();
  double* __restrict w = g.w.data();
  double* __restrict theta = g.theta.data();
  const double* __restrict m = g.m.data();
  const double* __restrict J = g.J.data();
  const double* __restrict inv_m = g.inv_m.data();
  const double* __restrict inv_J = g.inv_J.data();
  const double* __restrict fxs = g.fx.data();
  const double* __restrict fys = g.fy.data();
  const double* __restrict tqs = g.tq.data();
  const std::uint8_t* __restrict blocked = g.blocked.data();
  double kinetic = 0, damping = 0, wg = 0, wimp = 0, resultant = 0;
  long free_grains = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    const std::uint8_t b = blocked[i];
    const double fx = fxs[i] + m[i] * gx, fy = fys[i] + m[i] * gy, tq = tqs[i];
    double vbx, vby, vbw;
    if (b == kFree) { // the common case, without per-DOF branches
      vx[i] = advance_dof(vx[i], fx, inv_m[i], lambda, dt, damping, vbx);
      vy[i] = advance_dof(vy[i], fy, inv_m[i], lambda, dt, damping, vby);
      w[i] = advance_dof(w[i], tq, inv_J[i], lambda, dt, damping, vbw);
      wg += m[i] * (gx * vbx + gy * vby) * dt;
      if (measure) {
        resultant += std::sqrt(fx * fx + fy * fy);
        ++free_grains;
      }
    } else {
      // Blocked DOFs keep their imposed velocity; the driver works against the contacts.
      if (!(b & kBlockX)) {
        vx[i] = advance_dof(vx[i], fx, inv_m[i], lambda, dt, damping, vbx);
        wg += m[i] * gx * vbx * dt;
      } else {
        vbx = vx[i];
        wimp -= fxs[i] * vbx * dt;
      }
      if (!(b & kBlockY)) {
        vy[i] = advance_dof(vy[i], fy, inv_m[i], lambda, dt, damping, vby);
        wg += m[i] * gy * vby * dt;
      } else {
        vby = vy[i];
        wimp -= fys[i] * vby * dt;
      }
      if (!(b & kBlockRot)) {
        w[i] = advance_dof(w[i], tq, inv_J[i], lambda, dt, damping, vbw);
      } else {
        vbw = w[i];
        wimp -= tq * vbw * dt;
      }
    }
    kinetic += 0.5 * m[i] * (vbx * vbx + vby * vby) + 0.5 * J[i] * vbw * vbw; // (3.9)
    double ux = vx[i], uy = vy[i];
    if (affine) { // grains ride the cell's affine field, v = v' + L (x - origin)
      const double rx = x[i] - cell.origin.x(), ry = y[i] - cell.origin.y();
      ux += cell.L(0, 0) * rx + cell.L(0, 1) * ry;
      uy += cell.L(1, 0) * rx + cell.L(1, 1) * ry;
    }
    x[i] += ux * dt; // (2.23)
    y[i] += uy * dt;
    theta[i] += w[i] * dt;
  }
  tally.kinetic += kinetic;
  tally.damping += damping;
  tally.work_gravity += wg;
  tally.work_imposed += wimp;
  tally.sum_resultant += resultant;
  tally.free_grains += free_grains;
}

// Grains [i0, i1), none blocked: no branch in the loop body, so the reductions vectorise (omp
// simd). Without gravity and off measured steps it does not even read the masses.
void free_range(Grains& g, const Cell& cell, const Eigen::Vector2d& gravity, double lambda,
                double dt, IntegrationTally& tally, bool measure, std::size_t i0, std::size_t i1) {
  const double gx = gravity.x(), gy = gravity.y();
  const bool full = measure || gx != 0.0 || gy != 0.0, affine = cell.deforming();
  AffineField a;
  if (affine)
    a = {cell.L(0, 0), cell.L(0, 1), cell.L(1, 0), cell.L(1, 1), cell.origin.x(), cell.origin.y()};
  double kinetic = 0, damping = 0, wg = 0, resultant = 0;
  const auto run = [&](auto full_tag, auto affine_tag) {
    free_fast<decltype(full_tag)::value, decltype(affine_tag)::value>(
        g.m.data(), g.J.data(), g.inv_m.data(), g.inv_J.data(), g.fx.data(), g.fy.data(),
        g.tq.data(), g.vx.data(), g.vy.data(), g.w.data(), g.x.data(), g.y.data(), g.theta.data(),
        gx, gy, lambda, dt, i0, i1, kinetic, damping, wg, resultant, a);
  };
  using T = std::true_type;
  using F = std::false_type;
  if (full && affine)
    run(T{}, T{});
  else if (full)
    run(T{}, F{});
  else if (affine)
    run(F{}, T{});
  else
    run(F{}, F{});
  tally.kinetic += kinetic;
  tally.damping += damping;
  tally.work_gravity += wg;
  if (measure) {
    tally.sum_resultant += resultant;
    tally.free_grains += static_cast<long>(i1 - i0);
  }
}

// Grains [i0, i1): runs of free grains on the fast path, the blocked ones between them one by
// one. (A range holding one fixed grain used to take the slow path for all its grains: in a
// tilt box, whose bottom grains are fixed, that made the first thread's share 2.3 x slower.)
void leapfrog_range(Grains& g, const Cell& cell, const Eigen::Vector2d& gravity, double lambda,
                    double dt, IntegrationTally& tally, bool measure, std::size_t i0,
                    std::size_t i1) {
  const std::uint8_t* blocked = g.blocked.data();
  std::size_t i = i0;
  while (i < i1) {
    std::size_t k = i;
    while (k < i1 && blocked[k] == kFree)
      ++k;
    if (k > i) free_range(g, cell, gravity, lambda, dt, tally, measure, i, k);
    i = k;
    while (k < i1 && blocked[k] != kFree)
      ++k;
    if (k > i) mixed_range(g, cell, gravity, lambda, dt, tally, measure, i, k);
    i = k;
  }
}

} // namespace

void leapfrog(Grains& g, const Cell& cell, const Eigen::Vector2d& gravity, double lambda, double dt,
              IntegrationTally& tally, bool measure, int threads) {
  const std::size_t n = g.size();
  const std::size_t B = row_block_count(n);
  if (B == 1) {
    leapfrog_range(g, cell, gravity, lambda, dt, tally, measure, 0, n);
    return;
  }
  // Fixed blocks of grains (their count depends on n only) and their partial sums added in
  // block order: the same tallies for any thread count.
  constexpr std::size_t kMaxBlocks = 192; // partial sums on the stack: no allocation per step
  IntegrationTally parts[kMaxBlocks];
  const auto nb = static_cast<long>(std::min(B, kMaxBlocks));
#pragma omp parallel for num_threads(block_team(threads, static_cast <std::size_t>(nb)))           \
    schedule(static)
  for (long bl = 0; bl < nb; ++bl) {
    const auto b = static_cast<std::size_t>(bl), T = static_cast<std::size_t>(nb);
    leapfrog_range(g, cell, gravity, lambda, dt, parts[b], measure, n * b / T, n * (b + 1) / T);
  }
  for (long b = 0; b < nb; ++b) {
    const IntegrationTally& p = parts[b];
    tally.kinetic += p.kinetic;
    tally.damping += p.damping;
    tally.work_gravity += p.work_gravity;
    tally.work_imposed += p.work_imposed;
    tally.sum_resultant += p.sum_resultant;
    tally.free_grains += p.free_grains;
  }
}

} // namespace mesogran::dem
