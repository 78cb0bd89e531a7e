#include "dem/forces.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <omp.h>

#include "base/error.hpp"

namespace mesogran::dem {

namespace {

// Where a kernel writes: the grain arrays, and for partners j >= split a window at j - split.
struct Out {
  double *fx, *fy, *tq;
  std::size_t split;
  double *wx, *wy, *wt;
};

// One kernel for all cases; Periodic adds the image shift and the affine velocity L d,
// Damped adds the optional dashpot, Rolling the rolling moment, Measure the diagnostics (force sums
// for Eq. 2.30, overlap ratio, contact count, fabric). All compile-time so the common case stays
// lean.
template <bool Periodic, bool Damped, bool Rolling, bool Measure>
void pair_kernel(Grains& g, PairList& pl, const ContactModel& law, const Cell& cell, double dt,
                 std::size_t k_begin, std::size_t k_end, const Out& out, ForceTally& tally) {
  double* __restrict fx = out.fx;
  double* __restrict fy = out.fy;
  double* __restrict tq = out.tq;
  const std::size_t split = out.split;
  const double* __restrict x = g.x.data();
  const double* __restrict y = g.y.data();
  const double* __restrict vx = g.vx.data();
  const double* __restrict vy = g.vy.data();
  const double* __restrict w = g.w.data();
  const double* __restrict r = g.r.data();
  const double* __restrict m = g.m.data();
  const double* __restrict harmonic = pl.harmonic.data();
  const std::uint32_t* __restrict ii = pl.i.data();
  const std::uint32_t* __restrict jj = pl.j.data();
  const std::int8_t* __restrict kxs = pl.kx.data();
  const std::int8_t* __restrict kys = pl.ky.data();
  double* __restrict ut = pl.ut.data();
  double* __restrict slip = pl.slip.data();
  double* __restrict roll = pl.roll.data();

  const double mu = law.friction;
  const double h00 = cell.h(0, 0), h01 = cell.h(0, 1), h10 = cell.h(1, 0), h11 = cell.h(1, 1);
  const double L00 = cell.L(0, 0), L01 = cell.L(0, 1), L10 = cell.L(1, 0), L11 = cell.L(1, 1);

  double plastic = 0, viscous = 0, rolled = 0, elastic = 0, max_ratio = 0, sum_force = 0,
         released = 0;
  double s00 = 0, s01 = 0, s10 = 0, s11 = 0;
  long contacts = 0;
  // Entries are processed in blocks, in two passes. Pass 1 (geometry: one sqrt and one division
  // per entry, independent across entries) fills small stack arrays; pass 2 (forces) then
  // carries a much shorter dependency chain, so the out-of-order core overlaps several
  // entries. One flat loop over entries, not rows: rows hold ~2 entries and a nested loop
  // mispredicts at every row end.
  constexpr std::size_t kBlock = 256;
  double nxb[kBlock], nyb[kBlock], deltab[kBlock];
  for (std::size_t k0 = k_begin; k0 < k_end; k0 += kBlock) {
    const std::size_t k1 = std::min(k_end, k0 + kBlock);
    for (std::size_t k = k0; k < k1; ++k) {
      const std::uint32_t i = ii[k], j = jj[k];
      double dx = x[j] - x[i], dy = y[j] - y[i];
      if constexpr (Periodic) {
        const double kx = kxs[k], ky = kys[k];
        dx += h00 * kx + h01 * ky;
        dy += h10 * kx + h11 * ky;
      }
      const double dist = std::sqrt(std::max(dx * dx + dy * dy, 1e-300));
      const double inv = 1.0 / dist;
      nxb[k - k0] = dx * inv; // n from i to j (2.11)
      nyb[k - k0] = dy * inv;
      deltab[k - k0] = r[i] + r[j] - dist; // (2.8); <= 0: no contact
    }
    for (std::size_t k = k0; k < k1; ++k) {
      const double delta = deltab[k - k0];
      if (delta <= 0.0) {
        ut[k] = 0.0; // contact lost: its history ends (2.15 restarts from zero)
        if constexpr (Rolling) roll[k] = 0.0;
        released += slip[k];
        slip[k] = 0.0;
        continue;
      }
      const std::uint32_t i = ii[k], j = jj[k];
      const double nx = nxb[k - k0], ny = nyb[k - k0];
      const double ri = r[i], rj = r[j];
      const double kn = law.normal.stiffness(harmonic[k]); // (2.7)
      double dvx = vx[j] - vx[i], dvy = vy[j] - vy[i];
      const double dist = ri + rj - delta;
      const double dx = nx * dist, dy = ny * dist; // branch vector (periodic image)
      if constexpr (Periodic) {
        dvx += L00 * dx + L01 * dy;
        dvy += L10 * dx + L11 * dy;
      }
      const double ai = ri - 0.5 * delta, aj = rj - 0.5 * delta;      // lever arms to x_c (2.12)
      const double vt = -ny * dvx + nx * dvy - ai * w[i] - aj * w[j]; // v_1/2 . t (2.13)
      ContactKinematics kin{.kn = kn, .delta = delta, .vt = vt, .mu = mu, .dt = dt};
      if constexpr (Damped) {
        kin.reduced_mass = m[i] * m[j] / (m[i] + m[j]);
        kin.vn = -(dvx * nx + dvy * ny);
      } else {
        (void)m;
      }
      if constexpr (Rolling) {
        kin.spin = w[i] - w[j];
        kin.rolling_radius = ElasticPlasticRolling::radius(harmonic[k]);
      }
      const ContactResponse c = respond<Damped, Rolling>(law, kin, ut[k], roll[k]);
      const double fn = c.fn, ft = c.ft;
      if constexpr (Damped) viscous += c.viscous;
      if constexpr (Rolling) rolled += c.rolled;
      plastic += c.slipped;
      slip[k] += c.slipped;
      const double Fx = fn * nx - ft * ny, Fy = fn * ny + ft * nx; // on j
      // A partner beyond the caller's grains goes to its window (a select, not a branch).
      const bool own = j < split;
      const std::size_t jw = own ? j : j - split;
      (own ? fx : out.wx)[jw] += Fx;
      (own ? fy : out.wy)[jw] += Fy;
      (own ? tq : out.wt)[jw] -= aj * ft;
      fx[i] -= Fx;
      fy[i] -= Fy;
      tq[i] -= ai * ft;
      if constexpr (Rolling) {
        tq[i] += c.moment;
        (own ? tq : out.wt)[jw] -= c.moment;
      }
      if constexpr (Periodic || Measure) {
        s00 += Fx * dx;
        s01 += Fx * dy;
        s10 += Fy * dx;
        s11 += Fy * dy;
      }
      if constexpr (Measure) {
        elastic += stored_energy<Rolling>(c, delta, ut[k], roll[k]); // (3.14)
        sum_force += std::sqrt(fn * fn + ft * ft);
        max_ratio = std::max(max_ratio, delta / harmonic[k]);
        ++contacts;
      }
    }
  }
  tally.plastic += plastic;
  tally.slip_released += released;
  tally.viscous += viscous;
  tally.rolling += rolled;
  tally.elastic += elastic;
  tally.sum_force += sum_force;
  tally.max_overlap_ratio = std::max(tally.max_overlap_ratio, max_ratio);
  tally.contacts += contacts;
  tally.fabric_stress(0, 0) += s00;
  tally.fabric_stress(0, 1) += s01;
  tally.fabric_stress(1, 0) += s10;
  tally.fabric_stress(1, 1) += s11;
}

template <bool Periodic, bool Damped, bool Rolling>
void dispatch_measure(Grains& g, PairList& pairs, const ContactModel& law, const Cell& cell,
                      double dt, bool measure, std::size_t k0, std::size_t k1, const Out& out,
                      ForceTally& tally) {
  if (measure)
    pair_kernel<Periodic, Damped, Rolling, true>(g, pairs, law, cell, dt, k0, k1, out, tally);
  else
    pair_kernel<Periodic, Damped, Rolling, false>(g, pairs, law, cell, dt, k0, k1, out, tally);
}

void pair_range(Grains& g, PairList& pairs, const ContactModel& law, const Cell& cell, double dt,
                bool measure, std::size_t k0, std::size_t k1, double* fx, double* fy, double* tq,
                ForceTally& tally, std::size_t split = SIZE_MAX, double* wx = nullptr,
                double* wy = nullptr, double* wt = nullptr) {
  const Out out{fx, fy, tq, split, wx, wy, wt};
  with_sub_models(law, [&](auto damped, auto rolling) {
    constexpr bool D = decltype(damped)::value, R = decltype(rolling)::value;
    if (cell.any_periodic())
      dispatch_measure<true, D, R>(g, pairs, law, cell, dt, measure, k0, k1, out, tally);
    else
      dispatch_measure<false, D, R>(g, pairs, law, cell, dt, measure, k0, k1, out, tally);
  });
}

void add_tally(ForceTally& into, const ForceTally& t) {
  into.plastic += t.plastic;
  into.slip_released += t.slip_released;
  into.viscous += t.viscous;
  into.rolling += t.rolling;
  into.elastic += t.elastic;
  into.sum_force += t.sum_force;
  into.max_overlap_ratio = std::max(into.max_overlap_ratio, t.max_overlap_ratio);
  into.contacts += t.contacts;
  into.wall_contacts += t.wall_contacts;
  into.fabric_stress += t.fabric_stress;
}

} // namespace

void pair_forces(Grains& g, PairList& pairs, const ContactModel& law, const Cell& cell, double dt,
                 ForceTally& tally, bool measure, ForceScratch* scratch) {
  const std::size_t np = pairs.size(), n = g.size();
  if (!scratch || row_block_count(n, scratch->min_block_grains) == 1) {
    if (scratch && scratch->overwrite) {
      std::fill(g.fx.begin(), g.fx.end(), 0.0);
      std::fill(g.fy.begin(), g.fy.end(), 0.0);
      std::fill(g.tq.begin(), g.tq.end(), 0.0);
    }
    pair_range(g, pairs, law, cell, dt, measure, 0, np, g.fx.data(), g.fy.data(), g.tq.data(),
               tally);
    return;
  }
  // Block b writes its own grains directly and a partner beyond them (a few hundred near the
  // block's end, as the grains are ordered along the grid) to its window; after a barrier
  // the owner of a grain adds the windows that reach it, in block order. Every sum is made
  // in the same order whatever the thread count: a run gives the same trajectory on 1 or N
  // threads (the old per-thread split changed it with the count).
  scratch->partition(pairs, n);
  const RowBlocks& R = scratch->blocks;
  const auto B = static_cast<long>(R.blocks());
  std::vector<ForceTally>& parts = scratch->tallies; // sized by partition(): no allocation here
  std::fill(parts.begin(), parts.end(), ForceTally{});
  const bool overwrite = scratch->overwrite;
  const int threads = block_team(scratch->threads, R.blocks());
#pragma omp parallel num_threads(threads)
  {
#pragma omp for schedule(static)
    for (long bl = 0; bl < B; ++bl) {
      const auto b = static_cast<std::size_t>(bl);
      const std::size_t i0 = R.first[b], i1 = R.first[b + 1];
      if (overwrite) {
        std::fill(g.fx.begin() + i0, g.fx.begin() + i1, 0.0);
        std::fill(g.fy.begin() + i0, g.fy.begin() + i1, 0.0);
        std::fill(g.tq.begin() + i0, g.tq.begin() + i1, 0.0);
      }
      std::vector<double>& win = scratch->windows[b];
      std::fill(win.begin(), win.end(), 0.0);
      const std::size_t w = R.window[b];
      pair_range(g, pairs, law, cell, dt, measure, pairs.start[i0], pairs.start[i1], g.fx.data(),
                 g.fy.data(), g.tq.data(), parts[b], i1, win.data(), win.data() + w,
                 win.data() + 2 * w);
    } // implicit barrier: every window is complete
#pragma omp for schedule(static)
    for (long cl = 0; cl < B; ++cl)
      add_windows(R, static_cast<std::size_t>(cl), scratch->windows,
                  {g.fx.data(), g.fy.data(), g.tq.data()});
  }
  for (const ForceTally& t : parts)
    add_tally(tally, t);
}

void ForceScratch::partition(const PairList& pairs, std::size_t n) {
  if (key_builds == pairs.builds && key_entries == pairs.size() && key_grains == n) {
    MESOGRAN_ASSERT(row_blocks(pairs, n, min_block_grains).window == blocks.window); // (debug)
    return;
  }
  blocks = row_blocks(pairs, n, min_block_grains);
  windows.resize(blocks.blocks());
  for (std::size_t b = 0; b < blocks.blocks(); ++b)
    windows[b].assign(3 * blocks.window[b], 0.0);
  tallies.resize(blocks.blocks());
  key_builds = pairs.builds;
  key_entries = pairs.size();
  key_grains = n;
}

namespace {

template <bool Damped, bool Rolling>
void wall_kernel(Grains& g, std::vector<Wall>& walls, const ContactModel& law, double dt,
                 ForceTally& tally) {
  for (Wall& wall : walls) {
    wall.force_normal = wall.force_tangent = wall.stiffness = 0;
    wall.n_contacts = 0;
    const double s = wall.side;
    const std::vector<double>& c = wall.axis == 0 ? g.x : g.y;
    // n from grain to wall = -s e_axis; t = ez x n.
    const double nx = wall.axis == 0 ? -s : 0.0, ny = wall.axis == 1 ? -s : 0.0;
    const double tx = -ny, ty = nx;
    const double vwx = wall.axis == 0 ? wall.velocity : 0.0,
                 vwy = wall.axis == 1 ? wall.velocity : 0.0;
    for (std::size_t q = 0; q < wall.candidates.size(); ++q) {
      const std::uint32_t i = wall.candidates[q];
      const double ri = g.r[i];
      const double delta = ri - s * (c[i] - wall.position);
      if (delta <= 0) {
        wall.ut[q] = 0.0;
        if constexpr (Rolling) wall.roll[q] = 0.0;
        tally.slip_released += wall.slip[q];
        wall.slip[q] = 0.0;
        continue;
      }
      const double kn = law.normal.stiffness(LinearNormal::wall_harmonic(ri)); // (2.7)
      const double ai = ri - 0.5 * delta;
      const double vt = (vwx - g.vx[i]) * tx + (vwy - g.vy[i]) * ty - ai * g.w[i];
      ContactKinematics kin{.kn = kn, .delta = delta, .vt = vt, .mu = wall.friction, .dt = dt};
      if constexpr (Damped) {
        kin.vn = (g.vx[i] - vwx) * nx + (g.vy[i] - vwy) * ny;
        kin.reduced_mass = g.m[i];
      }
      if constexpr (Rolling) {
        kin.spin = g.w[i];
        kin.rolling_radius = ri; // r1 r2 / (r1 + r2), r2 -> infinity
      }
      const ContactResponse r = respond<Damped, Rolling>(law, kin, wall.ut[q], wall.roll[q]);
      if constexpr (Damped) tally.viscous += r.viscous;
      if constexpr (Rolling) tally.rolling += r.rolled;
      tally.plastic += r.slipped;
      wall.slip[q] += r.slipped;
      tally.elastic += stored_energy<Rolling>(r, delta, wall.ut[q], wall.roll[q]);
      const double fn_tot = r.fn, ft = r.ft;
      const double Fx = fn_tot * nx + ft * tx, Fy = fn_tot * ny + ft * ty; // on the wall
      g.fx[i] -= Fx;
      g.fy[i] -= Fy;
      g.tq[i] -= ai * ft;
      if constexpr (Rolling) g.tq[i] += r.moment;
      wall.force_normal += fn_tot;
      wall.force_tangent += ft;
      wall.stiffness += kn;
      ++wall.n_contacts;
      tally.sum_force += std::sqrt(fn_tot * fn_tot + ft * ft);
      tally.max_overlap_ratio = std::max(tally.max_overlap_ratio, delta / ri);
      ++tally.wall_contacts;
    }
  }
}

} // namespace

void wall_forces(Grains& g, std::vector<Wall>& walls, const ContactModel& law, double dt,
                 ForceTally& tally) {
  with_sub_models(law, [&](auto damped, auto rolling) {
    wall_kernel<decltype(damped)::value, decltype(rolling)::value>(g, walls, law, dt, tally);
  });
}

} // namespace mesogran::dem
