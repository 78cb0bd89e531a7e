// A checkpoint restores the exact state: the restarted run matches the uninterrupted one
// bit for bit (same binary, one thread), through neighbour rebuilds and grain reordering.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>

#include "dem/io/checkpoint.hpp"
#include "dem/io/hdf5_file.hpp"
#include "dem/io/output.hpp"
#include "dem/packing.hpp"
#include "dem/timestep.hpp"

using namespace mesogran;

// Row blocks (and threads) engage from 2048 grains: threaded runs use a larger sample.
// The sample is grown to contact first; a small skin makes the continuation rebuild often.
static dem::Simulation make_run(int threads = 1, long count = 0) {
  dem::Simulation sim;
  sim.threads = threads;
  dem::CloudSpec spec;
  spec.count = count > 0 ? count : threads > 1 ? 2200 : 250;
  spec.gap = 0.01;
  const dem::Box box = dem::make_cloud(sim, spec);
  dem::add_box_walls(sim, box, 0.3);
  sim.local_damping = 0.2;
  sim.neighbor.skin = 0.05 * spec.mean_radius;
  sim.initialize();
  dem::grow_radii(sim, spec.density, spec.mass_model, 5e4, 0.05, 0.05, 4000);
  sim.gravity.magnitude = 9.81;
  sim.gravity.rate = 0.5;
  sim.gravity.angle_max = 0.3;
  for (auto& w : sim.walls) {
    w.control = dem::WallControl::kStress;
    w.target_stress = 5e4;
    w.max_speed = 0.2;
  }
  return sim;
}

class Restart : public ::testing::TestWithParam<int> {};

TEST_P(Restart, ReproducesUninterruptedRunExactly) {
  const int threads = GetParam();
  const std::string dir = ::testing::TempDir() + "/mesogran_restart" + std::to_string(threads);
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/ckpt.h5";
  dem::Simulation a = make_run(threads);
  for (int s = 0; s < 3000; ++s)
    a.advance();
  io::save_checkpoint(a, {{"phase", 1}, {"H0", 0.123}}, path);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const long builds_at_ckpt = a.pairs.builds;
  for (int s = 0; s < 4000; ++s)
    a.advance();
  ASSERT_GT(a.pairs.builds, builds_at_ckpt);         // the continuation rebuilt the list
  if (threads > 1) ASSERT_GE(a.pairs.size(), 1024u); // and took the threaded path

  dem::Simulation b;
  io::SceneState scene;
  io::load_checkpoint(path, b, scene);
  EXPECT_EQ(scene.at("H0"), 0.123);
  for (int s = 0; s < 4000; ++s)
    b.advance();
  ASSERT_EQ(a.grains.size(), b.grains.size());
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.grains.id, b.grains.id);
  EXPECT_EQ(a.grains.x, b.grains.x);
  EXPECT_EQ(a.grains.vy, b.grains.vy);
  EXPECT_EQ(a.grains.w, b.grains.w);
  EXPECT_EQ(a.pairs.ut, b.pairs.ut);
  EXPECT_EQ(a.pairs.slip, b.pairs.slip);
  EXPECT_EQ(a.energy.plastic, b.energy.plastic);
  EXPECT_EQ(a.energy.residual(), b.energy.residual());
  EXPECT_EQ(a.walls[3].position, b.walls[3].position);
  EXPECT_EQ(a.gravity.angle, b.gravity.angle);
  EXPECT_EQ(b.threads, threads);
}

INSTANTIATE_TEST_SUITE_P(Threads, Restart, ::testing::Values(1, 2));

// The forces are summed in fixed row blocks: any thread count gives the same bits (4,400
// grains in blocks of at least 1,024: 4 blocks, so 3 and 7 threads share them unevenly), the
// blocked sums agree with one plain pass to round-off, and overwrite clears whatever the
// arrays held.
class ThreadedForces : public ::testing::TestWithParam<int> {};
TEST_P(ThreadedForces, SameBitsForAnyThreadCount) {
  static const dem::Simulation sim = [] {
    dem::Simulation s = make_run(2, 4400);
    s.threads = 1;
    return s;
  }();
  ASSERT_EQ(dem::row_block_count(sim.grains.size(), 1024), 4u);
  const auto blocked = [&](int threads, dem::Grains& g, dem::PairList& pl, dem::ForceTally& t,
                           dem::ForceScratch& sc) {
    g = sim.grains;
    pl = sim.pairs;
    std::fill(g.fx.begin(), g.fx.end(), 1e9); // stale values: overwrite must clear them
    std::fill(g.fy.begin(), g.fy.end(), -1e9);
    std::fill(g.tq.begin(), g.tq.end(), 1e9);
    sc.threads = threads;
    sc.overwrite = true;
    sc.min_block_grains = 1024;
    dem::pair_forces(g, pl, sim.law, sim.cell, sim.dt, t, true, &sc);
  };
  dem::Grains a, b;
  dem::PairList pa, pb;
  dem::ForceTally ta, tb;
  dem::ForceScratch one, team;
  blocked(1, a, pa, ta, one);
  blocked(GetParam(), b, pb, tb, team);
  std::size_t crossing = 0; // partners written through a window
  for (std::size_t w : team.blocks.window)
    crossing += w;
  EXPECT_GT(crossing, 0u);
  EXPECT_EQ(a.fx, b.fx);
  EXPECT_EQ(a.fy, b.fy);
  EXPECT_EQ(a.tq, b.tq);
  EXPECT_EQ(pa.ut, pb.ut);
  EXPECT_EQ(ta.elastic, tb.elastic);
  EXPECT_EQ(ta.contacts, tb.contacts);
  EXPECT_EQ(ta.fabric_stress, tb.fabric_stress);

  // One plain pass (no blocks) agrees to round-off.
  dem::Grains c = sim.grains;
  dem::PairList pc = sim.pairs;
  dem::ForceTally tc;
  std::fill(c.fx.begin(), c.fx.end(), 0.0);
  std::fill(c.fy.begin(), c.fy.end(), 0.0);
  std::fill(c.tq.begin(), c.tq.end(), 0.0);
  dem::pair_forces(c, pc, sim.law, sim.cell, sim.dt, tc, true);
  ASSERT_GT(tc.contacts, 4000);
  double scale = 0, diff = 0, tscale = 0, tdiff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    scale = std::max(scale, std::hypot(c.fx[i], c.fy[i]));
    diff = std::max(diff, std::hypot(c.fx[i] - b.fx[i], c.fy[i] - b.fy[i]));
    tscale = std::max(tscale, std::fabs(c.tq[i]));
    tdiff = std::max(tdiff, std::fabs(c.tq[i] - b.tq[i]));
  }
  EXPECT_LT(diff, 1e-12 * scale);
  EXPECT_LT(tdiff, 1e-12 * tscale);
  EXPECT_NEAR(tc.elastic, tb.elastic, 1e-12 * tc.elastic);

  // The other threaded scans of a step give the same answer for any count.
  const double dt1 = dem::gershgorin_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
  EXPECT_EQ(
      dem::gershgorin_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell, GetParam()),
      dt1);
  dem::Grains moved = sim.grains;
  moved.x = sim.pairs.x_ref; // as at the build
  moved.y = sim.pairs.y_ref;
  for (int shift : {0, 1}) { // then one grain moved by the whole skin
    moved.x[moved.size() / 2] = sim.pairs.x_ref[moved.size() / 2] + shift * sim.pairs.skin;
    const bool serial = dem::needs_rebuild(moved, sim.walls, sim.cell, sim.pairs, 1);
    EXPECT_EQ(dem::needs_rebuild(moved, sim.walls, sim.cell, sim.pairs, GetParam()), serial);
    if (shift == 1) EXPECT_TRUE(serial);
  }
}
INSTANTIATE_TEST_SUITE_P(Threads, ThreadedForces, ::testing::Values(2, 3, 4, 7));

// A whole run, walls, servo, gravity and rebuilds included, follows the same trajectory on
// one and on three threads (5,200 grains: two row blocks): the thread count is not part of
// the experiment.
TEST(Threads, TrajectoryIndependentOfThreadCount) {
  dem::Simulation a = make_run(1, 5200), b = a;
  ASSERT_EQ(dem::row_block_count(a.grains.size()), 2u);
  b.threads = 3;
  for (int s = 0; s < 600; ++s) {
    a.advance();
    b.advance();
  }
  EXPECT_GT(a.pairs.builds, 1);
  EXPECT_EQ(a.grains.x, b.grains.x);
  EXPECT_EQ(a.grains.vy, b.grains.vy);
  EXPECT_EQ(a.grains.w, b.grains.w);
  EXPECT_EQ(a.dt, b.dt);
  EXPECT_EQ(a.energy.kinetic, b.energy.kinetic);
  EXPECT_EQ(a.energy.plastic, b.energy.plastic);
}

TEST(Snapshot, WritesGrainsContactsWallsAndIndex) {
  const std::string dir = ::testing::TempDir() + "/mesogran_snap";
  std::filesystem::remove_all(dir);
  dem::Simulation sim = make_run();
  for (int s = 0; s < 2000; ++s)
    sim.advance();
  io::SnapshotSeries series(dir);
  const std::string file = series.write(sim);
  io::H5File f(file, io::H5File::Mode::kRead);
  EXPECT_EQ(f.read_doubles("/grains/radius").size(), sim.grains.size());
  const auto fn = f.read_doubles("/contacts/normal_force");
  const auto table = io::contact_table(sim);
  EXPECT_EQ(fn.size(), table.fn.size());
  EXPECT_GT(fn.size(), 100u);
  for (double v : fn)
    EXPECT_GT(v, 0.0);
  EXPECT_EQ(f.read_doubles("/walls/stress").size(), 4u);
  ASSERT_TRUE(std::filesystem::exists(dir + "/snapshots.xdmf"));
  EXPECT_EQ(f.read_ints("/contacts/connectivity").size(), 2 * fn.size());

  // Every DataItem of the XDMF index names a dataset of the announced size (ParaView builds
  // cells only from explicit connectivity, so topology items are checked too).
  std::ifstream in(dir + "/snapshots.xdmf");
  const std::string xdmf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::regex item(
      "<DataItem Dimensions=\"([0-9]+)(?: ([0-9]+))?\"[^>]*>([^:<]+):([^<]+)</DataItem>");
  int checked = 0;
  for (auto it = std::sregex_iterator(xdmf.begin(), xdmf.end(), item); it != std::sregex_iterator();
       ++it) {
    const auto& m = *it;
    const std::size_t rows = std::stoul(m[1]), cols = m[2].matched ? std::stoul(m[2]) : 1;
    io::H5File h(dir + "/" + m[3].str(), io::H5File::Mode::kRead);
    const std::string path = m[4];
    const bool ints = path.find("connectivity") != std::string::npos || path == "/grains/id";
    const std::size_t n = ints ? h.read_ints(path).size() : h.read_doubles(path).size();
    EXPECT_EQ(n, rows * cols) << path;
    ++checked;
  }
  EXPECT_GT(checked, 10);
}
