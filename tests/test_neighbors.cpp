// The Verlet list must contain exactly the pairs that an all-pairs search finds, with
// or without periodicity, and keep contact history across rebuilds and reordering.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>

#include "dem/neighbor_list.hpp"
#include "dem/packing.hpp"

using namespace mesogran::dem;

static std::vector<std::pair<std::int64_t, std::int64_t>> by_id(const Grains& g,
                                                                const PairList& pl) {
  std::vector<std::pair<std::int64_t, std::int64_t>> out;
  for (std::size_t i = 0; i < g.size(); ++i)
    for (std::uint32_t k = pl.start[i]; k < pl.start[i + 1]; ++k) {
      auto a = g.id[i], b = g.id[pl.j[k]];
      out.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(out.begin(), out.end());
  return out;
}

static void check_against_brute_force(bool px, bool py, double shear) {
  Simulation sim;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  sim.cell.periodic_x = px;
  sim.cell.periodic_y = py;
  sim.cell.h << 0.1, shear, 0.0, 0.08;
  for (int k = 0; k < 600; ++k)
    sim.grains.add(0.1 * u(rng) + 0.08 * shear * u(rng), 0.08 * u(rng), 1e-3 + 1e-3 * u(rng), 2600,
                   MassModel::kSphere, 1.0);
  std::vector<Wall> walls;
  NeighborSettings ns{5e-4, true};
  build_neighbors(sim.grains, walls, sim.cell, sim.pairs, ns);
  auto ref = brute_force_pairs(sim.grains, sim.cell, ns.skin);
  std::vector<std::pair<std::int64_t, std::int64_t>> ref_ids;
  for (auto [i, j] : ref)
    ref_ids.emplace_back(std::min(sim.grains.id[i], sim.grains.id[j]),
                         std::max(sim.grains.id[i], sim.grains.id[j]));
  std::sort(ref_ids.begin(), ref_ids.end());
  EXPECT_EQ(by_id(sim.grains, sim.pairs), ref_ids);
  EXPECT_GT(ref_ids.size(), 100u);
}

TEST(Neighbors, MatchesBruteForceOpen) {
  check_against_brute_force(false, false, 0.0);
}
TEST(Neighbors, MatchesBruteForcePeriodicX) {
  check_against_brute_force(true, false, 0.0);
}
TEST(Neighbors, MatchesBruteForceFullyPeriodicSheared) {
  check_against_brute_force(true, true, 0.03);
}

TEST(Neighbors, HistorySurvivesRebuildAndReorder) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 300;
  Box box = make_cloud(sim, spec);
  add_box_walls(sim, box, 0.3);
  sim.local_damping = 0.2;
  sim.initialize();
  compress_isotropic(sim, 1e5, 0.05, 0.01, 40000);
  // Snapshot tangential state by grain id pair, rebuild with reordering, compare.
  std::map<std::pair<std::int64_t, std::int64_t>, double> before;
  for (std::size_t i = 0; i < sim.grains.size(); ++i)
    for (std::uint32_t k = sim.pairs.start[i]; k < sim.pairs.start[i + 1]; ++k)
      if (sim.pairs.ut[k] != 0)
        before[{std::min(sim.grains.id[i], sim.grains.id[sim.pairs.j[k]]),
                std::max(sim.grains.id[i], sim.grains.id[sim.pairs.j[k]])}] = sim.pairs.ut[k];
  ASSERT_GT(before.size(), 50u);
  // A larger skin gives larger bins, so the rebuild really permutes the grains.
  const auto order_before = sim.grains.id;
  sim.neighbor.skin *= 7;
  build_neighbors(sim.grains, sim.walls, sim.cell, sim.pairs, sim.neighbor);
  std::size_t found = 0;
  for (std::size_t i = 0; i < sim.grains.size(); ++i)
    for (std::uint32_t k = sim.pairs.start[i]; k < sim.pairs.start[i + 1]; ++k) {
      auto key = std::make_pair(std::min(sim.grains.id[i], sim.grains.id[sim.pairs.j[k]]),
                                std::max(sim.grains.id[i], sim.grains.id[sim.pairs.j[k]]));
      auto it = before.find(key);
      if (it != before.end()) {
        EXPECT_EQ(sim.pairs.ut[k], it->second);
        ++found;
      }
    }
  EXPECT_EQ(found, before.size());
  EXPECT_NE(sim.grains.id, order_before);
}

// Under an affine deformation of a periodic cell, no pair moves closer except by the cell's
// strain: the list stays valid without a rebuild. Every contact that exists while
// needs_rebuild() says false must be in the list, whatever the mix of strain and
// non-affine motion.
TEST(Neighbors, AffineMotionOfAPeriodicCellKeepsTheList) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  long kept = 0, rebuilt = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Simulation sim;
    sim.cell.periodic_x = sim.cell.periodic_y = true;
    sim.cell.origin << 0.01, -0.02;
    sim.cell.h << 0.1, 0.01, 0.0, 0.08;
    for (int k = 0; k < 400; ++k)
      sim.grains.add(0.1 * u(rng) + 0.01 * u(rng), 0.08 * u(rng) - 0.02, 1e-3 + 1e-3 * u(rng), 2600,
                     MassModel::kSphere, 1.0);
    std::vector<Wall> walls;
    const NeighborSettings ns{4e-4, true};
    build_neighbors(sim.grains, walls, sim.cell, sim.pairs, ns);
    // A strain up to 4e-3 and non-affine moves up to 3e-4 m, about the origin.
    Eigen::Matrix2d F = Eigen::Matrix2d::Identity();
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        F(a, b) += 4e-3 * (2 * u(rng) - 1);
    const double jitter = trial < 20 ? 0.0 : 3e-4 * u(rng); // the first 20: pure strain
    for (std::size_t i = 0; i < sim.grains.size(); ++i) {
      const Eigen::Vector2d x =
          sim.cell.origin +
          F * (Eigen::Vector2d(sim.grains.x[i], sim.grains.y[i]) - sim.cell.origin);
      sim.grains.x[i] = x.x() + jitter * (2 * u(rng) - 1);
      sim.grains.y[i] = x.y() + jitter * (2 * u(rng) - 1);
    }
    sim.cell.h = F * sim.cell.h;
    if (needs_rebuild(sim.grains, walls, sim.cell, sim.pairs)) {
      EXPECT_GE(trial, 20) << "pure strain of 4e-3 rebuilt the list";
      ++rebuilt;
      continue;
    }
    ++kept;
    const auto listed = by_id(sim.grains, sim.pairs);
    for (auto [i, j] : brute_force_pairs(sim.grains, sim.cell, 0.0)) {
      const std::pair<std::int64_t, std::int64_t> key{std::min(sim.grains.id[i], sim.grains.id[j]),
                                                      std::max(sim.grains.id[i], sim.grains.id[j])};
      ASSERT_TRUE(std::binary_search(listed.begin(), listed.end(), key))
          << "contact " << key.first << "-" << key.second << " missing at trial " << trial;
    }
  }
  // Pure strain of 4e-3 moves grains up to 0.5 mm, more than the 0.4 mm skin: a bound on
  // absolute displacements rebuilds there. Non-affine moves beyond skin / 2 must rebuild.
  EXPECT_GT(kept, 40);
  EXPECT_GT(rebuilt, 40);
}
