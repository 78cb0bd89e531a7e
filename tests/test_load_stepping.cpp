// The load-step controller shared by `mesogran slope` and `mesogran multiscale`: the levels it
// asks for, its cuts, its growth, the ramp, the peak and the end of a displacement-controlled
// run, and a resume that continues exactly where an uninterrupted run goes.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "base/error.hpp"
#include "fem/collapse.hpp"
#include "fem/load_stepping.hpp"

using mesogran::fem::LoadStepper;
using mesogran::fem::LoadStepSettings;
using mesogran::fem::LoadStepState;

namespace {

LoadStepSettings load_control() {
  LoadStepSettings s;
  s.start = 1;
  s.end = 2;
  s.step = 0.1;
  s.min_step = 0.01;
  s.max_step = 0.4;
  s.growth = 2;
  s.easy_iterations = 3;
  return s;
}

// The same steps, then path following (displacement or arc-length control) after the first,
// the run ending once the load fell peak_drop below its peak.
LoadStepSettings path_control(double peak_drop) {
  LoadStepSettings s = load_control();
  s.end = 100;
  s.displacement_control = true;
  s.displacement_step = 1e-3;
  s.min_displacement_step = 1e-4;
  s.max_displacement = 1;
  s.peak_drop = peak_drop;
  return s;
}

} // namespace

TEST(LoadStepping, EasyStepsGrowUpToMaxStepAndStopAtTheEnd) {
  LoadStepper st(load_control());
  std::vector<double> levels;
  while (true) {
    levels.push_back(st.level());
    if (!st.converged(st.level(), 2, 0, 0)) break;
  }
  // 1, then steps 0.2, 0.4, 0.4 (capped), and the last clipped to the end.
  const std::vector<double> expected{1.0, 1.2, 1.6, 2.0};
  ASSERT_EQ(levels.size(), expected.size());
  for (std::size_t i = 0; i < levels.size(); ++i)
    EXPECT_NEAR(levels[i], expected[i], 1e-12) << i;
  EXPECT_FALSE(st.limit_reached());
  EXPECT_EQ(st.why(), "end of the loading");
}

TEST(LoadStepping, HardOrBacktrackedStepsDoNotGrow) {
  LoadStepper st(load_control());
  st.converged(st.level(), 9, 0, 0); // hard
  EXPECT_NEAR(st.level(), 1.1, 1e-12);
  st.converged(st.level(), 2, 1, 0); // easy, but with a line search
  EXPECT_NEAR(st.level(), 1.2, 1e-12);
}

TEST(LoadStepping, FailuresHalveTheStepFromTheLastConvergedLevelUntilTheLimit) {
  LoadStepper st(load_control());
  st.converged(st.level(), 9, 0, 0); // 1.0 converged, next 1.1
  EXPECT_TRUE(st.failed("no convergence"));
  EXPECT_NEAR(st.level(), 1.05, 1e-12);
  EXPECT_TRUE(st.failed("no convergence"));
  EXPECT_NEAR(st.level(), 1.025, 1e-12);
  EXPECT_TRUE(st.failed("no convergence"));  // step 0.0125
  EXPECT_FALSE(st.failed("no convergence")); // 0.00625 < min_step
  EXPECT_TRUE(st.limit_reached());
  EXPECT_EQ(st.why(), "Newton failed at the smallest step: no convergence");
  EXPECT_EQ(st.state().cuts, 4);
  EXPECT_NEAR(st.converged_level(), 1.0, 1e-12);
}

// A run stopped at the limit resumes (with other Solver settings) from its last converged
// level with the scene's step; one stopped between cuts keeps its halved step.
TEST(LoadStepping, AResumeAfterTheLimitStartsAgainWithTheScenesStep) {
  LoadStepper st(load_control());
  st.converged(st.level(), 9, 0, 0); // 1.0 converged
  while (st.failed("no convergence")) {
  }
  ASSERT_TRUE(st.limit_reached());
  LoadStepper again(load_control());
  again.resume(st.state());
  EXPECT_FALSE(again.limit_reached());
  EXPECT_NEAR(again.level(), 1.1, 1e-12);
  EXPECT_EQ(again.state().cuts_here, 0);
  EXPECT_EQ(again.state().cuts, 4);
  LoadStepper cut(load_control());
  cut.converged(cut.level(), 9, 0, 0);
  EXPECT_TRUE(cut.failed("no convergence")); // step 0.05, level 1.05
  LoadStepper later(load_control());
  later.resume(cut.state());
  EXPECT_NEAR(later.level(), 1.05, 1e-12);
  EXPECT_EQ(later.state().cuts_here, 1);
}

TEST(LoadStepping, AFailedFirstLevelComesCloserToRest) {
  LoadStepper st(load_control());
  EXPECT_TRUE(st.failed("x"));
  EXPECT_NEAR(st.level(), 0.5, 1e-12);
  EXPECT_TRUE(st.failed("x"));
  EXPECT_NEAR(st.level(), 0.25, 1e-12);
  st.converged(st.level(), 2, 0, 0);
  EXPECT_EQ(st.last_cuts(), 2);
  EXPECT_EQ(st.state().cuts_here, 0);
  EXPECT_NEAR(st.level(), 0.25 + 0.05, 1e-12); // the halved step, grown by 2 after an easy one
}

TEST(LoadStepping, TheRampBringsTheBodyLoadOnAtTheFirstLevel) {
  LoadStepSettings s = load_control();
  s.ramp_steps = 4;
  LoadStepper st(s);
  std::vector<double> ramps;
  for (int i = 0; i < 4; ++i) {
    ramps.push_back(st.ramp());
    EXPECT_NEAR(st.level(), 1.0, 1e-12);
    st.converged(st.level(), 2, 0, 0);
  }
  EXPECT_EQ(ramps, (std::vector<double>{0.25, 0.5, 0.75, 1.0}));
  EXPECT_FALSE(st.ramping());
  EXPECT_NEAR(st.level(), 1.2, 1e-12);
  // A failure during the ramp ends the run at once.
  LoadStepper again(s);
  EXPECT_FALSE(again.failed("too heavy"));
  EXPECT_TRUE(again.limit_reached());
}

TEST(LoadStepping, DisplacementControlFollowsThePeakAndStopsAfterTheDrop) {
  const LoadStepSettings s = path_control(0.1);
  LoadStepper st(s);
  EXPECT_FALSE(st.by_displacement()); // the first step is at Start, under load control
  EXPECT_TRUE(st.converged(st.level(), 2, 0, 0.0));
  EXPECT_TRUE(st.by_displacement());
  const std::vector<double> found{1.5, 2.0, 1.9, 1.85, 1.79};
  std::size_t k = 0;
  double moved = 0;
  bool more = true;
  for (; more && k < found.size(); ++k)
    more = st.converged(found[k], 9, 0, moved += 1e-3);
  EXPECT_FALSE(more);
  EXPECT_EQ(k, found.size()); // 1.79 < 0.9 x 2.0
  EXPECT_NEAR(st.state().peak, 2.0, 1e-12);
  EXPECT_NEAR(st.state().peak_displacement, 2e-3, 1e-15);
  EXPECT_EQ(st.why(), "the load fell Peak drop below its peak");
  // A failed displacement step halves the displacement, not the load step.
  LoadStepper cut(s);
  cut.converged(cut.level(), 2, 0, 0.0);
  EXPECT_TRUE(cut.failed("x"));
  EXPECT_NEAR(cut.displacement_step(), 5e-4, 1e-15);
  EXPECT_NEAR(cut.state().step, 0.1, 1e-15);
}

// Arc length past a peak (issue 19 item 4): the run goes on below the peak until the control
// point has moved Past peak times its displacement there; each step knows the level's last
// increment (the predictor of the next arc-length step), a checkpoint keeps it.
TEST(LoadStepping, PastPeakStopsAtAMultipleOfThePeakDisplacement) {
  LoadStepSettings s = path_control(0.9);
  s.past_peak = 2;
  LoadStepper st(s);
  EXPECT_TRUE(st.converged(st.level(), 2, 0, 1e-3));
  EXPECT_NEAR(st.last_increment(), s.start, 1e-15); // from rest
  // The peak at 2e-3 m; the run must not stop at 2e-3 x 2 while the load is still rising.
  const std::vector<double> found{1.5, 2.0, 1.9, 1.8, 1.85};
  const std::vector<double> moved{1.5e-3, 2e-3, 3e-3, 3.5e-3, 4e-3};
  std::vector<bool> more;
  for (std::size_t k = 0; k < found.size(); ++k)
    more.push_back(st.converged(found[k], 3, 0, moved[k]));
  EXPECT_EQ(more, (std::vector<bool>{true, true, true, true, false}));
  EXPECT_FALSE(st.moving_back_past_peak()); // the crest moved on at every step
  EXPECT_NEAR(st.state().peak_displacement, 2e-3, 1e-15);
  EXPECT_NEAR(st.last_increment(), 1.85 - 1.8, 1e-12);
  EXPECT_EQ(st.why(),
            "past the peak, the control point moved Past peak times its displacement there");
  // Through the checkpoint's field list, by name.
  std::map<std::string, double> fields;
  LoadStepState::each(st.state(), [&](const char* n, const auto& v) { fields[n] = double(v); });
  LoadStepState saved;
  LoadStepState::each(saved, [&](const char* n, auto& v) {
    v = static_cast<std::remove_reference_t<decltype(v)>>(fields.at(n));
  });
  LoadStepper resumed(s);
  resumed.resume(saved);
  EXPECT_NEAR(resumed.last_increment(), st.last_increment(), 1e-15);
  s.past_peak = -1;
  EXPECT_THROW(LoadStepper{s}, mesogran::InputError);
}

// Past the peak, a step that brings the control point back from its largest displacement is
// flagged (a multiscale slope stops there when no point has W2 <= 0: elastic unloading); one
// that moves it back before the peak, or moves it on, is not.
TEST(LoadStepping, AStepBackPastThePeakIsFlagged) {
  LoadStepper st(path_control(0.9));
  const std::vector<double> level{1.0, 1.5, 1.4, 1.6, 2.0, 1.9, 1.8, 1.7};
  const std::vector<double> moved{1.0, 2.0, 1.9, 2.5, 3.0, 3.2, 3.1, 3.3};
  std::vector<bool> back;
  for (std::size_t k = 0; k < level.size(); ++k) {
    st.converged(k == 0 ? st.level() : level[k], 3, 0, moved[k]);
    back.push_back(st.moving_back_past_peak());
  }
  // Step 2 moves back below a running peak (1.4 < 1.5): flagged too; step 6 past the peak 2.0.
  EXPECT_EQ(back, (std::vector<bool>{false, false, true, false, false, false, true, false}));
}

// Past peak control = displacement: an arc-length run hands the following steps to the control
// point once the load fell 0.1 % below its peak (not for a smaller dip, REV noise), says from
// which step, keeps that through a checkpoint, and takes the path back if the load climbs over
// the old peak again.
TEST(LoadStepping, PastTheLimitPointTheControlPointTakesOver) {
  LoadStepSettings s = path_control(0.9);
  s.control_point_past_limit = true;
  LoadStepper st(s);
  st.converged(st.level(), 2, 0, 1e-3);
  const std::vector<double> level{1.5, 2.0, 1.9995, 1.9, 1.8, 2.1, 2.0};
  const std::vector<double> moved{1.5e-3, 2e-3, 2.5e-3, 3e-3, 4e-3, 5e-3, 6e-3};
  std::vector<bool> pointed;
  for (std::size_t k = 0; k < level.size(); ++k) {
    st.converged(level[k], 3, 0, moved[k]);
    pointed.push_back(st.by_control_point());
  }
  // 1.9995 is 0.025 % below the peak 2.0: still arc length; from 1.9 (step 5) the control
  // point; 2.1 is a new peak: arc length again, until the load falls from it.
  EXPECT_EQ(pointed, (std::vector<bool>{false, false, false, true, true, false, true}));
  EXPECT_EQ(st.state().control_point_from, 6); // the first step solved under it
  LoadStepper resumed(s);
  resumed.resume(st.state());
  EXPECT_TRUE(resumed.by_control_point());
  EXPECT_EQ(resumed.state().control_point_from, 6);
  s.control_point_past_limit = false;
  LoadStepper plain(s);
  plain.resume(st.state());
  EXPECT_FALSE(plain.by_control_point());
}

TEST(LoadStepping, AResumedStepperAsksForTheLevelsOfTheUninterruptedOne) {
  const LoadStepSettings s = load_control();
  LoadStepper full(s), first(s);
  std::vector<double> a, b;
  const std::vector<unsigned> iterations{2, 9, 2, 2, 5, 2, 2, 2, 2, 2};
  for (std::size_t i = 0; i < iterations.size(); ++i) {
    a.push_back(full.level());
    if (!full.converged(full.level(), iterations[i], 0, 0)) break;
  }
  for (std::size_t i = 0; i < 2; ++i) {
    b.push_back(first.level());
    first.converged(first.level(), iterations[i], 0, 0);
  }
  LoadStepper resumed(s);
  resumed.resume(first.state());
  for (std::size_t i = 2; i < iterations.size(); ++i) {
    b.push_back(resumed.level());
    if (!resumed.converged(resumed.level(), iterations[i], 0, 0)) break;
  }
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_DOUBLE_EQ(a[i], b[i]) << i;
}

// A run stopped (SIGINT) right after a failed solve: the resumed one retries the same halved
// level and counts that cut in the step it converges, as the uninterrupted run does (the cut
// used to be forgotten, so cli.resume_slope failed when the signal landed on a cut).
TEST(LoadStepping, AResumeAfterACutKeepsTheCut) {
  const LoadStepSettings s = load_control();
  LoadStepper full(s), first(s);
  for (LoadStepper* st : {&full, &first}) {
    st->converged(st->level(), 9, 0, 0);       // 1.0, next 1.1
    EXPECT_TRUE(st->failed("no convergence")); // next 1.05
  }
  LoadStepper resumed(s);
  resumed.resume(first.state());
  EXPECT_DOUBLE_EQ(resumed.level(), full.level());
  full.converged(full.level(), 2, 0, 0);
  resumed.converged(resumed.level(), 2, 0, 0);
  EXPECT_EQ(full.last_cuts(), 1);
  EXPECT_EQ(resumed.last_cuts(), full.last_cuts());
  EXPECT_EQ(resumed.state().cuts, full.state().cuts);
  EXPECT_DOUBLE_EQ(resumed.level(), full.level());
}

// Cut before any level converged: the first level comes closer to rest the same way.
TEST(LoadStepping, AResumeAfterAFailedFirstLevelKeepsItsCuts) {
  const LoadStepSettings s = load_control();
  LoadStepper full(s), first(s);
  for (LoadStepper* st : {&full, &first}) {
    EXPECT_TRUE(st->failed("no convergence"));
    EXPECT_TRUE(st->failed("no convergence"));
  }
  LoadStepper resumed(s);
  resumed.resume(first.state());
  EXPECT_TRUE(full.failed("no convergence"));
  EXPECT_TRUE(resumed.failed("no convergence"));
  EXPECT_DOUBLE_EQ(resumed.level(), full.level());
}

TEST(LoadStepping, InconsistentSettingsAreRefused) {
  LoadStepSettings s = load_control();
  s.end = s.start;
  EXPECT_THROW(LoadStepper{s}, mesogran::InputError);
  s = load_control();
  s.min_step = 1;
  EXPECT_THROW(LoadStepper{s}, mesogran::InputError);
  s = load_control();
  s.max_step = 0.05;
  EXPECT_THROW(LoadStepper{s}, mesogran::InputError);
}

// Strength reduction's collapse test on the displacement histories of docs/fem.md: Griffiths
// & Lane's slope (associated flow, 16 cells per height) ends on a mechanism, non-associated
// Mohr-Coulomb's Newton stall at F = 1.006 does not.
TEST(CollapseDetector, TellsAMechanismFromANewtonStall) {
  using mesogran::fem::CollapseDetector;
  CollapseDetector collapse, stall;
  EXPECT_TRUE(std::isnan(collapse.rate()));
  EXPECT_FALSE(collapse.mechanism());
  const double fa[] = {0.8, 0.9, 1.05, 1.25, 1.35, 1.375, 1.3875, 1.39375, 1.396875};
  const double ua[] = {7.0106e-3, 7.1503e-3, 7.4321e-3, 8.0622e-3, 8.9176e-3,
                       9.5647e-3, 1.1907e-2, 2.3702e-2, 1.1064e-1};
  for (int i = 0; i < 9; ++i) {
    collapse.add(fa[i], ua[i]);
    if (i == 4) {
      EXPECT_FALSE(collapse.mechanism()) << "F = 1.35 is 3.4 % short of collapse";
    }
  }
  EXPECT_TRUE(collapse.mechanism());
  EXPECT_NEAR(collapse.rate(), 1.396875 * (1.1064e-1 - 2.3702e-2) / (0.003125 * 7.0106e-3),
              1e-9 * collapse.rate());
  // The first step over the threshold: F = 1.3875 (rate 5.1 at 1.375, 37.1 at 1.3875).
  EXPECT_EQ(collapse.first_mechanism_level(), 1.3875);
  EXPECT_EQ(collapse.largest_rate(), collapse.rate());
  EXPECT_EQ(collapse.largest_rate_level(), 1.396875);
  EXPECT_NEAR(collapse.growth(), 1.1064e-1 / 7.0106e-3, 1e-12);
  const double fs[] = {0.8, 0.95, 0.959375, 0.96875, 1.00390625, 1.00625};
  const double us[] = {6.9089e-3, 6.9309e-3, 6.9505e-3, 6.9780e-3, 7.1048e-3, 7.1138e-3};
  for (int i = 0; i < 6; ++i)
    stall.add(fs[i], us[i]);
  EXPECT_FALSE(stall.mechanism());
  EXPECT_LT(stall.rate(), 1.0);
  EXPECT_TRUE(std::isnan(stall.first_mechanism_level()));

  // The checkpointed fields bring a detector back to the same verdict.
  CollapseDetector back;
  std::vector<double> values;
  CollapseDetector::each(collapse,
                         [&](const char*, const auto& v) { values.push_back(double(v)); });
  std::size_t k = 0;
  CollapseDetector::each(back, [&](const char*, auto& v) {
    v = static_cast<std::remove_reference_t<decltype(v)>>(values[k++]);
  });
  EXPECT_EQ(back.rate(), collapse.rate());
  EXPECT_TRUE(back.mechanism());
  EXPECT_EQ(back.first_mechanism_level(), 1.3875);
}

// Under finite strain the associated slope of docs/fem.md (8 cells, E = 5e9, updated
// Lagrangian) becomes a mechanism at 97.5 g and stiffens again: its last steps' rate is
// below the threshold, but the first step over it and the largest rate are kept.
TEST(CollapseDetector, KeepsAMechanismThatStiffenedAgain) {
  using mesogran::fem::CollapseDetector;
  CollapseDetector c(10, true);
  const double f[] = {82.5, 92.5, 97.5, 102.5, 122.5, 152.5, 192.5};
  const double u[] = {3.0e-5, 5.8e-4, 5.82e-3, 1.245e-2, 3.818e-2, 6.865e-2, 9.737e-2};
  for (int i = 0; i < 7; ++i)
    c.add(f[i], u[i]);
  EXPECT_FALSE(c.mechanism());
  EXPECT_EQ(c.first_mechanism_level(), 97.5); // rate 8.8 at 92.5 g, 17.6 at 97.5, 10.9 at 102.5
  EXPECT_EQ(c.largest_rate_level(), 97.5);
  EXPECT_NEAR(c.largest_rate(), 97.5 * (5.82e-3 - 5.8e-4) / (5 * 5.82e-3), 1e-12);
}

// Under a growing load the displacement grows with the load from the first step: the
// scale-free rate d ln u / d ln F is 1 for an elastic response at any F, where the first
// step's scale reads F / F1 (10 at 50 g from a first step at 5 g: a false mechanism). On the
// gravity-increase histories of docs/multiscale.md ("A continuum reference"), the associated
// Drucker-Prager slope ends at a rate of 485 and non-associated Mohr-Coulomb's stall at
// 51.6 g (2.6 % of the area plastic) below 10.
TEST(CollapseDetector, ScaleFreeRateTellsAGrowingLoadsMechanismFromAStall) {
  using mesogran::fem::CollapseDetector;
  CollapseDetector elastic(10, true), first_step(10, false);
  for (const double g : {5.0, 12.5, 22.5, 32.5, 42.5, 52.5}) {
    elastic.add(g, 1e-4 * g);
    first_step.add(g, 1e-4 * g);
  }
  EXPECT_NEAR(elastic.rate(), 1.0, 1e-12);
  EXPECT_FALSE(elastic.mechanism());
  EXPECT_NEAR(first_step.rate(), 52.5 / 5.0, 1e-9);
  EXPECT_TRUE(first_step.mechanism()); // why a growing load needs the scale-free rate

  CollapseDetector dp(10, true), mc(10, true);
  const double gd[] = {5, 84.5703125, 84.58984375, 84.609375};
  const double ud[] = {8.47806e-4, 0.811055, 0.911806, 1.02664};
  for (int i = 0; i < 4; ++i)
    dp.add(gd[i], ud[i]);
  EXPECT_GT(dp.rate(), 400.0);
  EXPECT_TRUE(dp.mechanism());
  const double gm[] = {5, 51.25, 51.5625, 51.6015625};
  const double um[] = {8.47806e-4, 8.75551e-3, 8.83589e-3, 8.88534e-3};
  for (int i = 0; i < 4; ++i)
    mc.add(gm[i], um[i]);
  EXPECT_LT(mc.rate(), 10.0);
  EXPECT_FALSE(mc.mechanism());
}
