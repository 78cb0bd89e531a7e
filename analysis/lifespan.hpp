// Lifespan and life expectancy of grain loops (thesis §2.3.2, Fig. 5.9): for the loops present
// at a reference loading, the loading at which each was formed (it has existed without a
// break since) and the loading at which it disappears. Loop identity: GrainLoop::key.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "analysis/loops.hpp"

namespace mesogran::analysis {

// Births and deaths of the loops alive at one reference loading.
struct LifeTable {
  double reference = 0;      // loading of the reference snapshot
  bool taken = false;        // the reference snapshot has been reached
  std::vector<double> birth; // per loop alive at the reference: loading of its formation
  std::vector<double> death; // loading at which it was first missing (NaN: alive at the end)
};

class LoopLifeTracker {
public:
  // references: loadings at which the populations are taken (the first snapshot at or after).
  explicit LoopLifeTracker(std::vector<double> references);
  // One analysed snapshot, in increasing loading; loops first seen here are born at loading.
  void update(double loading, const LoopSet& loops);
  const std::vector<LifeTable>& tables() const { return tables_; }
  // Loading at which the loop with this key was formed (NaN if it is not alive).
  double birth(std::uint64_t key) const;
  // Saves or restores the whole tracker with an archive ar(x, ...) (checkpoints).
  template <class Ar> void serialize(Ar& ar) {
    ar(alive_, rows_, snapshot_);
    for (auto& t : tables_)
      ar(t.reference, t.taken, t.birth, t.death);
  }

private:
  struct Alive {
    double birth = 0;
    long seen = 0; // snapshot index of the last sighting
    template <class Ar> void serialize(Ar& ar) { ar(birth, seen); }
  };
  std::unordered_map<std::uint64_t, Alive> alive_;
  // Per reference table: key -> row in birth/death.
  std::vector<std::unordered_map<std::uint64_t, std::size_t>> rows_;
  std::vector<LifeTable> tables_;
  long snapshot_ = 0;
};

// Histogram of values over [lo, hi) in n equal bins; values outside are not counted.
std::vector<double> histogram(const std::vector<double>& values, double lo, double hi, int n);

} // namespace mesogran::analysis
