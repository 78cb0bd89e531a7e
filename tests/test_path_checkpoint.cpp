// Checkpoints of a followed path (fem/path_checkpoint.hpp, RunCheckpoints of
// fem/slope_localisation.hpp): a slope run stopped half-way and resumed from its checkpoint in
// a fresh solid follows, bit for bit, the path of the run that was never stopped, in both
// solids, also from within the imbalance ramp of an REV slope; a checkpoint whose pieces failed to
// write leaves the previous one the newest; a checkpoint of another setup is refused, naming what
// differs.
#include <gtest/gtest.h>

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "base/error.hpp"
#include "fem/localisation.hpp"
#include "fem/path_checkpoint.hpp"
#include "fem/slope_localisation.hpp"

using namespace mesogran;
using namespace mesogran::fem;

namespace {

// A fresh folder for one test, the same name on every rank.
std::string folder(const std::string& name) {
  const std::string dir = (std::filesystem::temp_directory_path() / ("mesogran_" + name)).string();
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  MPI_Barrier(MPI_COMM_WORLD);
  return dir;
}

// The slower softening of the regularised study and its shorter arc length: more steps past the
// peak than the default's.
SlopeLocalisation setup(double modulus) {
  SlopeLocalisation s;
  s.material.softening = 5e5;
  s.length = 5e-4;
  s.modulus = modulus;
  return s;
}

// Serially the resumed path is the same bit for bit. On several ranks two uninterrupted runs
// already differ by rounding (the order of MUMPS's and PETSc's parallel sums varies: 1e-15 of
// the load), so the paths must agree to 1e-10 there.
void expect_same_path(const SlopeLocalisationRun& a, const SlopeLocalisationRun& b) {
  const double tol = dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) > 1 ? 1e-10 : 0.0;
  const auto same = [tol](double x, double y, const char* what, std::size_t k) {
    EXPECT_LE(std::abs(x - y), tol * std::abs(x)) << what << " " << k << ": " << x << " vs " << y;
  };
  ASSERT_EQ(a.load.size(), b.load.size());
  for (std::size_t k = 0; k < a.load.size(); ++k) {
    same(a.load[k], b.load[k], "load, step", k);
    same(a.crest[k], b.crest[k], "crest, step", k);
  }
  same(a.peak_load, b.peak_load, "peak", 0);
  same(a.load_at_twice_peak, b.load_at_twice_peak, "load at twice the peak displacement", 0);
  same(a.band.width, b.band.width, "band width", 0);
  EXPECT_EQ(a.fall_step, b.fall_step);
  same(a.band_at_fall.width, b.band_at_fall.width, "band width at the fall", 0);
  ASSERT_EQ(a.field.size(), b.field.size());
  for (std::size_t k = 0; k < a.field.size(); ++k)
    EXPECT_NEAR(a.field[k], b.field[k], tol * std::max(1.0, std::abs(a.field[k]))) << "field " << k;
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.failed_steps, b.failed_steps);
}

// ramp_steps > 0: the path of an REV slope (its held imbalance, here the weight, taken off in
// steps first), stopped at step stop (0: half-way) with a checkpoint every 3 steps before.
void resume_follows_the_path(double modulus, const std::string& name, unsigned ramp_steps = 0,
                             unsigned stop = 0) {
  SlopeLocalisation s = setup(modulus);
  s.ramp_steps = ramp_steps, s.first_step = 2;
  const SlopeLocalisationRun whole = run_slope_localisation(s, 4);
  ASSERT_TRUE(whole.stopped.empty()) << whole.stopped;
  ASSERT_GT(whole.load.size(), 12u);
  // Stopped once it has about half its steps: a checkpoint every 3 steps before that, and one
  // on the stop (between two of them).
  RunCheckpoints ck;
  ck.dir = folder(name);
  ck.every = 3;
  unsigned calls = 0;
  const unsigned stop_at = stop > 0 ? stop : static_cast<unsigned>(whole.load.size() / 2) + 1;
  ck.stop = [&calls, stop_at] { return ++calls == stop_at; };
  const SlopeLocalisationRun first = run_slope_localisation(s, 4, ck);
  ASSERT_TRUE(first.interrupted);
  EXPECT_EQ(first.load.size(), stop_at);
  EXPECT_GE(first.checkpoints, 2u);
  EXPECT_TRUE(PathCheckpointFolder::exists(ck.dir));
  ck.resume = true;
  ck.stop = {};
  const SlopeLocalisationRun rest = run_slope_localisation(s, 4, ck);
  EXPECT_FALSE(rest.interrupted);
  EXPECT_EQ(rest.resumed_at, static_cast<long>(stop_at));
  expect_same_path(whole, rest);
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    std::printf("D = %g N: %zu steps, stopped at %u and resumed, peak %.6f g\n", modulus,
                whole.load.size(), stop_at, rest.peak_load);
}

} // namespace

TEST(PathCheckpoint, ResumedClassicalSlopeFollowsTheUninterruptedPath) {
  resume_follows_the_path(0, "classical_resume");
}

TEST(PathCheckpoint, ResumedSecondGradientSlopeFollowsTheUninterruptedPath) {
  resume_follows_the_path(1000, "second_gradient_resume");
}

// Stopped within the ramp (its held imbalance and the share taken off in the checkpoint) and,
// once the ramp is over, before the load-controlled step.
TEST(PathCheckpoint, SlopeResumedWithinItsImbalanceRampFollowsTheUninterruptedPath) {
  resume_follows_the_path(1000, "second_gradient_ramp_resume", 4, 3);
  resume_follows_the_path(0, "classical_ramp_resume", 4, 4);
}

// The biaxial test: stopped half-way along its path (after the switch to path control) and
// resumed, it gives the uninterrupted run's curve and W2 record.
void biaxial_resume_follows_the_path(double modulus, bool arc_length, const std::string& name) {
  BiaxialLocalisation s;
  s.modulus = modulus;
  s.arc_length = arc_length;
  s.dissipation_control = !arc_length;
  s.steps = 40;
  s.axial_strain = 0.02;
  s.w2_window = 3 * s.axial_strain / s.steps; // windows of several steps: one is cut by the stop
  const LocalisationRun whole = run_biaxial_localisation(s, 4);
  ASSERT_GT(whole.first_controlled_step, 0);
  ASSERT_GT(whole.strain.size(), static_cast<std::size_t>(whole.first_controlled_step) + 4);
  RunCheckpoints ck;
  ck.dir = folder(name);
  ck.every = 3;
  unsigned calls = 0;
  const unsigned stop_at = static_cast<unsigned>(whole.first_controlled_step) + 2;
  ck.stop = [&calls, stop_at] { return ++calls == stop_at; };
  const LocalisationRun first = run_biaxial_localisation(s, 4, nullptr, ck);
  ASSERT_TRUE(first.interrupted);
  ck.resume = true;
  ck.stop = {};
  const LocalisationRun rest = run_biaxial_localisation(s, 4, nullptr, ck);
  EXPECT_EQ(rest.resumed_at, static_cast<long>(stop_at));
  EXPECT_EQ(whole.stopped, rest.stopped);
  const double tol = dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) > 1 ? 1e-10 : 0.0;
  ASSERT_EQ(whole.strain.size(), rest.strain.size());
  for (std::size_t k = 0; k < whole.strain.size(); ++k) {
    EXPECT_LE(std::abs(whole.strain[k] - rest.strain[k]), tol * std::abs(whole.strain[k])) << k;
    EXPECT_LE(std::abs(whole.stress[k] - rest.stress[k]), tol * std::abs(whole.stress[k])) << k;
    EXPECT_NEAR(whole.w2_min_normalised[k], rest.w2_min_normalised[k], tol) << k;
  }
  EXPECT_EQ(whole.first_controlled_step, rest.first_controlled_step);
  EXPECT_EQ(whole.first_w2_step, rest.first_w2_step);
  // The W2 windows, one of them open across the stop, read as in the uninterrupted run.
  ASSERT_EQ(whole.window_step, rest.window_step);
  const auto& ws = whole.window_step;
  EXPECT_EQ(std::count(ws.begin(), ws.end(), rest.resumed_at - 1), 0)
      << "the stop fell at a window's end: the test does not cut a window";
  for (std::size_t k = 0; k < ws.size(); ++k) {
    EXPECT_NEAR(whole.window_min_normalised[k], rest.window_min_normalised[k], tol) << k;
    EXPECT_NEAR(whole.window_negative_fraction[k], rest.window_negative_fraction[k], tol) << k;
  }
  EXPECT_EQ(whole.first_window_w2, rest.first_window_w2);
  EXPECT_NEAR(whole.band_width, rest.band_width, tol * whole.band_width);
  EXPECT_EQ(whole.iterations, rest.iterations);
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    std::printf("biaxial, D = %g N, %s: %zu steps (path control from %ld), stopped at %u and "
                "resumed, peak %.1f Pa\n",
                modulus, arc_length ? "arc length" : "dissipation", whole.strain.size(),
                whole.first_controlled_step, stop_at, rest.peak_stress);
}

TEST(PathCheckpoint, ResumedBiaxialRunsFollowTheUninterruptedPath) {
  biaxial_resume_follows_the_path(0, false, "biaxial_dissipation");
  biaxial_resume_follows_the_path(100, true, "biaxial_arc_length");
}

TEST(PathCheckpoint, AFailedWriteLeavesThePreviousCheckpointTheNewest) {
  const std::string dir = folder("failed_write");
  PathCheckpointFolder f(dir, MPI_COMM_WORLD);
  const auto piece = [&f](const std::string& prefix, const std::string& text) {
    std::FILE* out = std::fopen(f.this_rank(prefix, "piece").c_str(), "w");
    ASSERT_NE(out, nullptr);
    std::fputs(text.c_str(), out);
    std::fclose(out);
  };
  f.write(3, "setup A", [&](const std::string& prefix) { piece(prefix, "three"); });
  EXPECT_THROW(f.write(6, "setup A",
                       [&](const std::string& prefix) {
                         piece(prefix, "six, half");
                         throw IoError("disk full", prefix);
                       }),
               IoError);
  long steps = 0;
  const std::string prefix = PathCheckpointFolder(dir, MPI_COMM_WORLD).newest("setup A", steps);
  EXPECT_EQ(steps, 3);
  std::FILE* in = std::fopen(f.this_rank(prefix, "piece").c_str(), "r");
  ASSERT_NE(in, nullptr);
  char text[16] = {};
  EXPECT_NE(std::fgets(text, sizeof text, in), nullptr);
  std::fclose(in);
  EXPECT_STREQ(text, "three");
  // The next checkpoint goes to the other slot again, and is then the newest.
  f.write(9, "setup A", [&](const std::string& prefix) { piece(prefix, "nine"); });
  EXPECT_NE(PathCheckpointFolder(dir, MPI_COMM_WORLD).newest("setup A", steps), prefix);
  EXPECT_EQ(steps, 9);
}

TEST(PathCheckpoint, ACheckpointOfAnotherSetupIsRefused) {
  SlopeLocalisation s = setup(0);
  s.max_steps = 4; // a few steps are enough for a checkpoint
  RunCheckpoints ck;
  ck.dir = folder("other_setup");
  ck.every = 2;
  run_slope_localisation(s, 4, ck);
  ASSERT_TRUE(PathCheckpointFolder::exists(ck.dir));
  s.length *= 2;
  ck.resume = true;
  try {
    run_slope_localisation(s, 4, ck);
    FAIL() << "a checkpoint of another arc length was resumed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("arc=0.0005"), std::string::npos) << e.what();
    EXPECT_EQ(e.key(), "--resume");
  }
}

// A piece only one rank reads (its own path fields) damaged: every rank refuses the resume with
// that rank's InputError, none is left waiting in a collective call (the job aborted, the
// study's folder kept saying 'running').
TEST(PathCheckpoint, APieceDamagedOnOneRankFailsEveryRank) {
  SlopeLocalisation s = setup(0);
  s.max_steps = 4;
  RunCheckpoints ck;
  ck.dir = folder("damaged_piece");
  ck.every = 2;
  run_slope_localisation(s, 4, ck);
  ASSERT_TRUE(PathCheckpointFolder::exists(ck.dir));
  const int ranks = static_cast<int>(dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD));
  const int last = ranks - 1;
  // Truncate every rank-`last` path piece (both slots): what that rank alone reads.
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    for (const auto& e : std::filesystem::directory_iterator(ck.dir)) {
      const std::string name = e.path().filename().string();
      if (name.find("path_" + std::to_string(last) + ".bin") != std::string::npos)
        std::filesystem::resize_file(e.path(), 3);
    }
  MPI_Barrier(MPI_COMM_WORLD);
  ck.resume = true;
  try {
    run_slope_localisation(s, 4, ck);
    FAIL() << "a damaged checkpoint was resumed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checkpoint cannot be read"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.key(), "--resume");
    EXPECT_NE(e.file().find("path_" + std::to_string(last)), std::string::npos) << e.file();
    if (ranks > 1 && dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0) {
      EXPECT_NE(std::string(e.what()).find("(on rank " + std::to_string(last) + ")"),
                std::string::npos)
          << e.what();
    }
  }
}

int main(int argc, char** argv) {
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
