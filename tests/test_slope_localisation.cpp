// The softening slope past its peak (fem/slope_localisation.hpp), issue 19 items 3 and 4 in
// small: the classical solid passes its first limit point and follows the softening branch to
// twice the crest's displacement there, and its peak falls when the cells halve (the band
// follows the mesh); the second-gradient solid starts as the classical one (elastic, l << h)
// and its double stress only adds strength: its peak lies above the classical one's. With a
// slower softening (H = 0.5 MPa, the biaxial study's) the contrast of issue 19 item 3: on 8 and
// 16 cells the classical peak falls and its band halves in metres, the second-gradient curve
// holds within 2 % through its peak and down its softening branch.
#include <gtest/gtest.h>

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "fem/slope_localisation.hpp"

using namespace mesogran::fem;

namespace {

void print(const char* model, const SlopeLocalisationRun& r) {
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) != 0) return;
  std::printf("%s, %u cells per height: peak %.3f g at a crest displacement of %.5f m, %.3f g "
              "at twice that, band %.4f m (%.2f cells, point scatter %.2f; %.4f m where the load "
              "fell 10 %%), %zu steps, %u Newton iterations, %.1f s%s%s\n",
              model, r.cells_per_height, r.peak_load, r.crest_at_peak, r.load_at_twice_peak,
              r.band.width, r.band.cells, r.band.point_scatter, r.band_at_fall.width, r.load.size(),
              r.iterations, r.seconds, r.stopped.empty() ? "" : ", stopped: ", r.stopped.c_str());
}

} // namespace

TEST(SlopeLocalisation, ClassicalSlopeSoftensPastItsPeakAndItsPeakFollowsTheMesh) {
  const SlopeLocalisation setup;
  const SlopeLocalisationRun coarse = run_slope_localisation(setup, 4);
  const SlopeLocalisationRun fine = run_slope_localisation(setup, 8);
  print("classical", coarse);
  print("classical", fine);
  for (const auto* r : {&coarse, &fine}) {
    EXPECT_TRUE(r->stopped.empty()) << r->stopped;
    EXPECT_GT(r->peak_load, 1.5 * setup.start); // a limit point well above the first step
    EXPECT_GT(r->load_at_twice_peak, 0.0);      // reached twice the peak displacement ...
    EXPECT_LT(r->load_at_twice_peak, 0.97 * r->peak_load); // ... on a falling branch
    EXPECT_GE(r->end_crest, setup.past_peak * r->crest_at_peak);
    // Every step's acceptance is on record: a smooth law converges to the tolerance, never
    // at a noise floor (off), and in at least one iteration.
    ASSERT_EQ(r->acceptance.size(), r->load.size());
    ASSERT_EQ(r->acceptance.at_noise_floor.size(), r->load.size());
    ASSERT_EQ(r->acceptance.iterations.size(), r->load.size());
    for (std::size_t k = 0; k < r->load.size(); ++k) {
      EXPECT_LE(r->acceptance.residual[k], setup.newton.tolerance) << "step " << k;
      EXPECT_EQ(r->acceptance.at_noise_floor[k], 0.0) << "step " << k;
      EXPECT_GE(r->acceptance.iterations[k], 1.0) << "step " << k;
    }
  }
  // The band is as narrow as the mesh lets it be, so halving the cells weakens the slope.
  EXPECT_LT(fine.peak_load, 0.97 * coarse.peak_load);
  // The first step is elastic and the same on both meshes (Q2 converged to 1 %).
  EXPECT_NEAR(fine.crest.front(), coarse.crest.front(), 1e-2 * coarse.crest.front());
  // The solution carries the slope's weight: int sigma_yy = -rho g lambda int y.
  EXPECT_LT(coarse.vertical_equilibrium, 1e-6);
  EXPECT_LT(fine.vertical_equilibrium, 1e-6);
}

// The path of an REV slope (held imbalance taken off at the first factor, a load-controlled
// step, arc length) on the Drucker-Prager slope, which starts unstressed: its imbalance at the
// first factor is the weight, so the ramp brings gravity on in four steps and ends where the
// one-step start does (elastic). The regularised solid then goes on to the same peak (the
// classical one's sharp peak moves with the path's steps by a few per cent: not compared).
TEST(SlopeLocalisation, ImbalanceRampEndsWhereTheFirstStepDoesAndFindsTheSamePeak) {
  SlopeLocalisation setup;
  setup.length = 5e-4; // m: steps short enough to find the peak's factor within 1 %
  for (const double D : {0.0, 1000.0}) {
    setup.modulus = D;
    setup.ramp_steps = 0;
    const SlopeLocalisationRun plain = run_slope_localisation(setup, 4);
    setup.ramp_steps = 4, setup.first_step = 2;
    const SlopeLocalisationRun ramped = run_slope_localisation(setup, 4);
    print(D > 0 ? "second gradient, D = 1000 N" : "classical", plain);
    print(D > 0 ? "second gradient, D = 1000 N, ramped" : "classical, ramped", ramped);
    ASSERT_TRUE(ramped.stopped.empty()) << ramped.stopped;
    ASSERT_GE(ramped.load.size(), 6u);
    for (unsigned k = 0; k < 4; ++k)
      EXPECT_EQ(ramped.load[k], setup.start) << k;
    EXPECT_NEAR(ramped.load[4], setup.start + setup.first_step, 1e-12);
    EXPECT_NEAR(ramped.crest[3], plain.crest.front(), 1e-6 * plain.crest.front());
    EXPECT_LT(ramped.crest[0], 0.3 * ramped.crest[3]); // a quarter on at the first ramp step
    if (D > 0) {
      EXPECT_NEAR(ramped.peak_load, plain.peak_load, 0.01 * plain.peak_load);
    }
    EXPECT_LT(ramped.vertical_equilibrium, 1e-6);
    // W2 step by step: positive while the slope is elastic (the ramp), negative somewhere on
    // the softening branch, first on the arc-length path, not before the load-controlled step.
    ASSERT_EQ(ramped.w2_min_normalised.size(), ramped.load.size());
    ASSERT_EQ(ramped.w2_negative_fraction.size(), ramped.load.size());
    for (unsigned k = 0; k < 4; ++k)
      EXPECT_GT(ramped.w2_min_normalised[k], 0.5) << k;
    EXPECT_EQ(ramped.first_arc_step, 5);
    EXPECT_GE(ramped.first_w2_step, ramped.first_arc_step);
    ASSERT_GE(ramped.first_w2_step, 0);
    const auto k = static_cast<std::size_t>(ramped.first_w2_step);
    EXPECT_LE(ramped.w2_min_normalised[k], 0.0);
    EXPECT_GT(ramped.w2_negative_fraction[k], 0.0);
    EXPECT_TRUE(ramped.meso_w2_min_normalised.empty()); // the law has no W2 of its own
    EXPECT_TRUE(ramped.kinetic_mean.empty());
  }
  // A surcharge on the free surface (REVs' confinement) is part of the weight the base carries.
  setup.surcharge = 3e4, setup.modulus = 0, setup.max_steps = 8;
  const SlopeLocalisationRun loaded = run_slope_localisation(setup, 4);
  EXPECT_LT(loaded.vertical_equilibrium, 1e-6);
}

TEST(SlopeLocalisation, SecondGradientStartsAsTheClassicalSolidAndIsStronger) {
  SlopeLocalisation setup;
  const SlopeLocalisationRun classical = run_slope_localisation(setup, 4);
  setup.modulus = 1000; // l = sqrt(D / G) = 7 mm, far below the 0.25 m cells
  const SlopeLocalisationRun regularised = run_slope_localisation(setup, 4);
  print("classical", classical);
  print("second gradient, D = 1000 N", regularised);
  EXPECT_TRUE(regularised.stopped.empty()) << regularised.stopped;
  EXPECT_NEAR(regularised.crest.front(), classical.crest.front(), 1e-2 * classical.crest.front());
  EXPECT_GT(regularised.peak_load, classical.peak_load);
}

TEST(SlopeLocalisation, SecondGradientCurveHoldsOnTwoMeshesWhereTheClassicalOneFalls) {
  SlopeLocalisation setup;
  setup.material.softening = 5e5; // Pa: c falls to c_r over a plastic shear strain of 7.7 %
  const SlopeLocalisationRun classical8 = run_slope_localisation(setup, 8);
  const SlopeLocalisationRun classical16 = run_slope_localisation(setup, 16);
  setup.modulus = 1000; // l = 7.2 mm
  const SlopeLocalisationRun regularised8 = run_slope_localisation(setup, 8);
  const SlopeLocalisationRun regularised16 = run_slope_localisation(setup, 16);
  print("classical, H = 0.5 MPa", classical8);
  print("classical, H = 0.5 MPa", classical16);
  print("second gradient, D = 1000 N, H = 0.5 MPa", regularised8);
  print("second gradient, D = 1000 N, H = 0.5 MPa", regularised16);
  for (const auto* r : {&classical8, &classical16, &regularised8, &regularised16}) {
    ASSERT_TRUE(r->stopped.empty()) << r->stopped;
    ASSERT_GT(r->load_at_twice_peak, 0.0);
    EXPECT_LT(r->load_at_twice_peak, 0.9 * r->peak_load); // softening, not hardening again
    // The band is also read, with the field, where the load first fell kBandFall below it.
    const long fall = r->fall_step;
    ASSERT_GE(fall, 1);
    EXPECT_LE(r->load[fall], (1 - kBandFall) * r->peak_load);
    EXPECT_GT(r->load[fall - 1], (1 - kBandFall) * r->peak_load);
    EXPECT_GT(r->band_at_fall.width, 0.0);
    EXPECT_EQ(r->field_at_fall.size(), r->field.size());
  }
  // The classical band is under a cell on both meshes, so it halves in metres and the slope
  // weakens with the mesh.
  EXPECT_LT(classical16.band.cells, 1.0);
  EXPECT_LT(classical16.band.width, 0.7 * classical8.band.width);
  EXPECT_LT(classical16.peak_load, 0.95 * classical8.peak_load);
  // The second-gradient band spans more than a cell and its curve holds within 2 %.
  EXPECT_GT(regularised16.band.cells, 1.2);
  EXPECT_NEAR(regularised16.peak_load / regularised8.peak_load, 1.0, 0.02);
  EXPECT_NEAR(regularised16.load_at_twice_peak / regularised8.load_at_twice_peak, 1.0, 0.02);
  // And it is stronger than the classical solid on either mesh (its double stress adds work).
  EXPECT_GT(regularised8.peak_load, classical8.peak_load);
}

// Solver/Stabilisation (fem/solid.hpp): a force resisting each step's motion that the
// equilibrium carries beside the body load. On the regularised softening slope it is on
// record at every step, its share grows with its coefficient (one force, linear in it), and
// the peak moves by no more than about that share: the price of the stabilisation is known.
TEST(SlopeLocalisation, StabilisationMovesTheCurveByNoMoreThanItsReportedShare) {
  SlopeLocalisation setup;
  setup.material.softening = 5e5;
  setup.modulus = 1000;
  const SlopeLocalisationRun plain = run_slope_localisation(setup, 8);
  std::vector<SlopeLocalisationRun> stabilised;
  for (double k : {300.0, 3000.0}) {
    setup.newton.stabilisation = k;
    stabilised.push_back(run_slope_localisation(setup, 8));
  }
  print("second gradient, H = 0.5 MPa", plain);
  for (const auto& r : plain.acceptance.stabilisation_share)
    EXPECT_EQ(r, 0.0); // off
  std::vector<double> largest;
  for (const auto& r : stabilised) {
    print("the same, stabilised", r);
    ASSERT_TRUE(r.stopped.empty()) << r.stopped;
    ASSERT_EQ(r.acceptance.stabilisation_share.size(), r.load.size());
    double most = 0; // the largest share up to the peak
    for (std::size_t k = 0; k < r.load.size(); ++k) {
      EXPECT_GT(r.acceptance.stabilisation_share[k], 0.0) << "step " << k;
      if (r.crest[k] <= r.crest_at_peak) most = std::max(most, r.acceptance.stabilisation_share[k]);
    }
    largest.push_back(most);
    const double moved = std::fabs(r.peak_load / plain.peak_load - 1);
    std::printf("stabilisation share up to the peak at most %.3e, peak moved %.3e\n", most, moved);
    EXPECT_LE(moved, 2 * most + 2e-3);
  }
  EXPECT_GT(largest[1], 3 * largest[0]);
}
