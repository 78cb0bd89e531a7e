// Bursts of kinetic energy as the thesis defines them (§4.1.4, Table 4.3; §5.4.2) with a
// physical minimum size and duration, and the whole-sample event count of Table 4.4.
//
// What a burst needs of a snapshot is kept as a HotFrame: the grains at or above a floor of
// kinetic energy, rounded to float, so that the in-situ pass (on a provisional reference) and
// the final pass (on the reference known at the end, from the frames the run kept) detect from
// the same numbers with the same code.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "analysis/bursts.hpp"
#include "dem/simulation.hpp"

namespace mesogran::analysis {

struct HotFrame {
  long step = 0;
  double time = 0, loading = 0;
  double mean_ek = 0;       // mean grain kinetic energy (3.9) of every grain, J
  double floor = 0;         // grains below this energy were not kept, J
  double rearrangement = 0; // d / sqrt(p / rho) (§2.1.3) at this snapshot, s
  long grains = 0;          // grains of the sample
  Eigen::Matrix2d h = Eigen::Matrix2d::Identity(); // cell matrix (columns: periods), m
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  bool periodic_x = false, periodic_y = false;
  std::vector<std::int64_t> id;
  std::vector<float> x, y, r; // m: float, so the kept frames are small
  std::vector<double> ek;     // J
  template <class Ar> void serialize(Ar& ar) {
    ar(step, time, loading, mean_ek, floor, rearrangement, grains, h, origin, periodic_x);
    ar(periodic_y, id, x, y, r, ek);
  }
};

// The frame of a state: every grain with kinetic energy ek >= floor (J).
HotFrame hot_frame(const dem::Simulation& sim, const std::vector<double>& ek, double floor,
                   double rearrangement);

// Clusters of the frame's grains above threshold (J, >= the frame's floor): neighbours when
// their gap is below gap_ratio (R_i + R_j) (periodic images included); clusters smaller than
// min_grains are dropped. Grid search: O(n) in the frame's grains.
std::vector<BurstCluster> frame_clusters(const HotFrame& f, double threshold, double gap_ratio,
                                         int min_grains);

// The detection rule: the reference (window mean, Table 4.3, or current mean, §5.4.2), the
// threshold factor and what makes a tracked cluster a burst.
struct BurstRule {
  double k = 5;                // a grain is hot above k x reference
  bool window = true;          // reference: mean over [from, to] (else the current mean)
  double from = 0, to = 1e300; // window of the loading
  double gap = 0.1;            // neighbours: gap below gap x (R_i + R_j)
  int cluster_min = 3;         // smallest cluster tracked
  double min_fraction = 0.01;  // a burst reaches at least this fraction of the grains
  double min_duration = 1;     // and lasts at least this many rearrangement times
  int patience = 1;            // snapshots a burst may go unseen
  double reach = 1;            // matching reach, in mean diameters
};

// Whether a tracked cluster is a burst: size and duration (duration in the rearrangement
// time at its onset, Burst::scale).
bool is_burst(const Burst& b, const BurstRule& rule, long grains);

// Tracks frames into bursts under a rule; threshold of each frame given by the caller.
class BurstDetector {
public:
  BurstDetector() = default;
  BurstDetector(const BurstRule& rule, double mean_diameter);
  // One frame, in order; threshold in J.
  void feed(const HotFrame& f, double threshold);
  // Ends every running track.
  void close();
  // The matching reach, m (Burst reach x the current mean diameter).
  void set_reach(double reach) { tracker_.set_reach(reach); }
  // Tracks finished since the last call (bursts and the rest), moved out.
  std::vector<Burst> take_finished();
  const BurstTracker& tracker() const { return tracker_; }
  long tracks() const { return tracks_; }
  template <class Ar> void serialize(Ar& ar) { ar(tracker_, tracks_); }

private:
  BurstRule rule_;
  BurstTracker tracker_{1};
  long tracks_ = 0;
};

// Whole-sample events (Table 4.4): maximal runs of snapshots whose total kinetic energy
// exceeds a threshold.
struct KineticEvent {
  long start_step = 0, end_step = 0;
  double start_loading = 0, end_loading = 0, peak_loading = 0;
  double peak_energy = 0; // J, total kinetic energy at the peak
};
std::vector<KineticEvent> kinetic_events(const std::vector<HotFrame>& headers, double threshold);

} // namespace mesogran::analysis
