#include "analysis/evolution.hpp"

#include <algorithm>
#include <iterator>

namespace mesogran::analysis {

namespace {

std::size_t common(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  std::size_t n = 0;
  for (auto p = a.begin(), q = b.begin(); p != a.end() && q != b.end();) {
    if (*p < *q)
      ++p;
    else if (*q < *p)
      ++q;
    else
      ++n, ++p, ++q;
  }
  return n;
}

double fraction(std::size_t part, std::size_t whole) {
  return whole ? static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

} // namespace

MesoSet meso_set(const LoopSet& loops) {
  MesoSet s;
  for (const GrainLoop& L : loops.loops)
    s.keys[static_cast<std::size_t>(std::clamp(L.order, 3, 6) - 3)].push_back(L.key);
  for (std::int64_t id : loops.rattler_ids)
    s.keys[kRattler].push_back(identity_hash(static_cast<std::uint64_t>(id)));
  for (auto& k : s.keys)
    std::sort(k.begin(), k.end());
  return s;
}

RelativeEvolution relative_evolution(const MesoSet& a, const MesoSet& b, const MesoSet& ref) {
  RelativeEvolution e;
  for (std::size_t m = 0; m < kMesoKinds; ++m) {
    const std::size_t both = common(a.keys[m], b.keys[m]);
    e.loss[m] = fraction(a.keys[m].size() - both, ref.keys[m].size()); // (2.32)
    e.gain[m] = fraction(b.keys[m].size() - both, ref.keys[m].size()); // (2.33)
  }
  return e;
}

std::array<double, kMesoKinds> surviving_rate(const MesoSet& ref, const MesoSet& now) {
  std::array<double, kMesoKinds> r{};
  for (std::size_t m = 0; m < kMesoKinds; ++m)
    r[m] = fraction(common(ref.keys[m], now.keys[m]), ref.keys[m].size());
  return r;
}

} // namespace mesogran::analysis
