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

// Threads engage from 2048 grains and 1024 list entries: threaded runs use a larger sample.
// The sample is grown to contact first; a small skin makes the continuation rebuild often.
static dem::Simulation make_run(int threads = 1) {
  dem::Simulation sim;
  sim.threads = threads;
  dem::CloudSpec spec;
  spec.count = threads > 1 ? 2200 : 250;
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

// Threads only change the order of summation: forces agree to round-off, for any count (3 and
// 7 put thread boundaries where a lower thread's window reaches past the next thread's grains'
// start), and overwrite clears whatever the arrays held.
class ThreadedForces : public ::testing::TestWithParam<int> {};
TEST_P(ThreadedForces, MatchSerialToRoundOff) {
  dem::Simulation sim = make_run(2);
  sim.threads = 1;
  dem::Grains a = sim.grains, b = sim.grains;
  dem::PairList pa = sim.pairs, pb = sim.pairs;
  dem::ForceTally ta, tb;
  std::fill(a.fx.begin(), a.fx.end(), 0.0);
  std::fill(a.fy.begin(), a.fy.end(), 0.0);
  std::fill(a.tq.begin(), a.tq.end(), 0.0);
  std::fill(b.fx.begin(), b.fx.end(), 1e9); // stale values: overwrite must clear them
  std::fill(b.fy.begin(), b.fy.end(), -1e9);
  std::fill(b.tq.begin(), b.tq.end(), 1e9);
  dem::ForceScratch team;
  team.threads = GetParam();
  team.overwrite = true;
  dem::pair_forces(a, pa, sim.law, sim.cell, sim.dt, ta, true);
  dem::pair_forces(b, pb, sim.law, sim.cell, sim.dt, tb, true, &team);
  ASSERT_GT(ta.contacts, 2000);
  ASSERT_GE(pa.size(), 1024u); // large enough for the threaded path
  std::size_t crossing = 0;    // partners written through a window
  for (std::size_t t = 0; t + 1 < team.windows.size(); ++t)
    crossing += team.windows[t].size();
  EXPECT_GT(crossing, 0u);
  EXPECT_EQ(ta.contacts, tb.contacts);
  double scale = 0, diff = 0, tscale = 0, tdiff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    scale = std::max(scale, std::hypot(a.fx[i], a.fy[i]));
    diff = std::max(diff, std::hypot(a.fx[i] - b.fx[i], a.fy[i] - b.fy[i]));
    tscale = std::max(tscale, std::fabs(a.tq[i]));
    tdiff = std::max(tdiff, std::fabs(a.tq[i] - b.tq[i]));
  }
  EXPECT_LT(diff, 1e-12 * scale);
  EXPECT_LT(tdiff, 1e-12 * tscale);
  EXPECT_EQ(pa.ut, pb.ut);
  EXPECT_NEAR(ta.elastic, tb.elastic, 1e-12 * ta.elastic);
  // The other threaded scans of a step give the serial answer.
  const double dt1 = dem::gershgorin_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
  const double dtT =
      dem::gershgorin_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell, GetParam());
  EXPECT_NEAR(dtT, dt1, 1e-12 * dt1);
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
