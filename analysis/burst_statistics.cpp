#include "analysis/burst_statistics.hpp"

#include <algorithm>
#include <cmath>

#include "analysis/evolution.hpp"

namespace mesogran::analysis {

namespace {

template <class F>
double weighted(const std::vector<double>& v, const std::vector<double>& w, F in) {
  double a = 0, b = 0;
  for (std::size_t l = 0; l < v.size(); ++l)
    if (in(l)) a += w[l] * v[l], b += w[l];
  return b > 0 ? a / b : NAN;
}

// Mean |value| over the loops in (or out of) d.
double mean_abs(const SnapshotRecord& r, const std::vector<double>& v, const Domain& d, bool in) {
  double a = 0, n = 0;
  for (std::size_t l = 0; l < v.size(); ++l)
    if (d.contains(r.centroid[l]) == in) a += std::fabs(v[l]), n += 1;
  return n > 0 ? a / n : NAN;
}

// |mean| of the per-loop values of v in (or out of) d.
double abs_mean(const SnapshotRecord& r, const std::vector<double>& v, const Domain& d, bool in) {
  double a = 0, n = 0;
  for (std::size_t l = 0; l < v.size(); ++l)
    if (d.contains(r.centroid[l]) == in) a += v[l], n += 1;
  return n > 0 ? std::fabs(a / n) : NAN;
}

MesoSet loop_set(const SnapshotRecord& r, const Domain* d, bool in) {
  MesoSet s;
  for (std::size_t l = 0; l < r.key.size(); ++l)
    if (!d || d->contains(r.centroid[l]) == in)
      s.keys[static_cast<std::size_t>(std::clamp(r.order[l], 3, 6) - 3)].push_back(r.key[l]);
  for (auto& v : s.keys)
    std::sort(v.begin(), v.end());
  return s;
}

// Sliding index (2.31) in or out of d: PDF in 10 bins and the fraction with I_p >= 0.9.
double sliding(const SnapshotRecord& r, const Domain& d, bool in, std::vector<double>* pdf) {
  std::vector<double> h(10, 0.0);
  double n = 0, close = 0;
  for (std::size_t k = 0; k < r.sliding.size(); ++k) {
    if (d.contains(r.contact_point[k]) != in) continue;
    h[static_cast<std::size_t>(std::clamp(static_cast<int>(r.sliding[k] * 10), 0, 9))] += 1;
    n += 1;
    close += r.sliding[k] >= 0.9;
  }
  if (pdf) {
    for (double& v : h)
      v = n > 0 ? v * 10 / n : 0.0;
    *pdf = h;
  }
  return n > 0 ? close / n : NAN;
}

// The precursor statistic of the inner weighted W2 (values[k] for history index k, NaN when
// not computed) at onset index `onset` and time t0, window in seconds, tr for the lead.
Precursor precursor(const SnapshotHistory& h, const std::vector<double>& values, std::size_t onset,
                    double t0, double window, double tr) {
  Precursor p;
  long last = -1;
  for (long k = static_cast<long>(onset); k >= 0; --k) {
    const auto ku = static_cast<std::size_t>(k);
    if (h[ku]->time < t0 - window) break;
    if (values[ku] <= 0) {
      last = k;
      break;
    }
  }
  if (last < 0) return p;
  long first = last;
  while (first > 0 && h[static_cast<std::size_t>(first - 1)]->time >= t0 - window &&
         values[static_cast<std::size_t>(first - 1)] <= 0)
    --first;
  p.hit = true;
  p.lead = (t0 - h[static_cast<std::size_t>(first)]->time) / (tr > 0 ? tr : 1.0);
  return p;
}

std::uint64_t splitmix(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform(std::uint64_t& s) {
  return static_cast<double>(splitmix(s) >> 11) * 0x1.0p-53;
}

} // namespace

Domain inner_domain(const Burst& b, double margin) {
  Domain d;
  d.x0 = b.lo.x() - margin, d.x1 = b.hi.x() + margin;
  d.y0 = b.lo.y() - margin, d.y1 = b.hi.y() + margin;
  return d;
}

BurstStatistics burst_statistics(const Burst& b, const SnapshotHistory& h, double margin,
                                 double window, int null_draws, std::uint64_t seed) {
  BurstStatistics s;
  if (h.empty()) return s;
  const Domain in = inner_domain(b, margin);
  s.inner = in;
  s.after = h.size() - 1;
  for (std::size_t k = 0; k < h.size(); ++k) {
    if (h[k]->step < b.onset_step) s.before = k;
    if (h[k]->step <= b.onset_step) s.onset = k;
  }
  for (std::size_t k = 0; k < h.size(); ++k)
    if (h[k]->step > b.end_step) {
      s.after = k;
      break;
    }
  const SnapshotRecord &rb = *h[s.before], &ra = *h[s.after];
  auto inside = [&in](const SnapshotRecord& r, bool want) {
    return [&r, &in, want](std::size_t l) { return in.contains(r.centroid[l]) == want; };
  };
  auto density = [&](const SnapshotRecord& r, bool want) {
    double n = 0, area = 0;
    for (std::size_t l = 0; l < r.area.size(); ++l)
      if (in.contains(r.centroid[l]) == want) n += 1, area += r.area[l];
    return area > 0 ? n / area : NAN;
  };
  s.porosity_inner = weighted(rb.porosity_eff, rb.area, inside(rb, true)); // (4.3)
  s.porosity_outer = weighted(rb.porosity_eff, rb.area, inside(rb, false));
  s.density_inner = density(rb, true);
  s.density_outer = density(rb, false);
  for (int q = 0; q < 4; ++q)
    s.sliding_close[static_cast<std::size_t>(q)] =
        sliding(q < 2 ? rb : ra, in, q % 2 == 0, &s.pdf[static_cast<std::size_t>(q)]);
  const MesoSet s0_in = loop_set(rb, &in, true), s0_out = loop_set(rb, &in, false);
  auto counts = [&in](const SnapshotRecord& r, bool want) {
    std::array<double, 4> n{};
    for (std::size_t l = 0; l < r.order.size(); ++l)
      if (in.contains(r.centroid[l]) == want)
        n[static_cast<std::size_t>(std::clamp(r.order[l], 3, 6) - 3)] += 1;
    return n;
  };
  const auto n0_in = counts(rb, true), n0_out = counts(rb, false);
  {
    const MesoSet s1 = loop_set(ra, nullptr, true);
    const auto si = surviving_rate(s0_in, s1), so = surviving_rate(s0_out, s1);
    for (std::size_t o = 0; o < 4; ++o)
      s.survival_inner[o] = si[o], s.survival_outer[o] = so[o];
  }
  // Inner weighted W2 of every snapshot (the precursor's series) and the samples around it.
  std::vector<double> w2g(h.size(), NAN), w2w(h.size(), NAN);
  double res_w = 0, res_b = 0, res_n = 0, net_w = 0, net_b = 0;
  s.w2_grain_min = s.w2_weber_min = INFINITY;
  for (std::size_t k = 0; k < h.size(); ++k) {
    const SnapshotRecord& r = *h[k];
    if (r.w2_grain.empty()) continue;
    w2g[k] = weighted(r.w2_grain, r.area, inside(r, true));
    w2w[k] = weighted(r.w2_weber, r.area, inside(r, true));
    if (k <= s.onset) {
      s.w2_grain_min = std::min(s.w2_grain_min, w2g[k]);
      s.w2_weber_min = std::min(s.w2_weber_min, w2w[k]);
    }
    if (k < s.before || k > s.after + 1) continue;
    DomainSample d;
    d.step = r.step, d.time = r.time, d.loading = r.loading;
    for (int q = 0; q < 2; ++q) {
      const bool want = q == 0;
      d.w2_grain[q] = weighted(r.w2_grain, r.area, inside(r, want));
      d.w2_weber[q] = weighted(r.w2_weber, r.area, inside(r, want));
      d.w2_weber_struct[q] = weighted(r.w2_weber_struct, r.v_struct, inside(r, want));
      d.w2_bagi[q] = weighted(r.w2_bagi, r.area, inside(r, want));
      d.residue_weber[q] = mean_abs(r, r.residue_weber, in, want);
      d.residue_bagi[q] = mean_abs(r, r.residue_bagi, in, want);
      d.residue_weber_net[q] = abs_mean(r, r.residue_weber, in, want);
      d.residue_bagi_net[q] = abs_mean(r, r.residue_bagi, in, want);
      d.porosity[q] = weighted(r.porosity_eff, r.area, inside(r, want));
      d.loop_density[q] = density(r, want);
      d.sliding_close[q] = sliding(r, in, want, nullptr);
      double e = 0, n = 0;
      for (std::size_t i = 0; i < r.grain.size(); ++i)
        if (in.contains(r.grain[i]) == want) e += r.ek[i], n += 1;
      d.ek_per_grain[q] = n > 0 ? e / n : NAN;
    }
    const MesoSet now = loop_set(r, nullptr, true);
    const auto si = surviving_rate(s0_in, now), so = surviving_rate(s0_out, now);
    for (std::size_t o = 0; o < 4; ++o)
      d.survival_inner[o] = si[o], d.survival_outer[o] = so[o];
    const auto ni = counts(r, true), no = counts(r, false);
    for (std::size_t o = 0; o < 4; ++o) {
      d.relative_inner[o] = n0_in[o] > 0 ? (ni[o] - n0_in[o]) / n0_in[o] : NAN;
      d.relative_outer[o] = n0_out[o] > 0 ? (no[o] - n0_out[o]) / n0_out[o] : NAN;
    }
    if (r.time >= b.onset_time && r.time <= b.end_time)
      res_w += d.residue_weber[0], res_b += d.residue_bagi[0], res_n += 1,
          net_w += d.residue_weber_net[0], net_b += d.residue_bagi_net[0];
    s.series.push_back(d);
  }
  if (res_n > 0) {
    s.residue_weber_mean = res_w / res_n, s.residue_bagi_mean = res_b / res_n;
    s.residue_weber_net_mean = net_w / res_n, s.residue_bagi_net_mean = net_b / res_n;
  }
  if (!std::isfinite(s.w2_grain_min)) s.w2_grain_min = NAN;
  if (!std::isfinite(s.w2_weber_min)) s.w2_weber_min = NAN;
  const double tr = b.scale > 0 ? b.scale : h[s.onset]->rearrangement;
  s.grain = precursor(h, w2g, s.onset, b.onset_time, window * tr, tr);
  s.weber = precursor(h, w2w, s.onset, b.onset_time, window * tr, tr);

  // Null model: boxes of the inner domain's size, placed uniformly over the loops' extent of
  // a history snapshot drawn uniformly; the same statistic with that snapshot as the onset.
  std::uint64_t rng = seed ^ (0x51ED27ull * static_cast<std::uint64_t>(b.id));
  const double bw = in.x1 - in.x0, bh = in.y1 - in.y0;
  for (int draw = 0; draw < null_draws; ++draw) {
    const auto k = std::min(h.size() - 1,
                            static_cast<std::size_t>(uniform(rng) * static_cast<double>(h.size())));
    const SnapshotRecord& r = *h[k];
    const double ux = uniform(rng), uy = uniform(rng);
    if (r.centroid.empty()) continue;
    Eigen::Vector2d lo = r.centroid[0], hi = r.centroid[0];
    for (const auto& c : r.centroid)
      lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
    Domain d;
    d.x0 = lo.x() + ux * std::max(0.0, hi.x() - lo.x() - bw), d.x1 = d.x0 + bw;
    d.y0 = lo.y() + uy * std::max(0.0, hi.y() - lo.y() - bh), d.y1 = d.y0 + bh;
    std::vector<double> g(h.size(), NAN), w(h.size(), NAN);
    const double trk = r.rearrangement > 0 ? r.rearrangement : tr;
    for (std::size_t q = 0; q <= k; ++q) {
      const SnapshotRecord& rq = *h[q];
      if (rq.w2_grain.empty() || rq.time < r.time - window * trk) continue;
      auto in_d = [&rq, &d](std::size_t l) { return d.contains(rq.centroid[l]); };
      g[q] = weighted(rq.w2_grain, rq.area, in_d);
      w[q] = weighted(rq.w2_weber, rq.area, in_d);
    }
    ++s.null_draws;
    s.null_hits_grain += precursor(h, g, k, r.time, window * trk, trk).hit;
    s.null_hits_weber += precursor(h, w, k, r.time, window * trk, trk).hit;
  }
  return s;
}

} // namespace mesogran::analysis
