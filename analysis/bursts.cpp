#include "analysis/bursts.hpp"

#include "analysis/burst_catalogue.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace mesogran::analysis {

std::vector<double> grain_kinetic_energies(const dem::Grains& g) {
  std::vector<double> ek(g.size());
  for (std::size_t i = 0; i < g.size(); ++i)
    ek[i] = 0.5 * (g.m[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i]) + g.J[i] * g.w[i] * g.w[i]);
  return ek;
}

std::vector<BurstCluster> burst_clusters(const dem::Simulation& sim, const std::vector<double>& ek,
                                         double threshold, double gap_ratio, int min_grains) {
  // Kept grains >= threshold, hot grains > threshold: the frame holds exactly the hot ones.
  return frame_clusters(hot_frame(sim, ek, threshold, 0.0), threshold, gap_ratio, min_grains);
}

namespace {
std::size_t shared(const std::vector<std::int64_t>& a, const std::vector<std::int64_t>& b) {
  std::size_t n = 0;
  for (std::size_t p = 0, q = 0; p < a.size() && q < b.size();)
    if (a[p] < b[q])
      ++p;
    else if (b[q] < a[p])
      ++q;
    else
      ++n, ++p, ++q;
  return n;
}
} // namespace

void BurstTracker::update(long step, double time, double loading,
                          const std::vector<BurstCluster>& clusters, double scale) {
  std::vector<char> matched(running_.size(), 0);
  for (const BurstCluster& c : clusters) {
    std::size_t best = SIZE_MAX, most = 0;
    for (std::size_t b = 0; b < running_.size(); ++b)
      if (const std::size_t s = shared(running_[b].last, c.grains); s > most) most = s, best = b;
    if (best == SIZE_MAX && reach_ > 0) { // no grain in common: the nearest overlapping box
      double nearest = INFINITY;
      for (std::size_t b = 0; b < running_.size(); ++b) {
        const Burst& r = running_[b];
        if (matched[b] || (r.last_lo.array() - reach_ > c.hi.array()).any() ||
            (r.last_hi.array() + reach_ < c.lo.array()).any())
          continue;
        if (const double d = (r.last_centroid - c.centroid).norm(); d < nearest)
          nearest = d, best = b;
      }
    }
    if (best == SIZE_MAX || matched[best]) { // a new burst (or a split: its own burst)
      Burst nb;
      nb.id = next_id_++;
      nb.onset_step = nb.peak_step = step;
      nb.onset_time = nb.peak_time = time;
      nb.onset_loading = nb.peak_loading = loading;
      nb.scale = scale;
      running_.push_back(std::move(nb));
      matched.push_back(0);
      best = running_.size() - 1;
    }
    Burst& b = running_[best];
    matched[best] = 1;
    b.missed = 0;
    b.end_step = step, b.end_time = time, b.end_loading = loading;
    if (c.energy > b.peak_energy) {
      b.peak_energy = c.energy;
      b.peak_step = step, b.peak_time = time, b.peak_loading = loading;
    }
    b.max_grains = std::max(b.max_grains, static_cast<int>(c.grains.size()));
    b.lo = b.lo.cwiseMin(c.lo);
    b.hi = b.hi.cwiseMax(c.hi);
    b.path.emplace_back(time, c.centroid.x(), c.centroid.y());
    b.last = c.grains;
    b.last_lo = c.lo, b.last_hi = c.hi, b.last_centroid = c.centroid;
  }
  for (std::size_t b = 0; b < running_.size();) {
    if (!matched[b] && ++running_[b].missed > patience_) {
      finished_.push_back(std::move(running_[b]));
      running_.erase(running_.begin() + static_cast<long>(b));
      matched.erase(matched.begin() + static_cast<long>(b));
    } else {
      ++b;
    }
  }
}

void BurstTracker::close() {
  for (auto& b : running_)
    finished_.push_back(std::move(b));
  running_.clear();
}

} // namespace mesogran::analysis
