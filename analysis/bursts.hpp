// Bursts of kinetic energy (thesis §4.1.4, §4.2.1, §5.4.2): grains whose kinetic energy exceeds
// k times a reference, grouped into clusters of neighbours, followed in time as bursts with an
// onset, a peak and an end.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

#include "dem/simulation.hpp"

namespace mesogran::analysis {

struct BurstCluster {
  std::vector<std::int64_t> grains;                   // ids, sorted
  double energy = 0;                                  // J, sum of their kinetic energies
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero(); // energy-weighted, m
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero(); // bounding box, m
};

// Grain kinetic energies (3.9), J, by grain index.
std::vector<double> grain_kinetic_energies(const dem::Grains& g);

// Clusters of the grains with kinetic energy above threshold (J): two such grains are
// neighbours when their gap is below gap_ratio times the sum of their radii (contacts and
// near-contacts, since burst grains lose contacts). Clusters smaller than min_grains are dropped.
std::vector<BurstCluster> burst_clusters(const dem::Simulation& sim, const std::vector<double>& ek,
                                         double threshold, double gap_ratio, int min_grains);

struct Burst {
  long id = 0;
  long onset_step = 0, peak_step = 0, end_step = 0;
  double onset_time = 0, peak_time = 0, end_time = 0;
  double onset_loading = 0, peak_loading = 0, end_loading = 0;
  double peak_energy = 0; // J, cluster energy at the peak
  int max_grains = 0;     // largest cluster size
  double scale = 0;       // rearrangement time d / sqrt(p / rho) at the onset, s
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = Eigen::Vector2d::Constant(-1e300);
  std::vector<Eigen::Vector3d> path; // (time, x, y) of the centroid at each snapshot
  std::vector<std::int64_t> last;    // grains of the latest cluster (for the matching)
  Eigen::Vector2d last_lo = Eigen::Vector2d::Zero(), last_hi = Eigen::Vector2d::Zero(); // its box
  Eigen::Vector2d last_centroid = Eigen::Vector2d::Zero();
  int missed = 0; // snapshots without a matching cluster
};

// Follows clusters from snapshot to snapshot: a cluster sharing a grain with a running burst
// continues it (the largest share wins); one sharing none continues the running burst whose
// latest box, grown by `reach` (m), overlaps its own (the nearest centroid wins), since the
// energy passes to neighbouring grains between snapshots. A burst unmatched for more than
// `patience` snapshots ends. Finished bursts are moved to finished().
class BurstTracker {
public:
  explicit BurstTracker(int patience = 1, double reach = 0) : patience_(patience), reach_(reach) {}
  // One snapshot's clusters; a burst begun here takes scale (its rearrangement time, s).
  void update(long step, double time, double loading, const std::vector<BurstCluster>& clusters,
              double scale = 0);
  // The reach of the box matching, m (0: grains in common only).
  void set_reach(double reach) { reach_ = reach; }
  // Ends every running burst (at the end of the run).
  void close();
  std::vector<Burst>& finished() { return finished_; }
  const std::vector<Burst>& running() const { return running_; }
  long next_id() const { return next_id_; }
  // Saves or restores the whole tracker with an archive ar(x, ...) (checkpoints).
  template <class Ar> void serialize(Ar& ar) {
    ar(patience_, reach_, next_id_, running_, finished_);
  }

private:
  int patience_;
  double reach_;
  long next_id_ = 1;
  std::vector<Burst> running_, finished_;
};

} // namespace mesogran::analysis
