// The REV of the multiscale model (coupling/rev.hpp): preparation to its confining stress,
// its contact-stiffness tangent against finite differences of the REV itself, and the REV
// law inside the FE solvers (the plane-strain solid and the second-gradient one) against the
// standalone REV under the same strain path.
#include <deal.II/base/mpi.h>
#include <deal.II/grid/grid_generator.h>
#include <gtest/gtest.h>

#include <memory>

#include <algorithm>
#include <cmath>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "coupling/rev.hpp"
#include "coupling/rev_envelope.hpp"
#include "coupling/rev_law.hpp"
#include "coupling/rev_library.hpp"
#include "fem/geometry.hpp"
#include "fem/localisation.hpp"
#include "fem/second_gradient.hpp"
#include "fem/solid.hpp"

namespace mc = mesogran::coupling;

namespace {

// One prepared sample for the whole file: Guo & Zhao's grains, 400 of them.
const mesogran::dem::Simulation& sample() {
  static const mesogran::dem::Simulation s = [] {
    mc::RevSampleSpec spec = mc::guo_zhao_spec();
    return mc::load_or_prepare(
        spec, (std::filesystem::temp_directory_path() / "mesogran_test_rev_library").string());
  }();
  return s;
}

// Element by element: Eigen's vectorised norm of a dynamic matrix trips GCC 12's false
// -Wmaybe-uninitialized in the AVX-512 headers (GCC bug 105593) on -march=native builds.
double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double d = 0, n = 0;
  for (Eigen::Index k = 0; k < b.size(); ++k) {
    const double x = a.data()[k] - b.data()[k], y = b.data()[k];
    d += x * x, n += y * y;
  }
  return std::sqrt(d / n);
}

// The first n samples of the Guo & Zhao library, prepared once in a temporary folder.
std::vector<mesogran::dem::Simulation> library(int n) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / "mesogran_test_rev_library").string();
  std::vector<mesogran::dem::Simulation> samples;
  for (const auto& spec : mc::library_specs(mc::guo_zhao_spec(), n))
    samples.push_back(mc::load_or_prepare(spec, dir));
  return samples;
}

// Four points per cell of a 4 x 4 grid on the unit square, at the cell centres.
std::vector<mesogran::fem::QuadraturePointKey> grid_keys(mesogran::fem::Triangulation& tria) {
  dealii::GridGenerator::subdivided_hyper_rectangle(tria, {4, 4}, dealii::Point<2>(0, 0),
                                                    dealii::Point<2>(1, 1));
  std::vector<mesogran::fem::QuadraturePointKey> keys;
  for (const auto& cell : tria.active_cell_iterators())
    for (unsigned q = 0; q < 4; ++q)
      keys.push_back({cell->id(), q, cell->center(), 1.0});
  return keys;
}

// One element of Guo & Zhao's biaxial sample: bottom and left on rollers, the top pushed down
// by step * dy (m; step read at each solve).
std::vector<mesogran::fem::DisplacementBC> element_bcs(const int& step, double dy) {
  using namespace mesogran::fem;
  return {{kBottom, false, true, {}, {}},
          {kLeft, true, false, {}, {}},
          {kSurface,
           false,
           true,
           [&step, dy](const dealii::Point<2>&) {
             Vec2 u;
             u[1] = step * dy;
             return u;
           },
           {}}};
}

// The REV driving and Newton settings of the element tests.
mc::RevLawSettings element_settings() {
  mc::RevLawSettings settings;
  settings.driving.relax_max_steps = 2000;
  settings.driving.steps_per_strain = 1e5;
  settings.threads = 2;
  return settings;
}

mesogran::fem::NewtonSettings element_newton() {
  mesogran::fem::NewtonSettings newton;
  newton.tolerance = 1e-6;
  newton.line_search = false;
  newton.max_iterations = 20;
  return newton;
}

} // namespace

TEST(Rev, PreparedAtItsConfiningStress) {
  const mc::Rev rev(sample());
  const mc::Matrix2 s = rev.stress(true);
  // Tension positive: isotropic -100 kPa within the 0.2 % of the preparation, no shear.
  EXPECT_NEAR(s(0, 0), -1e5, 300);
  EXPECT_NEAR(s(1, 1), -1e5, 300);
  EXPECT_LT(std::fabs(s(0, 1)), 1e3);
  EXPECT_EQ(rev.sim.grains.size(), 400u);
  std::printf("prepared: sxx %.1f syy %.1f sxy %.1f Pa, %ld contacts\n", s(0, 0), s(1, 1), s(0, 1),
              rev.sim.forces.contacts);
}

// The servo acts on every stress component: four seeds (four random packings) all come out
// isotropic at the target within the tolerance, whatever the trajectory of this machine.
TEST(Rev, EverySeedPreparedIsotropicWithoutShear) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    mc::RevSampleSpec spec = mc::guo_zhao_spec();
    spec.seed = seed;
    const mc::Rev rev(mc::load_or_prepare(
        spec, (std::filesystem::temp_directory_path() / "mesogran_test_rev_library").string()));
    const mc::Matrix2 s = rev.stress(true);
    const double tol = spec.pressure_tolerance * spec.pressure * 1.5; // + the rest state's drift
    EXPECT_NEAR(s(0, 0), -spec.pressure, tol) << "seed " << seed;
    EXPECT_NEAR(s(1, 1), -spec.pressure, tol) << "seed " << seed;
    EXPECT_LT(std::fabs(s(0, 1)), tol) << "seed " << seed;
    std::printf("seed %lu: sxx %.1f syy %.1f sxy %.1f Pa\n", static_cast<unsigned long>(seed),
                s(0, 0), s(1, 1), s(0, 1));
  }
}

// A K0 state (REV/Geostatic lateral ratio): two seeds prepared at sigma_yy = 100 kPa and
// K0 = 0.5 hold sigma_xx = 50 kPa at rest, with the run's friction, and no shear; their name
// in the library differs from the isotropic sample's, which keeps its own.
TEST(Rev, K0PreparationHoldsItsLateralStressAtRest) {
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    mc::RevSampleSpec spec = mc::guo_zhao_spec();
    spec.seed = seed;
    spec.lateral_ratio = 0.5;
    const mc::Rev rev(mc::load_or_prepare(
        spec, (std::filesystem::temp_directory_path() / "mesogran_test_rev_library").string()));
    const mc::Matrix2 s = rev.stress(true);
    const double tol = spec.pressure_tolerance * spec.pressure * 1.5;
    EXPECT_NEAR(s(1, 1), -spec.pressure, tol) << "seed " << seed;
    EXPECT_NEAR(s(0, 0), -0.5 * spec.pressure, tol) << "seed " << seed;
    EXPECT_LT(std::fabs(s(0, 1)), tol) << "seed " << seed;
    EXPECT_EQ(rev.sim.law.friction, spec.friction);
    std::printf("K0 0.5, seed %lu: sxx %.1f syy %.1f sxy %.1f Pa, porosity %.4f\n",
                static_cast<unsigned long>(seed), s(0, 0), s(1, 1), s(0, 1), rev.sim.porosity());
  }
  mc::RevSampleSpec iso = mc::guo_zhao_spec(), k0 = iso;
  k0.lateral_ratio = 0.5;
  EXPECT_NE(mc::describe(iso), mc::describe(k0));
  EXPECT_EQ(mc::describe(iso).find("k0"), std::string::npos);
}

TEST(Rev, ContactTangentMatchesAnAffinePerturbation) {
  // Two DEM steps per perturbation and no relaxation: the grains follow the cell almost
  // affinely, which is what the contact-stiffness operator assumes.
  const mc::Rev rev(sample());
  mc::RevDriving fast;
  fast.steps_per_strain = 0;
  fast.min_steps = 2;
  fast.kinetic_stress = false;
  const mc::Tangent3 c = rev.contact_tangent(false);
  for (double delta : {-1e-6, 1e-6}) {
    const mc::Tangent3 fd = mc::perturbation_tangent(rev, mc::Matrix2::Zero(), fast, delta);
    std::printf("delta %g: contact\n", delta);
    std::cout << c << "\nperturbation\n" << fd << "\nrel " << rel(fd, c) << "\n";
    EXPECT_LT(rel(fd, c), 0.05);
  }
  // Major symmetry of the operator, and positive definiteness (every contact is loaded).
  // (The xy column answers eps_xy = eps_yx = delta: halved, the matrix is the tensor's.)
  mc::Tangent3 d = c;
  d.col(2) *= 0.5;
  EXPECT_LT((d - d.transpose()).norm(), 1e-9 * d.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(d).eigenvalues().minCoeff(), 0);
}

TEST(Rev, RelaxedPerturbationIsSofterThanTheAffineOperator) {
  // Holding the cell lets the grains leave the affine field: the response is softer than the
  // contact-stiffness bound but of the same sign on the diagonal.
  const mc::Rev rev(sample());
  mc::RevDriving hold;
  hold.relax_max_steps = 4000;
  const mc::Tangent3 c = rev.contact_tangent(false);
  const mc::Tangent3 fd = mc::perturbation_tangent(rev, mc::Matrix2::Zero(), hold, -1e-5);
  std::cout << "relaxed perturbation\n" << fd << "\n";
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(fd(a, a), 0.1 * c(a, a));
    EXPECT_LT(fd(a, a), 1.02 * c(a, a));
  }
}

TEST(RevLaw, SingleElementEqualsTheStandaloneRevUnderTheSameStrainPath) {
  // One Q1 element, 2 x 2 Gauss points, of Guo & Zhao's biaxial sample: bottom and left on
  // rollers, the top pushed down, the right side under the REV's confining pressure. Every
  // point must follow a standalone REV driven with the strains the Newton iteration found for
  // it, to the last bit, and the mean sigma_xx must balance the confining pressure.
  using namespace mesogran::fem;
  Triangulation tria(MPI_COMM_WORLD);
  const double W = 0.05, H = 0.1, p = 1e5, dy = -2e-4 * H;
  make_rectangle(tria, W, H, 1, 1);
  int step = 0;
  const std::vector<DisplacementBC> bcs = element_bcs(step, dy);
  const mc::RevLawSettings settings = element_settings();
  mc::RevLaw law(sample(), settings);
  const NewtonSettings newton = element_newton();
  QuasiStaticSolid solid(tria, law, 0.0, 1, bcs, newton, false, 2);
  solid.set_tractions({{kRight, [&](const dealii::Point<2>&, const Vec2& n) { return -p * n; }}});
  std::vector<mc::Rev> alone(4, mc::Rev(sample()));
  for (step = 1; step <= 5; ++step) {
    const StepReport r = solid.solve(Vec2());
    ASSERT_TRUE(r.converged) << r.failure;
    solid.commit();
    ASSERT_EQ(law.committed().size(), 4u);
    double sxx = 0, area = 0;
    for (std::size_t q = 0; q < 4; ++q) {
      alone[q].deform(mc::in_plane(law.last_step()[q].increment), settings.driving);
      EXPECT_EQ(law.committed()[q].stress(), alone[q].stress());
      EXPECT_EQ(law.committed()[q].sim.grains.x, alone[q].sim.grains.x);
      sxx += alone[q].stress()(0, 0) * law.keys()[q].jxw, area += law.keys()[q].jxw;
    }
    const mc::Matrix2 s = alone[0].stress();
    std::printf("step %d: %u iterations, point 0: eps_xx %.3e eps_yy %.3e, sxx %.1f syy %.1f Pa, "
                "W2 %.3e Pa; mean sxx %.1f Pa\n",
                step, r.iterations, law.strain()[0][0][0], law.strain()[0][1][1], s(0, 0), s(1, 1),
                law.last_step()[0].w2_macro, sxx / area);
    EXPECT_NEAR(sxx / area, -p, 1e-3 * p); // the lateral confinement, as the tolerance allows
    EXPECT_LT(s(1, 1), s(0, 0));           // axial compression grows
  }
}

TEST(RevLaw, SecondGradientSolidRunsEachPointAsAStandaloneRev) {
  // The REV as the first-gradient law of the second-gradient solid (issue 19 item 3): one Q2
  // element, 3 x 3 Gauss points, the same biaxial loading as above. Every point must follow a
  // standalone REV driven with the increments the Newton iteration found for it, to the last
  // bit, and the mean sigma_xx balance the confining pressure (the field is homogeneous, so
  // v = grad u and the multiplier vanish).
  using namespace mesogran::fem;
  Triangulation tria(MPI_COMM_WORLD);
  const double W = 0.05, H = 0.1, p = 1e5, dy = -2e-4 * H;
  make_rectangle(tria, W, H, 1, 1);
  int step = 0;
  const std::vector<DisplacementBC> bcs = element_bcs(step, dy);
  const mc::RevLawSettings settings = element_settings();
  mc::RevLaw law(sample(), settings);
  const NewtonSettings newton = element_newton();
  SecondGradientSolid solid(tria, law, 0.0, 1e3, bcs, newton);
  solid.set_tractions({{kRight, [&](const dealii::Point<2>&, const Vec2& n) { return -p * n; }}});
  ASSERT_EQ(law.keys().size(), 9u);
  std::vector<mc::Rev> alone(9, mc::Rev(sample()));
  for (step = 1; step <= 3; ++step) {
    const StepReport r = solid.solve(Vec2());
    ASSERT_TRUE(r.converged) << r.failure;
    solid.commit();
    double sxx = 0, area = 0;
    for (std::size_t q = 0; q < 9; ++q) {
      alone[q].deform(mc::in_plane(law.last_step()[q].increment), settings.driving);
      EXPECT_EQ(law.committed()[q].stress(), alone[q].stress());
      sxx += alone[q].stress()(0, 0) * law.keys()[q].jxw, area += law.keys()[q].jxw;
    }
    const mc::Matrix2 s = alone[4].stress();
    std::printf("step %d: %u iterations, centre point: sxx %.1f syy %.1f Pa, W2 %.3e Pa; mean "
                "sxx %.1f Pa\n",
                step, r.iterations, s(0, 0), s(1, 1), law.last_step()[4].w2_macro, sxx / area);
    EXPECT_NEAR(sxx / area, -p, 1e-3 * p);
    EXPECT_LT(s(1, 1), s(0, 0));
    EXPECT_GT(law.last_step()[4].w2_macro, 0.0); // commit_points got the step's W2
  }
}

// The localisation study with an REV per Gauss point (issue 19 item 3), on one cell of one
// sample: the field is homogeneous, so the classical and the second-gradient solid give the
// same axial stress (the multiplier vanishes), the curve starts at the REV's own prepared
// stress, and each step is the sample's element test: a witness with its lateral stress held
// at the confinement, driven by the same axial increments, has the same axial stress.
TEST(RevLaw, LocalisationStudyOfOneSampleIsItsElementTest) {
  using namespace mesogran::fem;
  BiaxialLocalisation s;
  s.width = 0.05, s.height = 0.1, s.confining = 1e5;
  s.axial_strain = 6e-4, s.steps = 3, s.weak_cohesion = 1;
  s.newton = element_newton();
  s.newton.tolerance = 1e-5;
  const mc::RevLawSettings settings = element_settings();
  std::vector<LocalisationRun> runs;
  std::vector<std::unique_ptr<mc::RevLaw>> laws;
  for (const double D : {0.0, 1e3}) {
    s.modulus = D;
    laws.push_back(std::make_unique<mc::RevLaw>(sample(), settings));
    runs.push_back(run_biaxial_localisation(s, 1, laws.back().get()));
    ASSERT_TRUE(runs.back().stopped.empty()) << runs.back().stopped;
    EXPECT_NEAR(runs.back().end_strain, s.axial_strain, 1e-12);
  }
  // The homogeneous field: the same end stress (the steps may have been cut differently).
  EXPECT_NEAR(runs[1].stress.back(), runs[0].stress.back(), 5e-4 * runs[0].stress.back());
  mc::EnvelopeSettings es;
  es.driving = settings.driving, es.tolerance = 1e-3, es.max_calls = 10;
  mc::RevEnvelope witness({sample()}, {0}, es);
  const LocalisationRun& r = runs[0];
  EXPECT_NEAR(r.stress[0], -mc::Rev(sample()).stress()(1, 1), 1e-9 * s.confining);
  for (std::size_t k = 1; k < r.strain.size(); ++k) {
    mc::Matrix2 g;
    g << 0, 0, 0, -(r.strain[k] - r.strain[k - 1]);
    const double alone = -witness.advance(g, -s.confining).stress[0](1, 1);
    std::printf("strain %.2e: axial stress %.1f Pa, its element test %.1f Pa\n", r.strain[k],
                r.stress[k], alone);
    EXPECT_NEAR(r.stress[k], alone, 2e-3 * alone);
    EXPECT_GT(r.stress[k], r.stress[k - 1]);
  }
  std::printf("second gradient: %.1f Pa at the end\n", runs[1].stress.back());
  // The REVs' own (meso, Weber) W2 read by the study, step by step: positive while the sample
  // hardens, and at the last step the least of the law's own points' values.
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const LocalisationRun& run = runs[i];
    ASSERT_EQ(run.meso_w2_min_normalised.size(), run.strain.size());
    double least = 1;
    for (const mc::RevPointStep& p : laws[i]->last_step())
      least = std::min(least, p.meso.w2_weber / p.w2_scale);
    std::printf("meso W2 / (|ds| |de|) at the last step: %.4f (the law's points: %.4f)\n",
                run.meso_w2_min_normalised.back(), least);
    EXPECT_DOUBLE_EQ(run.meso_w2_min_normalised.back(), least);
    for (std::size_t k = 1; k < run.strain.size(); ++k) {
      EXPECT_EQ(run.meso_w2_negative_fraction[k], 0) << k;
      EXPECT_GT(run.meso_w2_min_normalised[k], 0) << k;
    }
    EXPECT_EQ(run.first_meso_w2_step, -1);
    // The REVs' kinetic energy and bursts, step by step: at the last step the area mean of the
    // law's own.
    ASSERT_EQ(run.kinetic_mean.size(), run.strain.size());
    ASSERT_EQ(run.burst_area_fraction.size(), run.strain.size());
    std::vector<double> kinetic, burst;
    ASSERT_TRUE(laws[i]->internal_kinetics(kinetic, burst));
    double mean = 0, area = 0;
    for (std::size_t k = 0; k < kinetic.size(); ++k)
      mean += kinetic[k] * laws[i]->keys()[k].jxw, area += laws[i]->keys()[k].jxw;
    mean /= area;
    EXPECT_NEAR(run.kinetic_mean.back(), mean, 1e-12 * mean);
    // Every point's history, gathered: its area means are the steps' own.
    const std::size_t steps = run.strain.size() - 1, stride = 3 + 2 * steps;
    ASSERT_EQ(run.kinetics_points.size(), kinetic.size() * stride);
    for (std::size_t t = 0; t < steps; ++t) {
      double e = 0, a = 0;
      for (std::size_t i = 0; i < run.kinetics_points.size(); i += stride)
        e += run.kinetics_points[i + 3 + t] * run.kinetics_points[i + 2],
            a += run.kinetics_points[i + 2];
      EXPECT_NEAR(e / a, run.kinetic_mean[t + 1], 1e-12 * run.kinetic_mean[t + 1]) << t;
    }
    for (std::size_t k = 1; k < run.strain.size(); ++k) {
      EXPECT_GT(run.kinetic_mean[k], 0) << k; // the grains move while it is strained
      EXPECT_TRUE(run.burst_area_fraction[k] >= 0 && run.burst_area_fraction[k] <= 1) << k;
    }
  }
  s.weak_cohesion = 0.9; // a weak zone is a Drucker-Prager cohesion: refused for REVs
  mc::RevLaw law(sample(), settings);
  EXPECT_THROW(run_biaxial_localisation(s, 1, &law), mesogran::InputError);
}

// The same study stopped after two steps and resumed from its checkpoint (the solid's state and
// every REV's, RevLaw::save / load, in a fresh law): the uninterrupted run's curve, value for
// value, in the second-gradient solid.
TEST(RevLaw, LocalisationRunResumedFromItsCheckpointIsTheSameRun) {
  using namespace mesogran::fem;
  BiaxialLocalisation s;
  s.width = 0.05, s.height = 0.1, s.confining = 1e5;
  s.axial_strain = 8e-4, s.steps = 4, s.weak_cohesion = 1, s.modulus = 1e3;
  s.newton = element_newton();
  s.newton.tolerance = 1e-5;
  const mc::RevLawSettings settings = element_settings();
  mc::RevLaw whole_law(sample(), settings);
  const LocalisationRun whole = run_biaxial_localisation(s, 1, &whole_law);
  ASSERT_TRUE(whole.stopped.empty()) << whole.stopped;
  const std::string dir =
      (std::filesystem::temp_directory_path() / "mesogran_rev_localisation_resume").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  RunCheckpoints ck;
  ck.dir = dir, ck.every = 0;
  unsigned calls = 0;
  ck.stop = [&calls] { return ++calls == 3; };
  mc::RevLaw first_law(sample(), settings);
  const LocalisationRun first = run_biaxial_localisation(s, 1, &first_law, ck);
  ASSERT_TRUE(first.interrupted);
  ASSERT_EQ(first.strain.size(), 3u);
  ck.resume = true, ck.stop = {};
  mc::RevLaw rest_law(sample(), settings);
  const LocalisationRun rest = run_biaxial_localisation(s, 1, &rest_law, ck);
  ASSERT_EQ(rest.strain.size(), whole.strain.size());
  for (std::size_t k = 0; k < whole.strain.size(); ++k) {
    EXPECT_EQ(rest.strain[k], whole.strain[k]) << k;
    EXPECT_EQ(rest.stress[k], whole.stress[k]) << k;
  }
  std::printf("stopped after 2 steps and resumed: end stress %.3f Pa, uninterrupted %.3f Pa\n",
              rest.stress.back(), whole.stress.back());
}

// The draw of a Gauss point's library sample: a function of its cell id and index only (the
// same on any partition and in a resumed run), in range, and spread over the whole library.
TEST(RevLibrary, DrawIsStableInRangeAndCoversTheLibrary) {
  const std::size_t count = 8;
  std::vector<int> hits(count, 0);
  for (int c = 0; c < 128; ++c)
    for (unsigned q = 0; q < 4; ++q) {
      const std::string id = "0_2:" + std::to_string(c / 10) + std::to_string(c % 10);
      const std::size_t k = mc::draw_sample(id, q, count);
      ASSERT_LT(k, count);
      EXPECT_EQ(k, mc::draw_sample(id, q, count));
      ++hits[k];
    }
  // 512 draws, 64 expected per sample: a fair draw stays within 64 +- 4 sd (sd = 7.5).
  for (std::size_t k = 0; k < count; ++k) {
    EXPECT_GT(hits[k], 34) << "sample " << k;
    EXPECT_LT(hits[k], 94) << "sample " << k;
  }
  EXPECT_EQ(mc::draw_sample("0_0:", 0, 1), 0u);
  const auto specs = mc::library_specs(mc::guo_zhao_spec(), 3);
  ASSERT_EQ(specs.size(), 3u);
  EXPECT_EQ(specs[2].seed, mc::guo_zhao_spec().seed + 2);
  EXPECT_NE(mc::library_path(specs[0], "d"), mc::library_path(specs[1], "d"));
}

// A law on a library gives each point the stress and contacts of the sample it drew.
TEST(RevLibrary, EachPointStartsFromItsDrawnSample) {
  const auto samples = library(3);
  mc::RevLaw law(samples, mc::RevLawSettings{});
  mesogran::fem::Triangulation tria(MPI_COMM_WORLD);
  const auto keys = grid_keys(tria);
  const auto states = law.attach(keys);
  std::vector<int> used(3, 0);
  for (std::size_t p = 0; p < keys.size(); ++p) {
    const unsigned k = law.sample_index()[p];
    ASSERT_EQ(k, mc::draw_sample(keys[p].cell.to_string(), keys[p].q, 3));
    ++used[k];
    EXPECT_EQ(law.committed()[p].stress(), mc::Rev(samples[k]).stress());
    EXPECT_EQ(law.committed()[p].sim.grains.x, samples[k].grains.x);
    EXPECT_DOUBLE_EQ(states[p].stress[0][0], mc::Rev(samples[k]).stress()(0, 0));
    EXPECT_DOUBLE_EQ(law.initial_volume(p), samples[k].cell.area() * samples[k].thickness);
  }
  for (int u : used)
    EXPECT_GT(u, 0);
  // Different seeds are different packings at the same pressure.
  EXPECT_NE(samples[0].grains.x, samples[1].grains.x);
}

// Grouped (pressure levels): a point draws only among its group's samples, by position.
TEST(RevLibrary, AGroupedLibraryDrawsWithinEachPointsGroup) {
  const auto samples = library(4);
  mc::RevLaw law(samples, mc::RevLawSettings{});
  law.set_groups(2, [](const mesogran::fem::QuadraturePointKey& k) -> std::size_t {
    return k.position[0] < 0.5 ? 0 : 1;
  });
  mesogran::fem::Triangulation tria(MPI_COMM_WORLD);
  const auto keys = grid_keys(tria);
  law.attach(keys);
  std::vector<int> used(4, 0);
  for (std::size_t p = 0; p < keys.size(); ++p) {
    const unsigned k = law.sample_index()[p];
    EXPECT_EQ(k / 2, keys[p].position[0] < 0.5 ? 0u : 1u);
    EXPECT_EQ(k % 2, mc::draw_sample(keys[p].cell.to_string(), keys[p].q, 2));
    EXPECT_DOUBLE_EQ(law.preparation_pressure(p), -0.5 * mc::Rev(samples[k]).stress().trace());
    ++used[k];
  }
  for (int u : used)
    EXPECT_GT(u, 0);
}

// Full kinematics: a rigid spin of the Gauss point turns an anisotropic REV's stress with
// it (d sigma = W sigma - sigma W to first order), where the small strain sees no increment.
TEST(RevLaw, FullGradientTurnsTheStressWithTheSpin) {
  mc::Rev loaded(sample());
  mc::Matrix2 compress;
  compress << 0, 0, 0, -2e-3;
  loaded.deform(compress, mc::RevDriving{}); // an axial stress above the lateral one
  const mc::Matrix2 s0 = loaded.stress();
  std::vector<mesogran::fem::QuadraturePointKey> keys{
      {dealii::CellId(0, std::vector<std::uint8_t>{}), 0, dealii::Point<2>(), 1.0}};
  const double theta = 1e-2;
  std::vector<dealii::Tensor<2, 2>> spin(1);
  spin[0][0][1] = -theta, spin[0][1][0] = theta;
  for (bool full : {false, true}) {
    mc::RevLawSettings settings;
    settings.full_gradient = full;
    mc::RevLaw law(loaded.sim, settings);
    ASSERT_EQ(law.wants_gradients(), full);
    const auto states = law.attach(keys);
    if (full) law.set_gradients(spin);
    std::vector<mesogran::fem::MaterialResponse> out;
    law.update_points(states, {mesogran::fem::Tensor2()}, out);
    const double dxy = out[0].state.stress[0][1] - s0(0, 1);
    const double expected = theta * (s0(0, 0) - s0(1, 1)); // (W s - s W)_xy
    std::printf("%s: s0 xx %.1f yy %.1f xy %.1f Pa; d sxy %.1f Pa (rotation: %.1f)\n",
                full ? "full gradient" : "small strain", s0(0, 0), s0(1, 1), s0(0, 1), dxy,
                expected);
    if (full) {
      EXPECT_NEAR(dxy, expected, 0.25 * std::fabs(expected));
      EXPECT_NEAR(out[0].state.stress[0][0] + out[0].state.stress[1][1], s0.trace(),
                  0.02 * std::fabs(s0.trace()));
    } else {
      EXPECT_EQ(dxy, 0.0); // a zero strain increment: the REV does not run
    }
    // The step records what the REV received: the spin, or nothing of it.
    law.commit_points({mesogran::fem::Tensor2()}, {0.0});
    EXPECT_EQ(law.last_step()[0].gradient(0, 1), full ? -theta : 0.0);
    EXPECT_EQ(law.last_step()[0].gradient(1, 0), full ? theta : 0.0);
  }
}

// Driven by a gradient alone, a witness is its sample's REV under that gradient, bit for bit,
// also after a save and a load on another split of the witnesses.
TEST(RevEnvelope, AWitnessIsItsSampleUnderTheMeanGradient) {
  const auto samples = library(3);
  mc::RevEnvelope env(samples, {0, 2}, mc::EnvelopeSettings{});
  mc::Rev alone(samples[2]);
  mc::Matrix2 g;
  g << 2e-4, 1e-4, -5e-5, -1e-3;
  for (int k = 0; k < 2; ++k) {
    const mc::EnvelopeStep st = env.advance(g, std::nullopt);
    alone.deform(g, mc::RevDriving{});
    EXPECT_EQ(st.calls, 2);
    EXPECT_EQ(st.stress[1], alone.stress());
  }
  const std::string file =
      (std::filesystem::temp_directory_path() / "mesogran_test_envelope.h5").string();
  env.save(file);
  mc::RevEnvelope back(samples, {2}, mc::EnvelopeSettings{});
  back.load({file});
  alone.deform(g, mc::RevDriving{});
  EXPECT_EQ(back.advance(g, std::nullopt).stress[0], alone.stress());
  mc::RevEnvelope missing(samples, {1}, mc::EnvelopeSettings{});
  EXPECT_THROW(missing.load({file}), mesogran::InputError);
  std::filesystem::remove(file);
}

// Holding sigma_xx: an element test of each sample. Under axial compression every witness
// keeps its lateral stress at the confinement within the tolerance while q grows, the samples
// differ (the REV scatter), and the lateral strain found is an extension (dilatancy and
// Poisson), unlike the zero lateral strain of the driving gradient.
TEST(RevEnvelope, HeldLateralStressMakesElementTests) {
  const auto samples = library(3);
  mc::EnvelopeSettings settings;
  mc::RevEnvelope env(samples, {0, 1, 2}, settings);
  mc::Matrix2 g;
  g << 0, 0, 0, -1e-3;
  double q_prev = 0;
  for (int k = 0; k < 3; ++k) {
    const mc::EnvelopeStep st = env.advance(g, -1e5);
    EXPECT_EQ(st.unmet, 0);
    EXPECT_LE(st.calls, 3 * settings.max_calls);
    std::vector<double> q;
    for (const mc::Matrix2& s : st.stress) {
      EXPECT_NEAR(s(0, 0), -1e5, settings.tolerance * 1e5);
      q.push_back(mc::deviator_q(s));
    }
    const double mean = (q[0] + q[1] + q[2]) / 3;
    std::printf("step %d: q %.1f %.1f %.1f Pa, %ld calls\n", k + 1, q[0], q[1], q[2], st.calls);
    EXPECT_GT(mean, q_prev);
    EXPECT_GT(*std::max_element(q.begin(), q.end()) - *std::min_element(q.begin(), q.end()),
              1e-3 * mean);
    q_prev = mean;
  }
  for (const mc::Rev& w : env.witnesses())
    EXPECT_GT(w.strain()(0, 0), 0);
  EXPECT_DOUBLE_EQ(mc::deviator_q((mc::Matrix2() << -1, 2, 2, -1).finished()), 4.0);
  EXPECT_DOUBLE_EQ(mc::pressure_p((mc::Matrix2() << -1, 2, 2, -3).finished()), 2.0);
}

// A held stress no lateral strain can reach (10 GPa of confinement): the search stays within
// its reach of 4 axial increments, says the target was missed, and the step goes on; an
// unbounded secant asked the REV a lateral increment beyond its Max steps and threw.
TEST(RevEnvelope, AnUnreachableHeldStressIsMissedNotThrown) {
  const auto samples = library(1);
  mc::EnvelopeSettings settings;
  mc::RevEnvelope env(samples, {0}, settings);
  mc::Matrix2 g;
  g << 0, 0, 0, -1e-3;
  mc::EnvelopeStep st;
  ASSERT_NO_THROW(st = env.advance(g, -1e10));
  EXPECT_EQ(st.unmet, 1);
  EXPECT_LE(st.calls, settings.max_calls);
  EXPECT_LE(std::fabs(env.witnesses()[0].strain()(0, 0)), 4e-3 * (1 + 1e-12));
  EXPECT_LT(env.witnesses()[0].strain()(0, 0), 0); // it went the right way, as far as allowed
  EXPECT_NO_THROW(env.advance(g, -1e10));          // and the next step guesses from there
}

int main(int argc, char** argv) {
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
