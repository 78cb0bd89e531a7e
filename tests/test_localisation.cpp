// Shear banding in the softening plane-strain biaxial test (fem/localisation.hpp), the
// regularisation study of issue 19 item 3 in small: the classical solid's band is as wide as
// the mesh allows (about two cells, so half as wide in metres when the cells halve), while the
// second-gradient solid's band keeps its width in metres and its softening branch converges.
#include <gtest/gtest.h>

#include <deal.II/base/mpi.h>

#include <cmath>
#include <cstdio>

#include "fem/localisation.hpp"

using namespace mesogran::fem;

namespace {

void print(const char* model, const LocalisationRun& r) {
  std::printf("%s, %u x %u cells: peak %.1f Pa at strain %.5f, %.1f Pa at twice that, band "
              "%.4f m (%.2f cells, %.1f deg, %u rows), %u Newton iterations, %.1f s%s%s\n",
              model, r.cells_x, r.cells_y, r.peak_stress, r.peak_strain, r.stress_at_twice_peak,
              r.band_width, r.band_cells, r.band_angle_deg, r.band_rows, r.iterations, r.seconds,
              r.stopped.empty() ? "" : ", stopped: ", r.stopped.c_str());
}

} // namespace

TEST(Localisation, ClassicalBandIsAsNarrowAsTheMesh) {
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
  }
  EXPECT_NEAR(fine.band_width / coarse.band_width, 1.0, 0.2);
  EXPECT_NEAR(fine.peak_stress / coarse.peak_stress, 1.0, 0.005);
  ASSERT_GT(coarse.stress_at_twice_peak, 0);
  ASSERT_GT(fine.stress_at_twice_peak, 0);
  EXPECT_NEAR(fine.stress_at_twice_peak / coarse.stress_at_twice_peak, 1.0, 0.02);
  // It softened: the band carries the drop.
  EXPECT_LT(fine.stress_at_twice_peak, 0.9 * fine.peak_stress);
}

int main(int argc, char** argv) {
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
