// Statistics of a burst over the analysed snapshots around it (thesis §4.2-4.3, §5.4.2): inner
// and outer domains (Fig. 4.16), porosity (4.3), loop density, sliding index (2.31), surviving
// rates (2.34), weighted second-order meso-works (4.4) and residues (3.23) over time, and the
// precursor statistic — the inner weighted W2 vanishing shortly before the onset — against the
// same statistic at random times and places (a null model).
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "analysis/bursts.hpp"
#include "analysis/domain_stats.hpp"

namespace mesogran::analysis {

// What the statistics of a burst read of one analysed snapshot.
struct SnapshotRecord {
  long step = 0;
  double time = 0, loading = 0;
  double rearrangement = 0; // d / sqrt(p / rho), s
  std::vector<Eigen::Vector2d> centroid;
  std::vector<double> area, v_struct, porosity_eff;
  // Per loop over the increment from this snapshot (empty until it completes): (3.20) with
  // the grain-averaged, partition Weber, structural Weber and partition Bagi meso-stresses,
  // and the residues (3.23).
  std::vector<double> w2_grain, w2_weber, w2_weber_struct, w2_bagi, residue_weber, residue_bagi;
  std::vector<int> order;
  std::vector<std::uint64_t> key;
  std::vector<Eigen::Vector2d> contact_point;
  std::vector<double> sliding; // (2.31) per contact with friction
  std::vector<Eigen::Vector2d> grain;
  std::vector<double> radius, ek;
  template <class Ar> void serialize(Ar& a) {
    a(step, time, loading, rearrangement, centroid, area, v_struct, porosity_eff);
    a(w2_grain, w2_weber, w2_weber_struct, w2_bagi, residue_weber, residue_bagi);
    a(order, key, contact_point, sliding, grain, radius, ek);
  }
};
using SnapshotHistory = std::deque<std::shared_ptr<SnapshotRecord>>;

// The inner domain of a burst: its box over its life grown by margin (m).
Domain inner_domain(const Burst& b, double margin);

// Inner and outer values of one snapshot (Figs. 4.18-4.23, 4.26, 4.29, 4.30, 5.26).
struct DomainSample {
  long step = 0;
  double time = 0, loading = 0;
  double w2_grain[2], w2_weber[2], w2_weber_struct[2], w2_bagi[2]; // (4.4) inner, outer, Pa
  double residue_weber[2], residue_bagi[2];         // mean |residue| (3.23) per loop, J
  double residue_weber_net[2], residue_bagi_net[2]; // |mean residue| per loop (signs cancel), J
  double ek_per_grain[2];                           // J
  double porosity[2];                               // (4.3)
  double loop_density[2];                           // loops per m^2
  double sliding_close[2];                          // contacts with I_p >= 0.9, fraction
  std::array<double, 4> survival_inner{}, survival_outer{}; // (2.34) from the snapshot before
  // (N - N0) / N0 of the loops of each order inside / outside, N0 before (Figs. 4.21, 4.22)
  std::array<double, 4> relative_inner{}, relative_outer{};
};

// The precursor statistic on a series of inner weighted W2: does it vanish (<= 0) in a
// snapshot within [onset - window, onset]? lead: onset minus the start of the last run of
// non-positive values in the window, in rearrangement times (NaN without a hit).
struct Precursor {
  bool hit = false;
  double lead = NAN;
};

struct BurstStatistics {
  Domain inner;
  std::size_t before = 0, onset = 0, after = 0; // history indices
  std::vector<DomainSample> series;             // from before to after (+1)
  // Sliding-index PDFs (10 bins over [0, 1]) inside/outside, before/after.
  std::array<std::vector<double>, 4> pdf; // inner before, outer before, inner after, outer after
  std::array<double, 4> sliding_close{};  // same order
  std::array<double, 4> survival_inner{}, survival_outer{}; // before -> after, L3..L6+
  double porosity_inner = NAN, porosity_outer = NAN;        // before the burst
  double density_inner = NAN, density_outer = NAN;
  double w2_grain_min = NAN, w2_weber_min = NAN; // inner, up to the onset
  Precursor grain, weber;                        // the precursor statistic
  // Null model: the same statistic in boxes of the inner domain's size at random places and
  // random history snapshots; draws and hits per definition.
  long null_draws = 0, null_hits_grain = 0, null_hits_weber = 0;
  double residue_weber_mean = NAN, residue_bagi_mean = NAN; // inner, over the burst
  // The other reading of Fig. 4.30's "absolute mean residue": |mean| over the inner loops.
  double residue_weber_net_mean = NAN, residue_bagi_net_mean = NAN;
};

// Statistics of burst b over the history (the snapshots around it). window: the precursor
// window in rearrangement times; null_draws: random (time, place) draws; seed: for them.
BurstStatistics burst_statistics(const Burst& b, const SnapshotHistory& h, double margin,
                                 double window, int null_draws, std::uint64_t seed);

} // namespace mesogran::analysis
