// Bursts (thesis §4.1.4): clusters of fast neighbours followed from onset to end, a burst that
// moves to neighbouring grains, frame clusters across a periodic boundary, Table 4.4 events and
// the minimum size and duration of a burst.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "analysis/burst_catalogue.hpp"
#include "analysis/bursts.hpp"
#include "dem/contacts.hpp"
#include "tests/lattice_fixture.hpp"

using namespace mesogran;
using test_fixtures::Lattice;

TEST(Bursts, ClustersOfFastNeighboursAreFollowedFromOnsetToEnd) {
  Lattice lat;
  auto& sim = lat.sim;
  // Seven grains around (and including) grain 3*8+4 move fast: one cluster; one far grain too
  // (a cluster of one, dropped by min_grains).
  std::vector<double> ek(sim.grains.size(), 1e-9);
  const std::size_t centre = 3 * 8 + 4;
  int hot = 0;
  for (std::size_t i = 0; i < sim.grains.size(); ++i) {
    const double d =
        std::hypot(sim.grains.x[i] - sim.grains.x[centre], sim.grains.y[i] - sim.grains.y[centre]);
    if (d < 1.1 * lat.a) ek[i] = 1e-6, ++hot;
  }
  ek[0] = 1e-6;
  ASSERT_EQ(hot, 7);
  auto clusters = analysis::burst_clusters(sim, ek, 5e-9, 0.1, 3);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0].grains.size(), 7u);
  EXPECT_NEAR(clusters[0].energy, 7e-6, 1e-18);
  // Frames keep positions in float (6e-8 relative): the centroid is exact to that.
  EXPECT_NEAR(clusters[0].centroid.x(), sim.grains.x[centre], 1.2e-7 * sim.grains.x[centre]);
  analysis::BurstTracker tracker(1);
  tracker.update(100, 0.1, 0.001, clusters);
  clusters[0].energy = 2e-5; // the peak
  tracker.update(200, 0.2, 0.002, clusters);
  clusters[0].energy = 1e-6;
  clusters[0].grains.erase(clusters[0].grains.begin()); // shrinking, still sharing grains
  tracker.update(300, 0.3, 0.003, clusters);
  tracker.update(400, 0.4, 0.004, {}); // quiet once: still running (patience 1)
  EXPECT_TRUE(tracker.finished().empty());
  tracker.update(500, 0.5, 0.005, {});
  ASSERT_EQ(tracker.finished().size(), 1u);
  const auto& b = tracker.finished()[0];
  EXPECT_EQ(b.onset_step, 100);
  EXPECT_EQ(b.peak_step, 200);
  EXPECT_EQ(b.end_step, 300);
  EXPECT_EQ(b.max_grains, 7);
  EXPECT_EQ(b.path.size(), 3u);
}

// Between snapshots the energy passes to neighbouring grains: a cluster with other grains
// whose box lies within the reach of a running burst's box continues it; a far one does not.
TEST(Bursts, AClusterThatMovedToNeighbouringGrainsContinuesItsBurst) {
  auto cluster = [](std::int64_t first_id, double x) {
    analysis::BurstCluster c;
    for (std::int64_t k = 0; k < 6; ++k)
      c.grains.push_back(first_id + k);
    c.energy = 1e-6;
    c.centroid = Eigen::Vector2d(x, 0.0);
    c.lo = Eigen::Vector2d(x - 0.01, -0.01);
    c.hi = Eigen::Vector2d(x + 0.01, 0.01);
    return c;
  };
  for (double reach : {0.0, 0.005}) {
    analysis::BurstTracker tracker(1, reach);
    tracker.update(100, 0.1, 0.001, {cluster(1, 0.0)});
    tracker.update(200, 0.2, 0.002, {cluster(101, 0.024), cluster(201, 0.5)}); // gap 0.004; far
    tracker.close();
    const auto& f = tracker.finished();
    if (reach == 0) {
      EXPECT_EQ(f.size(), 3u); // grains only: three bursts
    } else {
      ASSERT_EQ(f.size(), 2u); // the moved cluster continues the first; the far one is new
      EXPECT_EQ(f[0].onset_step, 100);
      EXPECT_EQ(f[0].end_step, 200);
      EXPECT_EQ(f[0].path.size(), 2u);
      EXPECT_EQ(f[1].onset_step, 200);
    }
  }
}

// Clusters across the periodic boundary of a frame are one; a whole-sample event is a run of
// snapshots above the threshold; a burst needs its size and duration.
TEST(Bursts, FrameClustersJoinAcrossThePeriodicBoundaryAndEventsAreRuns) {
  analysis::HotFrame f;
  f.h << 0.1, 0, 0, 0.1;
  f.periodic_x = true;
  f.grains = 100;
  for (int k = 0; k < 4; ++k) { // two grains each side of x = 0 / 0.1, touching across it
    f.id.push_back(k);
    f.x.push_back(k < 2 ? 0.00105f + 0.002f * static_cast<float>(k)
                        : 0.09895f - 0.002f * static_cast<float>(k - 2));
    f.y.push_back(0.05f);
    f.r.push_back(0.001f);
    f.ek.push_back(1.0);
  }
  EXPECT_EQ(analysis::frame_clusters(f, 0.5, 0.1, 1).size(), 1u);
  f.periodic_x = false;
  EXPECT_EQ(analysis::frame_clusters(f, 0.5, 0.1, 1).size(), 2u);

  std::vector<analysis::HotFrame> h(6);
  const double e[6] = {1, 6, 7, 1, 8, 1};
  for (int k = 0; k < 6; ++k)
    h[static_cast<std::size_t>(k)].step = k, h[static_cast<std::size_t>(k)].mean_ek = e[k],
    h[static_cast<std::size_t>(k)].grains = 1;
  const auto ev = analysis::kinetic_events(h, 5.0);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].start_step, 1);
  EXPECT_EQ(ev[0].end_step, 2);
  EXPECT_EQ(ev[0].peak_energy, 7.0);

  analysis::BurstRule rule;
  analysis::Burst b;
  b.max_grains = 10, b.onset_time = 0, b.end_time = 2e-3, b.scale = 1e-3;
  EXPECT_TRUE(analysis::is_burst(b, rule, 1000));  // 1 % of 1,000 = 10 grains, 2 t_r
  EXPECT_FALSE(analysis::is_burst(b, rule, 1100)); // 11 needed
  b.end_time = 0.5e-3;
  EXPECT_FALSE(analysis::is_burst(b, rule, 1000)); // half a rearrangement time
}
