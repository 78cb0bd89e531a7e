#include "dem/neighbor_list.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "dem/contact/normal.hpp"
#include "base/error.hpp"

namespace mesogran::dem {

namespace {

// Minimum-image shift of d = x_j - x_i for the periodic axes; returns the image (kx, ky).
inline void min_image(const Cell& cell, const Eigen::Matrix2d& hinv, double& dx, double& dy,
                      int& kx, int& ky) {
  kx = ky = 0;
  if (!cell.any_periodic()) return;
  const double sx = hinv(0, 0) * dx + hinv(0, 1) * dy;
  const double sy = hinv(1, 0) * dx + hinv(1, 1) * dy;
  if (cell.periodic_x) kx = -static_cast<int>(std::lround(sx));
  if (cell.periodic_y) ky = -static_cast<int>(std::lround(sy));
  dx += cell.h(0, 0) * kx + cell.h(0, 1) * ky;
  dy += cell.h(1, 0) * kx + cell.h(1, 1) * ky;
}

void wrap_positions(Grains& g, const Cell& cell) {
  if (!cell.any_periodic()) return;
  const Eigen::Matrix2d hinv = cell.h.inverse();
  for (std::size_t i = 0; i < g.size(); ++i) {
    Eigen::Vector2d s = hinv * (Eigen::Vector2d(g.x[i], g.y[i]) - cell.origin);
    if (cell.periodic_x) s.x() -= std::floor(s.x());
    if (cell.periodic_y) s.y() -= std::floor(s.y());
    const Eigen::Vector2d p = cell.origin + cell.h * s;
    g.x[i] = p.x();
    g.y[i] = p.y();
  }
}

struct Grid {
  int nx = 1, ny = 1;
  std::vector<std::uint32_t> bin_of;    // per grain
  std::vector<std::uint32_t> bin_start; // CSR over bins
  std::vector<std::uint32_t> members;   // grain indices, grouped by bin
};

Grid make_grid(const Grains& g, const Cell& cell, double cutoff) {
  Grid grid;
  const std::size_t n = g.size();
  const Eigen::Matrix2d hinv = cell.h.inverse();
  double lo[2] = {0, 0}, ext[2] = {1, 1};
  const bool per[2] = {cell.periodic_x, cell.periodic_y};
  int nb[2];
  for (int a = 0; a < 2; ++a) {
    const std::vector<double>& c = a == 0 ? g.x : g.y;
    if (per[a]) {
      nb[a] = std::max(1, static_cast<int>(cell.width(a) / cutoff));
    } else {
      const auto [mn, mx] = std::minmax_element(c.begin(), c.end());
      lo[a] = *mn;
      ext[a] = std::max(*mx - *mn, cutoff);
      nb[a] = std::max(1, static_cast<int>(ext[a] / cutoff));
    }
  }
  // A dilute or exploded cloud must not allocate a huge grid.
  const double cap = std::max<double>(16.0, 2.0 * static_cast<double>(n));
  while (static_cast<double>(nb[0]) * nb[1] > cap) {
    nb[0] = std::max(1, nb[0] / 2);
    nb[1] = std::max(1, nb[1] / 2);
  }
  grid.nx = nb[0];
  grid.ny = nb[1];
  grid.bin_of.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    double s[2];
    const Eigen::Vector2d rel = Eigen::Vector2d(g.x[i], g.y[i]) - cell.origin;
    for (int a = 0; a < 2; ++a) {
      if (per[a]) {
        s[a] = hinv.row(a).dot(rel);
        s[a] -= std::floor(s[a]);
      } else {
        s[a] = ((a == 0 ? g.x[i] : g.y[i]) - lo[a]) / ext[a];
      }
    }
    const int bx = std::clamp(static_cast<int>(s[0] * nb[0]), 0, nb[0] - 1);
    const int by = std::clamp(static_cast<int>(s[1] * nb[1]), 0, nb[1] - 1);
    grid.bin_of[i] = static_cast<std::uint32_t>(by * nb[0] + bx);
  }
  const std::size_t nbins = static_cast<std::size_t>(nb[0]) * nb[1];
  grid.bin_start.assign(nbins + 1, 0);
  for (std::size_t i = 0; i < n; ++i)
    ++grid.bin_start[grid.bin_of[i] + 1];
  std::partial_sum(grid.bin_start.begin(), grid.bin_start.end(), grid.bin_start.begin());
  grid.members.resize(n);
  std::vector<std::uint32_t> fill(grid.bin_start.begin(), grid.bin_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    grid.members[fill[grid.bin_of[i]]++] = static_cast<std::uint32_t>(i);
  return grid;
}

} // namespace

void build_neighbors(Grains& g, std::vector<Wall>& walls, Cell& cell, PairList& pairs,
                     const NeighborSettings& settings) {
  const std::size_t n = g.size();
  pairs.skin = settings.skin;
  if (!cell.any_periodic() || !(cell.periodic_x && cell.periodic_y))
    MESOGRAN_REQUIRE(cell.h(0, 1) == 0.0 && cell.h(1, 0) == 0.0,
                     "a sheared cell must be periodic along both axes");

  // History to carry over: contacts with some non-zero state, by old index.
  using Values = ContactHistory::Values;
  struct Old {
    std::uint32_t i, j;
    Values h;
  };
  std::vector<Old> old;
  for (std::size_t i = 0; i + 1 < pairs.start.size(); ++i)
    for (std::uint32_t k = pairs.start[i]; k < pairs.start[i + 1]; ++k)
      if (const Values h = pairs.history(k); ContactHistory::any(h))
        old.push_back({static_cast<std::uint32_t>(i), pairs.j[k], h});
  std::vector<std::vector<Values>> wall_old(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) {
    wall_old[w].assign(n, Values{});
    for (std::size_t c = 0; c < walls[w].candidates.size(); ++c)
      if (const auto i = walls[w].candidates[c]; i < n) wall_old[w][i] = walls[w].history(c);
  }

  wrap_positions(g, cell);
  double rmax = 0;
  for (double r : g.r)
    rmax = std::max(rmax, r);
  const double cutoff = 2.0 * rmax + settings.skin;
  if (cell.periodic_x)
    MESOGRAN_REQUIRE(cell.width(0) > 2.0 * cutoff,
                     "periodic cell narrower than twice the contact reach along x");
  if (cell.periodic_y)
    MESOGRAN_REQUIRE(cell.width(1) > 2.0 * cutoff,
                     "periodic cell narrower than twice the contact reach along y");

  Grid grid = make_grid(g, cell, cutoff);
  // new_of_old maps an old index to the new one after the optional reorder.
  std::vector<std::uint32_t> new_of_old(n);
  std::iota(new_of_old.begin(), new_of_old.end(), 0u);
  if (settings.sort_grains) {
    const std::vector<std::uint32_t> perm = grid.members; // new k <- old perm[k]
    g.permute(perm);
    for (std::size_t k = 0; k < n; ++k)
      new_of_old[perm[k]] = static_cast<std::uint32_t>(k);
    std::vector<std::uint32_t> bin_new(n);
    for (std::size_t k = 0; k < n; ++k)
      bin_new[k] = grid.bin_of[perm[k]];
    grid.bin_of.swap(bin_new);
    std::iota(grid.members.begin(), grid.members.end(), 0u);
  }

  const Eigen::Matrix2d hinv = cell.h.inverse();
  pairs.start.assign(n + 1, 0);
  pairs.j.clear();
  pairs.kx.clear();
  pairs.ky.clear();
  struct Cand {
    std::uint32_t j;
    std::int8_t kx, ky;
  };
  std::vector<Cand> row;
  std::vector<std::uint32_t> stencil;
  for (std::size_t i = 0; i < n; ++i) {
    const int b = static_cast<int>(grid.bin_of[i]);
    const int bx = b % grid.nx, by = b / grid.nx;
    stencil.clear();
    for (int dy = -1; dy <= 1; ++dy) {
      int yy = by + dy;
      if (cell.periodic_y)
        yy = (yy + grid.ny) % grid.ny;
      else if (yy < 0 || yy >= grid.ny)
        continue;
      for (int dx = -1; dx <= 1; ++dx) {
        int xx = bx + dx;
        if (cell.periodic_x)
          xx = (xx + grid.nx) % grid.nx;
        else if (xx < 0 || xx >= grid.nx)
          continue;
        stencil.push_back(static_cast<std::uint32_t>(yy * grid.nx + xx));
      }
    }
    std::sort(stencil.begin(), stencil.end());
    stencil.erase(std::unique(stencil.begin(), stencil.end()), stencil.end());
    row.clear();
    for (std::uint32_t sb : stencil) {
      for (std::uint32_t m = grid.bin_start[sb]; m < grid.bin_start[sb + 1]; ++m) {
        const std::uint32_t j = grid.members[m];
        if (j <= i) continue;
        double dx = g.x[j] - g.x[i], dy = g.y[j] - g.y[i];
        int kx, ky;
        min_image(cell, hinv, dx, dy, kx, ky);
        const double reach = g.r[i] + g.r[j] + settings.skin;
        if (dx * dx + dy * dy < reach * reach)
          row.push_back({j, static_cast<std::int8_t>(kx), static_cast<std::int8_t>(ky)});
      }
    }
    std::sort(row.begin(), row.end(), [](const Cand& a, const Cand& c) { return a.j < c.j; });
    for (const Cand& c : row) {
      pairs.j.push_back(c.j);
      pairs.kx.push_back(c.kx);
      pairs.ky.push_back(c.ky);
    }
    pairs.start[i + 1] = static_cast<std::uint32_t>(pairs.j.size());
  }
  pairs.assign_history(pairs.j.size());
  update_pair_geometry(g, pairs);
  for (const Old& o : old) {
    std::uint32_t a = new_of_old[o.i], c = new_of_old[o.j];
    // u_t along t = ez x n is symmetric under the swap; theta_r (omega_i - omega_j) is not.
    const bool swapped = a > c;
    if (swapped) std::swap(a, c);
    const auto first = pairs.j.begin() + pairs.start[a],
               last = pairs.j.begin() + pairs.start[a + 1];
    const auto it = std::lower_bound(first, last, c);
    if (it != last && *it == c) {
      const auto k = static_cast<std::size_t>(it - pairs.j.begin());
      pairs.set_history(k, o.h);
      if (swapped) pairs.roll[k] = -pairs.roll[k];
    }
  }

  for (std::size_t w = 0; w < walls.size(); ++w) {
    Wall& wall = walls[w];
    std::vector<Values> by_new(n, Values{});
    for (std::size_t i = 0; i < n; ++i)
      by_new[new_of_old[i]] = wall_old[w][i];
    wall.candidates.clear();
    wall.clear_history();
    wall.position_ref = wall.position;
    const std::vector<double>& c = wall.axis == 0 ? g.x : g.y;
    for (std::size_t i = 0; i < n; ++i) {
      const double gap = wall.side * (c[i] - wall.position);
      if (gap < g.r[i] + settings.skin) {
        wall.candidates.push_back(static_cast<std::uint32_t>(i));
        wall.push_history(by_new[i]);
      }
    }
  }

  pairs.x_ref = g.x;
  pairs.y_ref = g.y;
  pairs.h_ref = cell.h;
  ++pairs.builds;
}

std::size_t row_block_count(std::size_t n, std::size_t min_grains) {
  static constexpr std::size_t kCounts[] = {192, 128, 96, 64, 48, 32, 24, 16, 12, 8, 4, 2};
  for (std::size_t b : kCounts)
    if (n >= min_grains * b) return b;
  return 1;
}

RowBlocks row_blocks(const PairList& pairs, std::size_t n, std::size_t min_grains) {
  const std::size_t B = row_block_count(n, min_grains), np = pairs.size();
  RowBlocks r;
  r.first.assign(B + 1, n);
  r.first[0] = 0;
  for (std::size_t b = 1; b < B; ++b) { // the first row whose entries start at or after np b / B
    const auto it = std::lower_bound(pairs.start.begin(), pairs.start.begin() + n, np * b / B);
    r.first[b] = std::max(r.first[b - 1], static_cast<std::size_t>(it - pairs.start.begin()));
  }
  r.window.assign(B, 0);
  for (std::size_t b = 0; b < B; ++b) {
    std::size_t end = r.first[b + 1]; // one past the highest partner (rows hold sorted j)
    for (std::size_t i = r.first[b]; i < r.first[b + 1]; ++i)
      if (pairs.start[i + 1] > pairs.start[i])
        end = std::max(end, static_cast<std::size_t>(pairs.j[pairs.start[i + 1] - 1]) + 1);
    r.window[b] = end - r.first[b + 1];
  }
  return r;
}

void add_windows(const RowBlocks& R, std::size_t c, const std::vector<std::vector<double>>& windows,
                 std::initializer_list<double*> into) {
  for (std::size_t b = 0; b < c; ++b) {
    const std::size_t base = R.first[b + 1], w = R.window[b];
    const std::size_t lo = std::max(R.first[c], base), hi = std::min(R.first[c + 1], base + w);
    std::size_t f = 0;
    for (double* a : into) {
      const double* win = windows[b].data() + f++ * w;
      for (std::size_t i = lo; i < hi; ++i)
        a[i] += win[i - base];
    }
  }
}

void update_pair_geometry(const Grains& g, PairList& pairs) {
  pairs.harmonic.resize(pairs.j.size());
  pairs.i.resize(pairs.j.size());
  for (std::size_t i = 0; i + 1 < pairs.start.size(); ++i)
    for (std::uint32_t k = pairs.start[i]; k < pairs.start[i + 1]; ++k) {
      pairs.i[k] = static_cast<std::uint32_t>(i);
      const double ri = g.r[i], rj = g.r[pairs.j[k]];
      pairs.harmonic[k] = LinearNormal::harmonic(ri, rj); // (2.7)
    }
}

bool needs_rebuild(const Grains& g, const std::vector<Wall>& walls, const Cell& cell,
                   const PairList& pairs, int threads) {
  if (pairs.start.size() != g.size() + 1) return true;
  const std::size_t n = g.size();
  // A pair's branch vector b = x_j - x_i + h k was b_ref at the build. Writing each grain as
  // x = o + F (x_ref - o) + a with F = h h_ref^-1, b - b_ref = a_j - a_i + (F - I) b_ref: only
  // the non-affine part a and the strain of the cell move pairs towards each other. (A bound
  // on absolute displacements instead rebuilds a strained REV at every call: grains far from
  // the origin ride the affine field by |dF| L, though no pair comes closer.)
  const bool affine = cell.any_periodic();
  Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
  if (affine) F = cell.h * pairs.h_ref.inverse();
  const double F00 = F(0, 0) - 1, F01 = F(0, 1), F10 = F(1, 0), F11 = F(1, 1) - 1;
  const double ox = cell.origin.x(), oy = cell.origin.y();
  double max2 = 0, sum2 = 0, na2 = 0, rmax = 0;
  // Every step scans all grains: serial, it cost a third of the second thread's gain. Only
  // maxima decide, and the sum serves a finiteness check, so the answer is thread-independent.
  const int team = n < 4096 ? 1 : std::max(1, threads);
#pragma omp parallel for num_threads(team) schedule(static)                                      \
    reduction(max : max2, na2, rmax) reduction(+ : sum2)
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = g.x[i] - pairs.x_ref[i], dy = g.y[i] - pairs.y_ref[i];
    const double rx = pairs.x_ref[i] - ox, ry = pairs.y_ref[i] - oy;
    const double ax = dx - (F00 * rx + F01 * ry), ay = dy - (F10 * rx + F11 * ry);
    max2 = std::max(max2, dx * dx + dy * dy);
    na2 = std::max(na2, ax * ax + ay * ay);
    sum2 += dx * dx + dy * dy;
    rmax = std::max(rmax, g.r[i]);
  }
  // A NaN never wins std::max: the sum catches it before it reaches the grid.
  if (!std::isfinite(sum2))
    throw NumericalError("numerical blow-up: a grain position is not finite");
  // An unlisted pair had |b_ref| >= r_i + r_j + skin; it can touch only once
  // 2 max|a| + |F - I| |b_ref| reaches the skin (|F - I| bounded by its Frobenius norm).
  const double strain = (F - Eigen::Matrix2d::Identity()).norm();
  const double pair_shift =
      affine ? 2.0 * std::sqrt(na2) + strain * (2.0 * rmax + pairs.skin) : 2.0 * std::sqrt(max2);
  double wall_shift = 0;
  for (const Wall& w : walls)
    wall_shift = std::max(wall_shift, std::fabs(w.position - w.position_ref));
  const double d = std::sqrt(max2);
  return std::max(pair_shift, walls.empty() ? 0.0 : d + wall_shift) > pairs.skin;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>>
brute_force_pairs(const Grains& g, const Cell& cell, double skin) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  const Eigen::Matrix2d hinv = cell.h.inverse();
  for (std::uint32_t i = 0; i < g.size(); ++i)
    for (std::uint32_t j = i + 1; j < g.size(); ++j) {
      double dx = g.x[j] - g.x[i], dy = g.y[j] - g.y[i];
      int kx, ky;
      min_image(cell, hinv, dx, dy, kx, ky);
      const double reach = g.r[i] + g.r[j] + skin;
      if (dx * dx + dy * dy < reach * reach) out.emplace_back(i, j);
    }
  return out;
}

} // namespace mesogran::dem
