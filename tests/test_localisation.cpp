// Shear banding in the softening plane-strain biaxial test (fem/localisation.hpp), the
// regularisation study of issue 19 item 3 in small: the classical solid's band is as wide as
// the mesh allows (about two cells, so half as wide in metres when the cells halve) and snaps
// back on the finer mesh (followed by dissipation control, item 4), while the second-gradient
// solid's band keeps its width in metres and its softening branch converges.
#include <gtest/gtest.h>

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "fem/localisation.hpp"
#include "fem/localisation_work.hpp"

using namespace mesogran::fem;

namespace {

void print(const char* model, const LocalisationRun& r) {
  std::printf("%s, %u x %u cells: peak %.1f Pa at strain %.5f, %.1f Pa at twice that, band "
              "%.4f m (%.2f cells, %.1f deg, %u rows), across it %.4f m at %.1f deg, %u Newton "
              "iterations, %.1f s%s%s\n",
              model, r.cells_x, r.cells_y, r.peak_stress, r.peak_strain, r.stress_at_twice_peak,
              r.band_width, r.band_cells, r.band_angle_deg, r.band_rows, r.profile.width,
              r.profile.angle_deg, r.iterations, r.seconds,
              r.stopped.empty() ? "" : ", stopped: ", r.stopped.c_str());
}

} // namespace

TEST(Localisation, ClassicalBandIsAsNarrowAsTheMeshAndSnapsBack) {
  BiaxialLocalisation setup;
  setup.axial_strain = 0.02, setup.steps = 20;
  const LocalisationRun coarse = run_biaxial_localisation(setup, 10);
  const LocalisationRun fine = run_biaxial_localisation(setup, 20);
  print("classical", coarse);
  print("classical", fine);
  for (const auto* r : {&coarse, &fine}) {
    // The peak lies below Mohr-Coulomb's collapse stress (softening starts at first yield)
    // and above the residual one.
    EXPECT_LT(r->peak_stress, mohr_coulomb_axial_stress(setup, setup.material.cohesion));
    EXPECT_GT(r->peak_stress, mohr_coulomb_axial_stress(setup, setup.material.residual_cohesion));
    ASSERT_GE(r->band_rows, 4u) << "no band crossed the sample";
    EXPECT_LT(r->band_cells, 2.5); // as narrow as the mesh lets it be
    EXPECT_NEAR(r->band_angle_deg, 50, 8);
  }
  EXPECT_LT(fine.band_width, 0.7 * coarse.band_width); // narrower in metres

  // On 20 cells the band is narrow enough for a snap-back: displacement control stopped just
  // past the peak; dissipation control passes it (the platen moving back) and follows the
  // band's softening past twice the peak strain to the residual plateau, Mohr-Coulomb's
  // collapse stress at c_r. On the way the second-order work first turns negative just before
  // the peak, in the weak corner the band starts from.
  EXPECT_FALSE(fine.stopped.empty()) << "displacement control passed the snap-back";
  EXPECT_LT(fine.end_strain, 1.2 * fine.peak_strain);
  setup.dissipation_control = true;
  setup.axial_strain = 0.03, setup.steps = 30; // the same displacement steps until the switch
  const LocalisationRun path = run_biaxial_localisation(setup, 20);
  print("classical by dissipation", path);
  std::printf("snap-back %.3g strain; first W2 < 0 at step %ld, strain %.5f, (%.3f, %.3f) m, "
              "%.3f m from the band\n",
              path.snap_back, path.first_w2_step, path.first_w2_strain, path.first_w2_x,
              path.first_w2_y, path.first_w2_band_distance);
  ASSERT_TRUE(path.stopped.empty()) << path.stopped;
  EXPECT_GT(path.snap_back, 5e-5); // the platen moved back (1.4e-4 measured)
  // The peak is sampled at other strains once the steps differ (0.13 % apart measured).
  EXPECT_NEAR(path.peak_stress / fine.peak_stress, 1.0, 2e-3);
  ASSERT_GT(path.stress_at_twice_peak, 0) << "twice the peak strain not reached";
  EXPECT_LT(path.stress_at_twice_peak, 0.85 * path.peak_stress);
  const double residual = mohr_coulomb_axial_stress(setup, setup.material.residual_cohesion);
  EXPECT_NEAR(path.stress.back() / residual, 1.0, 0.03);
  ASSERT_GE(path.band_rows, 4u) << "no band crossed the sample";
  EXPECT_LT(path.band_cells, 2.5);
  ASSERT_GE(path.first_w2_step, 0) << "W2 never turned negative";
  EXPECT_LE(path.first_w2_strain, path.peak_strain);
  EXPECT_LT(path.first_w2_x, setup.weak_size);
  EXPECT_LT(path.first_w2_y, setup.weak_size);
}

// Arc-length control, which needs no elastic stiffness (so an REV law can use it), follows the
// same snap-back: the same path as dissipation control, its peak, its stress at twice the peak
// strain, and its residual plateau.
TEST(Localisation, ArcLengthControlFollowsTheSnapBackAsDissipationControlDoes) {
  BiaxialLocalisation setup;
  setup.axial_strain = 0.03, setup.steps = 30;
  setup.dissipation_control = true;
  const LocalisationRun by_dissipation = run_biaxial_localisation(setup, 20);
  setup.dissipation_control = false, setup.arc_length = true;
  const LocalisationRun by_arc = run_biaxial_localisation(setup, 20);
  print("classical by dissipation", by_dissipation);
  print("classical by arc length", by_arc);
  ASSERT_TRUE(by_arc.stopped.empty()) << by_arc.stopped;
  ASSERT_GT(by_arc.first_controlled_step, 0) << "arc-length control never started";
  std::printf("snap-back %.3g strain by arc length, %.3g by dissipation\n", by_arc.snap_back,
              by_dissipation.snap_back);
  EXPECT_GT(by_arc.snap_back, 5e-5); // the platen moved back
  EXPECT_NEAR(by_arc.peak_stress / by_dissipation.peak_stress, 1.0, 2e-3);
  ASSERT_GT(by_arc.stress_at_twice_peak, 0) << "twice the peak strain not reached";
  EXPECT_NEAR(by_arc.stress_at_twice_peak / by_dissipation.stress_at_twice_peak, 1.0, 0.02);
  EXPECT_NEAR(by_arc.stress.back() / by_dissipation.stress.back(), 1.0, 0.02);
  EXPECT_LT(by_arc.band_cells, 2.5);
  // Every committed step's acceptance is on record, one per step after the initial state: a
  // smooth law converges to the tolerance, never at a noise floor (off).
  for (const LocalisationRun* run : {&by_dissipation, &by_arc}) {
    ASSERT_EQ(run->acceptance.size() + 1, run->strain.size());
    for (std::size_t k = 0; k < run->acceptance.size(); ++k) {
      EXPECT_LE(run->acceptance.residual[k], setup.newton.tolerance) << "step " << k;
      EXPECT_EQ(run->acceptance.at_noise_floor[k], 0.0) << "step " << k;
      EXPECT_GE(run->acceptance.iterations[k], 1.0) << "step " << k;
    }
  }

  // W2 read over windows of one displacement step: until the switch those are the steps
  // themselves; past it a window gathers the shorter arc-length steps, so there are fewer
  // windows than steps. The first window with W2 < 0 is, as the first step, in the weak corner
  // the band starts from, at or before the peak.
  const auto& r = by_arc;
  ASSERT_EQ(r.window_step.size(), r.window_negative_fraction.size());
  ASSERT_GT(r.window_step.size(), 5u);
  for (std::size_t k = 0; k < r.window_step.size(); ++k) {
    const auto j = static_cast<std::size_t>(r.window_step[k]);
    if (k > 0) {
      EXPECT_GT(r.window_step[k], r.window_step[k - 1]);
    }
    if (static_cast<long>(j) >= r.first_controlled_step) continue;
    EXPECT_EQ(j, k + 1); // no cut step before the switch (it would make a window of two)
    EXPECT_EQ(r.window_negative_fraction[k], r.w2_negative_fraction[j]) << k;
    EXPECT_EQ(r.window_min_normalised[k], r.w2_min_normalised[j]) << k;
  }
  EXPECT_LT(r.window_step.size() + 5, r.strain.size() - 1);
  ASSERT_GE(r.first_window_w2, 0) << "no window with W2 < 0";
  ASSERT_EQ(r.window_negative_in_band.size(), r.window_step.size());
  const auto window = static_cast<std::size_t>(r.first_window_w2);
  const auto first = static_cast<std::size_t>(r.window_step[window]);
  const double in_band = r.window_negative_in_band[window];
  std::printf("first window with W2 < 0: %ld (step %zu, strain %.5f, peak at %.5f), at (%.3f, "
              "%.3f) m; %u of its points W2 <= 0, %.2f of their area in the band (%.2f of the "
              "sample's); band across %.4f m\n",
              r.first_window_w2, first, r.strain[first], r.peak_strain, r.first_window_w2_x,
              r.first_window_w2_y, r.window_negative_points[window], in_band, r.band_area_share,
              r.profile.width);
  EXPECT_LE(r.strain[first], r.peak_strain);
  EXPECT_LT(r.first_window_w2_x, setup.weak_size);
  EXPECT_LT(r.first_window_w2_y, setup.weak_size);
  // Against random places: the band (a strip across the whole width, 1 / cos(angle) long)
  // holds about 8 % of the area, and 84 % of that window's W2 <= 0 area (measured).
  ASSERT_GT(r.profile.width, 0) << "no band across";
  const double strip =
      r.profile.width / (setup.height * std::cos(r.profile.angle_deg * M_PI / 180));
  EXPECT_NEAR(r.band_area_share / strip, 1.0, 0.15);
  EXPECT_GT(in_band, 3 * r.band_area_share);
}

TEST(Localisation, SecondGradientBandKeepsItsWidthInMetres) {
  BiaxialLocalisation setup;
  setup.modulus = 1000; // N: a band of about 0.3 m, 2.7 and 3.6 cells on these meshes
  setup.axial_strain = 0.026, setup.steps = 26;
  const LocalisationRun coarse = run_biaxial_localisation(setup, 8);
  const LocalisationRun fine = run_biaxial_localisation(setup, 12);
  print("second gradient", coarse);
  print("second gradient", fine);
  for (const auto* r : {&coarse, &fine}) {
    EXPECT_TRUE(r->stopped.empty()) << r->stopped;
    ASSERT_GE(r->band_rows, 4u) << "no band crossed the sample";
    EXPECT_GT(r->band_cells, 2.5); // wider than the classical band can be on any mesh
    // Read across the band (6-7 of its bins wide) the same band (2-11 % wider measured).
    EXPECT_NEAR(r->profile.width / r->band_width, 1.0, 0.15);
    EXPECT_NEAR(r->profile.angle_deg, r->band_angle_deg, 5);
  }
  EXPECT_NEAR(fine.band_width / coarse.band_width, 1.0, 0.2);
  EXPECT_NEAR(fine.peak_stress / coarse.peak_stress, 1.0, 0.005);
  ASSERT_GT(coarse.stress_at_twice_peak, 0);
  ASSERT_GT(fine.stress_at_twice_peak, 0);
  EXPECT_NEAR(fine.stress_at_twice_peak / coarse.stress_at_twice_peak, 1.0, 0.02);
  // It softened: the band carries the drop.
  EXPECT_LT(fine.stress_at_twice_peak, 0.9 * fine.peak_stress);
}

// Without a weak zone the sample softens homogeneously and has a unique path: dissipation
// control must retrace the displacement-controlled curve, step sizes aside, through the peak
// to the residual plateau, and dissipate what each of its steps is asked to (> 0).
TEST(Localisation, DissipationControlRetracesTheHomogeneousPath) {
  BiaxialLocalisation setup;
  setup.weak_cohesion = 1; // no imperfection: no band
  setup.axial_strain = 0.03, setup.steps = 60;
  const LocalisationRun by_displacement = run_biaxial_localisation(setup, 2);
  setup.dissipation_control = true;
  const LocalisationRun by_dissipation = run_biaxial_localisation(setup, 2);
  print("homogeneous, by displacement", by_displacement);
  print("homogeneous, by dissipation", by_dissipation);
  ASSERT_TRUE(by_displacement.stopped.empty()) << by_displacement.stopped;
  ASSERT_TRUE(by_dissipation.stopped.empty()) << by_dissipation.stopped;
  ASSERT_GT(by_dissipation.first_controlled_step, 0) << "dissipation control never started";
  EXPECT_EQ(by_dissipation.snap_back, 0);
  const auto& e = by_displacement.strain;
  const auto& s = by_displacement.stress;
  int compared = 0;
  for (std::size_t k = static_cast<std::size_t>(by_dissipation.first_controlled_step);
       k < by_dissipation.strain.size(); ++k) {
    EXPECT_GT(by_dissipation.dissipation[k], 0);
    const double x = by_dissipation.strain[k];
    const auto hi = std::upper_bound(e.begin(), e.end(), x);
    if (hi == e.begin() || hi == e.end()) continue;
    const std::size_t j = static_cast<std::size_t>(hi - e.begin());
    // The displacement-controlled curve between its steps, by linear interpolation: its steps
    // are 5e-4 apart, so the comparison holds to the curve's curvature over a step.
    const double t = (x - e[j - 1]) / (e[j] - e[j - 1]);
    const double expected = s[j - 1] + t * (s[j] - s[j - 1]);
    EXPECT_NEAR(by_dissipation.stress[k] / expected, 1.0, 2e-3) << "at strain " << x;
    ++compared;
  }
  EXPECT_GE(compared, 10);
  EXPECT_NEAR(by_dissipation.peak_stress / by_displacement.peak_stress, 1.0, 2e-3);
  EXPECT_LT(by_dissipation.stress.back(), 0.9 * by_dissipation.peak_stress); // it softened
}

// The bursts and kinetic energy of a law's points read against a band (the null model of the
// REVs' bursts along the branch): the burst area's share inside the band, and the mean kinetic
// energy inside over outside, step by step, whatever the number of ranks (each gives the same
// points, so the shares and ratios are the one rank's).
TEST(Localisation, BurstsAreReadAgainstTheBandByArea) {
  using mesogran::fem::localisation_detail::KineticsHistory;
  using mesogran::fem::localisation_detail::read_kinetics;
  const std::vector<char> inside{1, 1, 0, 0};
  const std::vector<double> weight{1, 3, 2, 2}; // the band is half the area
  KineticsHistory h;
  // step 1: one burst, inside; step 2: bursts on either side; step 3: none, energy uniform
  h.burst_share = {0.05, 0, 0, 0, 0, 0.1, 0.2, 0, 0, 0, 0, 0};
  h.kinetic = {4, 4, 1, 1, 2, 6, 4, 4, 3, 3, 3, 3};
  const auto r = read_kinetics(h, inside, weight);
  ASSERT_EQ(r.burst_in_band.size(), 3u);
  EXPECT_DOUBLE_EQ(r.burst_in_band[0], 1.0);
  EXPECT_DOUBLE_EQ(r.burst_in_band[1], 3.0 / 5.0); // weight 3 inside, 2 outside
  EXPECT_DOUBLE_EQ(r.burst_in_band[2], -1.0);
  EXPECT_DOUBLE_EQ(r.kinetic_ratio[0], 4.0);
  EXPECT_DOUBLE_EQ(r.kinetic_ratio[1], ((2 * 1 + 6 * 3) / 4.0) / 4.0);
  EXPECT_DOUBLE_EQ(r.kinetic_ratio[2], 1.0);
  // and over the whole sample: the burst area's fraction and the area-mean kinetic energy
  EXPECT_DOUBLE_EQ(r.burst_area_fraction[0], 1.0 / 8.0);
  EXPECT_DOUBLE_EQ(r.burst_area_fraction[1], 5.0 / 8.0);
  EXPECT_DOUBLE_EQ(r.burst_area_fraction[2], 0.0);
  EXPECT_DOUBLE_EQ(r.kinetic_mean[0], (4 * 1 + 4 * 3 + 1 * 2 + 1 * 2) / 8.0);
  EXPECT_DOUBLE_EQ(r.kinetic_mean[2], 3.0);
}

int main(int argc, char** argv) {
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
