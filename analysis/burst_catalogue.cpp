#include "analysis/burst_catalogue.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace mesogran::analysis {

HotFrame hot_frame(const dem::Simulation& sim, const std::vector<double>& ek, double floor,
                   double rearrangement) {
  HotFrame f;
  f.step = sim.step;
  f.time = sim.time;
  f.grains = static_cast<long>(ek.size());
  f.mean_ek = ek.empty()
                  ? 0.0
                  : std::accumulate(ek.begin(), ek.end(), 0.0) / static_cast<double>(ek.size());
  f.floor = floor;
  f.rearrangement = rearrangement;
  f.h = sim.cell.h;
  f.origin = sim.cell.origin;
  f.periodic_x = sim.cell.periodic_x;
  f.periodic_y = sim.cell.periodic_y;
  const dem::Grains& g = sim.grains;
  for (std::size_t i = 0; i < ek.size(); ++i) {
    if (!(ek[i] >= floor)) continue;
    f.id.push_back(g.id[i]);
    f.x.push_back(static_cast<float>(g.x[i]));
    f.y.push_back(static_cast<float>(g.y[i]));
    f.r.push_back(static_cast<float>(g.r[i]));
    f.ek.push_back(ek[i]);
  }
  return f;
}

std::vector<BurstCluster> frame_clusters(const HotFrame& f, double threshold, double gap_ratio,
                                         int min_grains) {
  std::vector<std::uint32_t> hot;
  double rmax = 0;
  for (std::size_t q = 0; q < f.id.size(); ++q)
    if (f.ek[q] > threshold)
      hot.push_back(static_cast<std::uint32_t>(q)), rmax = std::max<double>(rmax, f.r[q]);
  std::vector<BurstCluster> kept;
  if (hot.empty()) return kept;
  const std::size_t n = hot.size();
  // Positions in cell coordinates s = h^-1 (x - origin), wrapped along the periodic axes.
  const Eigen::Matrix2d hinv = f.h.inverse();
  std::vector<Eigen::Vector2d> s(n);
  for (std::size_t a = 0; a < n; ++a) {
    Eigen::Vector2d v = hinv * (Eigen::Vector2d(f.x[hot[a]], f.y[hot[a]]) - f.origin);
    if (f.periodic_x) v.x() -= std::floor(v.x());
    if (f.periodic_y) v.y() -= std::floor(v.y());
    s[a] = v;
  }
  // Grid in cell coordinates; a bin spans at least the reach in metres along each axis.
  const double reach = 2.0 * rmax * (1.0 + gap_ratio);
  const double area = std::fabs(f.h.determinant());
  const double wx = area / f.h.col(1).norm(), wy = area / f.h.col(0).norm(); // cell widths
  Eigen::Vector2d lo = s[0], hi = s[0];
  for (const auto& v : s)
    lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  if (f.periodic_x) lo.x() = 0, hi.x() = 1;
  if (f.periodic_y) lo.y() = 0, hi.y() = 1;
  auto bins = [&](double span, double width) {
    return std::max(1L, std::min(4096L, static_cast<long>(std::floor(span * width / reach))));
  };
  const long nx = bins(hi.x() - lo.x(), wx), ny = bins(hi.y() - lo.y(), wy);
  auto bin = [&](double v, double o, double span, long nb) {
    return std::clamp(
        static_cast<long>(std::floor((v - o) / (span > 0 ? span : 1.0) * static_cast<double>(nb))),
        0L, nb - 1);
  };
  std::vector<long> cell(n);
  std::vector<std::uint32_t> first(static_cast<std::size_t>(nx * ny) + 1, 0), item(n);
  for (std::size_t a = 0; a < n; ++a) {
    cell[a] = bin(s[a].y(), lo.y(), hi.y() - lo.y(), ny) * nx +
              bin(s[a].x(), lo.x(), hi.x() - lo.x(), nx);
    ++first[static_cast<std::size_t>(cell[a]) + 1];
  }
  for (std::size_t b = 0; b + 1 < first.size(); ++b)
    first[b + 1] += first[b];
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t a = 0; a < n; ++a)
      item[fill[static_cast<std::size_t>(cell[a])]++] = static_cast<std::uint32_t>(a);
  }
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t a) {
    while (parent[a] != a)
      a = parent[a] = parent[parent[a]];
    return a;
  };
  for (std::size_t a = 0; a < n; ++a) {
    const long cx = cell[a] % nx, cy = cell[a] / nx;
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) {
        long px = cx + dx, py = cy + dy;
        if (px < 0 || px >= nx) {
          if (!f.periodic_x) continue;
          px = (px + nx) % nx;
        }
        if (py < 0 || py >= ny) {
          if (!f.periodic_y) continue;
          py = (py + ny) % ny;
        }
        const auto c = static_cast<std::size_t>(py * nx + px);
        for (std::uint32_t e = first[c]; e < first[c + 1]; ++e) {
          const std::uint32_t b = item[e];
          if (b <= a) continue;
          Eigen::Vector2d d = s[b] - s[a];
          if (f.periodic_x) d.x() -= std::round(d.x());
          if (f.periodic_y) d.y() -= std::round(d.y());
          const double rr = static_cast<double>(f.r[hot[a]]) + f.r[hot[b]];
          if ((f.h * d).norm() - rr < gap_ratio * rr)
            parent[find(static_cast<std::uint32_t>(a))] = find(b);
        }
      }
  }
  std::vector<std::int32_t> slot(n, -1);
  std::vector<BurstCluster> out;
  for (std::size_t a = 0; a < n; ++a) {
    const std::uint32_t root = find(static_cast<std::uint32_t>(a));
    const std::uint32_t q = hot[a];
    const Eigen::Vector2d p(f.x[q], f.y[q]);
    if (slot[root] < 0) {
      slot[root] = static_cast<std::int32_t>(out.size());
      out.emplace_back();
      out.back().lo = out.back().hi = p;
    }
    BurstCluster& c = out[static_cast<std::size_t>(slot[root])];
    c.grains.push_back(f.id[q]);
    c.energy += f.ek[q];
    c.centroid += f.ek[q] * p;
    const Eigen::Vector2d rv = Eigen::Vector2d::Constant(f.r[q]);
    c.lo = c.lo.cwiseMin(p - rv);
    c.hi = c.hi.cwiseMax(p + rv);
  }
  for (auto& c : out)
    if (static_cast<int>(c.grains.size()) >= min_grains) {
      c.centroid /= c.energy;
      std::sort(c.grains.begin(), c.grains.end());
      kept.push_back(std::move(c));
    }
  return kept;
}

bool is_burst(const Burst& b, const BurstRule& rule, long grains) {
  const double size = std::max(1.0, std::ceil(rule.min_fraction * static_cast<double>(grains)));
  return b.max_grains >= size && b.end_time - b.onset_time >= rule.min_duration * b.scale;
}

BurstDetector::BurstDetector(const BurstRule& rule, double mean_diameter)
    : rule_(rule), tracker_(rule.patience, rule.reach * mean_diameter) {}

void BurstDetector::feed(const HotFrame& f, double threshold) {
  const long before = tracker_.next_id();
  tracker_.update(f.step, f.time, f.loading,
                  frame_clusters(f, threshold, rule_.gap, rule_.cluster_min), f.rearrangement);
  tracks_ += tracker_.next_id() - before;
}

void BurstDetector::close() {
  tracker_.close();
}

std::vector<Burst> BurstDetector::take_finished() {
  std::vector<Burst> out = std::move(tracker_.finished());
  tracker_.finished().clear();
  return out;
}

std::vector<KineticEvent> kinetic_events(const std::vector<HotFrame>& headers, double threshold) {
  std::vector<KineticEvent> out;
  bool in = false;
  for (const HotFrame& f : headers) {
    const double e = f.mean_ek * static_cast<double>(f.grains);
    if (e > threshold) {
      if (!in) {
        out.emplace_back();
        out.back().start_step = f.step;
        out.back().start_loading = f.loading;
        in = true;
      }
      KineticEvent& ev = out.back();
      ev.end_step = f.step, ev.end_loading = f.loading;
      if (e > ev.peak_energy) ev.peak_energy = e, ev.peak_loading = f.loading;
    } else {
      in = false;
    }
  }
  return out;
}

} // namespace mesogran::analysis
