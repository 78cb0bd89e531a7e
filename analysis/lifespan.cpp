#include "analysis/lifespan.hpp"

#include <cmath>

namespace mesogran::analysis {

LoopLifeTracker::LoopLifeTracker(std::vector<double> references) : rows_(references.size()) {
  for (double r : references)
    tables_.push_back({r, false, {}, {}});
}

void LoopLifeTracker::update(double loading, const LoopSet& loops) {
  ++snapshot_;
  for (const GrainLoop& L : loops.loops) {
    auto [it, born] = alive_.try_emplace(L.key, Alive{loading, snapshot_});
    (void)born;
    it->second.seen = snapshot_;
  }
  // Loops not seen in this snapshot are dead: their death is this loading.
  for (auto it = alive_.begin(); it != alive_.end();) {
    if (it->second.seen == snapshot_) {
      ++it;
      continue;
    }
    for (std::size_t t = 0; t < tables_.size(); ++t)
      if (const auto r = rows_[t].find(it->first); r != rows_[t].end()) {
        tables_[t].death[r->second] = loading;
        rows_[t].erase(r);
      }
    it = alive_.erase(it);
  }
  for (std::size_t t = 0; t < tables_.size(); ++t) {
    LifeTable& T = tables_[t];
    if (T.taken || loading < T.reference) continue;
    T.taken = true;
    T.reference = loading;
    for (const GrainLoop& L : loops.loops) {
      rows_[t].emplace(L.key, T.birth.size());
      T.birth.push_back(alive_.at(L.key).birth);
      T.death.push_back(NAN);
    }
  }
}

double LoopLifeTracker::birth(std::uint64_t key) const {
  const auto it = alive_.find(key);
  return it == alive_.end() ? NAN : it->second.birth;
}

std::vector<double> histogram(const std::vector<double>& values, double lo, double hi, int n) {
  std::vector<double> h(static_cast<std::size_t>(std::max(n, 1)), 0.0);
  if (!(hi > lo)) return h;
  for (double v : values) {
    if (!(v >= lo && v < hi)) continue;
    const auto b = static_cast<std::size_t>((v - lo) / (hi - lo) * n);
    h[std::min(b, h.size() - 1)] += 1;
  }
  return h;
}

} // namespace mesogran::analysis
