#include "dem/timestep.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <omp.h>

namespace mesogran::dem {

double pwave_timestep(const Grains& g, const LinearNormal& normal) {
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < g.size(); ++i)
    dt = std::min(dt, std::sqrt(g.m[i] / (2.0 * normal.young * g.r[i]))); // (2.28)
  return dt;
}

double gershgorin_timestep(const Grains& g, const PairList& pairs, const std::vector<Wall>& walls,
                           const ContactModel& law, const Cell& cell, int threads) {
  const std::size_t n = g.size();
  // Row sums of |M^-1/2 K M^-1/2| for the x, y and rotation rows of every grain, in the fixed
  // row blocks of the force pass (own rows direct, partners beyond a block in its window,
  // windows added in block order): the same sums, and dt, for any thread count.
  const RowBlocks R = row_blocks(pairs, n);
  const auto B = static_cast<long>(R.blocks());
  std::vector<double> rows(3 * n, 0.0); // rx, ry, rr
  std::vector<std::vector<double>> windows(R.blocks());
  for (std::size_t b = 0; b < R.blocks(); ++b)
    windows[b].assign(3 * R.window[b], 0.0);
  const bool rolling = law.rolling.active();
  // One side of a contact: what it adds to the x, y and rotation rows of grain i. rr is the
  // rolling radius: the rolling spring k_r couples the rotations of i and j.
  auto side = [&](std::size_t i, double mj, double Jj, double aj, double kn, double nx, double ny,
                  double ai, double rr) {
    const double kt = law.tangential.stiffness(kn);
    const double tx = -ny, ty = nx;
    const double mi = g.m[i], Ji = g.J[i];
    const double self_m = 1.0 / mi + (mj > 0 ? 1.0 / std::sqrt(mi * mj) : 0.0);
    const double cross = std::fabs(kn - kt) * std::fabs(nx * ny);
    const double rot_i = ai / std::sqrt(mi * Ji) + (Jj > 0 ? aj / std::sqrt(mi * Jj) : 0.0);
    std::array<double, 3> row{
        (kn * nx * nx + kt * tx * tx + cross) * self_m + kt * std::fabs(tx) * rot_i,
        (kn * ny * ny + kt * ty * ty + cross) * self_m + kt * std::fabs(ty) * rot_i,
        kt * ai * ai / Ji + (Jj > 0 ? kt * ai * aj / std::sqrt(Ji * Jj) : 0.0) +
            kt * ai * (std::fabs(tx) + std::fabs(ty)) *
                (1.0 / std::sqrt(Ji * mi) + (mj > 0 ? 1.0 / std::sqrt(Ji * mj) : 0.0))};
    if (rolling) {
      const double kr = law.rolling.stiffness(kn, rr);
      row[2] += kr / Ji + (Jj > 0 ? kr / std::sqrt(Ji * Jj) : 0.0);
    }
    return row;
  };
  bool any = false;
#pragma omp parallel for num_threads(block_team(threads, R.blocks())) schedule(static)             \
    reduction(||                                                                                   \
              : any)
  for (long bl = 0; bl < B; ++bl) {
    const auto b = static_cast<std::size_t>(bl);
    const std::size_t split = R.first[b + 1], w = R.window[b];
    double* win = windows[b].data();
    for (std::size_t k = pairs.start[R.first[b]]; k < pairs.start[split]; ++k) {
      const std::uint32_t i = pairs.i[k], j = pairs.j[k];
      const Eigen::Vector2d d = branch_vector(g, pairs, cell, i, k);
      const double dx = d.x(), dy = d.y(), dist = std::sqrt(dx * dx + dy * dy);
      if (dist >= g.r[i] + g.r[j] || dist == 0.0) continue;
      any = true;
      const double kn = law.normal.stiffness(g.r[i], g.r[j]);
      const double nx = dx / dist, ny = dy / dist;
      const double rr = ElasticPlasticRolling::radius(pairs.harmonic[k]);
      const auto ri = side(i, g.m[j], g.J[j], g.r[j], kn, nx, ny, g.r[i], rr);
      const auto rj = side(j, g.m[i], g.J[i], g.r[i], kn, -nx, -ny, g.r[j], rr);
      for (int q = 0; q < 3; ++q)
        rows[q * n + i] += ri[static_cast<std::size_t>(q)];
      if (j < split)
        for (int q = 0; q < 3; ++q)
          rows[q * n + j] += rj[static_cast<std::size_t>(q)];
      else
        for (int q = 0; q < 3; ++q)
          win[q * w + (j - split)] += rj[static_cast<std::size_t>(q)];
    }
  }
#pragma omp parallel for num_threads(block_team(threads, R.blocks())) schedule(static)
  for (long cl = 0; cl < B; ++cl)
    add_windows(R, static_cast<std::size_t>(cl), windows,
                {rows.data(), rows.data() + n, rows.data() + 2 * n});
  for (const Wall& wl : walls)
    for (std::uint32_t i : wl.candidates) {
      const double c = wl.axis == 0 ? g.x[i] : g.y[i];
      if (g.r[i] - wl.side * (c - wl.position) <= 0) continue;
      any = true;
      const double nx = wl.axis == 0 ? -wl.side : 0.0, ny = wl.axis == 1 ? -wl.side : 0.0;
      const auto r =
          side(i, 0.0, 0.0, 0.0, law.normal.wall_stiffness(g.r[i]), nx, ny, g.r[i], g.r[i]);
      for (std::size_t q = 0; q < 3; ++q)
        rows[q * n + i] += r[q];
    }
  if (!any) return std::numeric_limits<double>::infinity();
  double lam = 0;
  for (double v : rows)
    lam = std::max(lam, v);
  return 2.0 / std::sqrt(lam); // (2.26)
}

double exact_critical_timestep(const Grains& g, const PairList& pairs,
                               const std::vector<Wall>& walls, const ContactModel& law,
                               const Cell& cell) {
  const int n = static_cast<int>(g.size());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  const double alpha = law.tangential.stiffness_ratio;
  // Relative displacement of j with respect to i at the contact, normal and tangential rows
  // B; K += kn bn bn^T + kt bt bt^T (+ kr br br^T, br the relative rotation, with rolling).
  // j < 0: a wall (no degree of freedom). rr: the rolling radius.
  auto add = [&](int i, int j, double kn, double nx, double ny, double ai, double aj, double rr) {
    const double tx = -ny, ty = nx;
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
    K += kn * bn * bn.transpose() + alpha * kn * bt * bt.transpose();
    if (law.rolling.active()) {
      Eigen::VectorXd br = Eigen::VectorXd::Zero(3 * n);
      br(3 * i + 2) = 1.0;
      if (j >= 0) br(3 * j + 2) = -1.0;
      K += law.rolling.stiffness(kn, rr) * br * br.transpose();
    }
  };
  for (int i = 0; i < n; ++i)
    for (std::uint32_t k = pairs.start[i]; k < pairs.start[i + 1]; ++k) {
      const int j = static_cast<int>(pairs.j[k]);
      const Eigen::Vector2d b = branch_vector(g, pairs, cell, static_cast<std::size_t>(i), k);
      const double d = std::hypot(b.x(), b.y());
      if (d >= g.r[i] + g.r[j]) continue;
      add(i, j, law.normal.stiffness(g.r[i], g.r[j]), b.x() / d, b.y() / d, g.r[i], g.r[j],
          ElasticPlasticRolling::radius(pairs.harmonic[k]));
    }
  for (const Wall& w : walls)
    for (std::uint32_t i : w.candidates) {
      const double c = w.axis == 0 ? g.x[i] : g.y[i];
      if (g.r[i] - w.side * (c - w.position) <= 0) continue;
      add(static_cast<int>(i), -1, law.normal.wall_stiffness(g.r[i]), w.axis == 0 ? -w.side : 0.0,
          w.axis == 1 ? -w.side : 0.0, g.r[i], 0.0, g.r[i]);
    }
  Eigen::VectorXd s(3 * n);
  for (int i = 0; i < n; ++i) {
    s(3 * i) = s(3 * i + 1) = 1.0 / std::sqrt(g.m[i]);
    s(3 * i + 2) = 1.0 / std::sqrt(g.J[i]);
  }
  const Eigen::MatrixXd A = s.asDiagonal() * K * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A, Eigen::EigenvaluesOnly);
  const double lam = es.eigenvalues().maxCoeff();
  return lam > 0 ? 2.0 / std::sqrt(lam) : std::numeric_limits<double>::infinity(); // (2.26)
}

double critical_timestep(const Grains& g, const PairList& pairs, const std::vector<Wall>& walls,
                         const ContactModel& law, const Cell& cell, int threads) {
  return std::min(pwave_timestep(g, law.normal),
                  gershgorin_timestep(g, pairs, walls, law, cell, threads));
}

} // namespace mesogran::dem
