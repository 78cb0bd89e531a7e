// The preparation protocol (thesis §4.1.1, §5.1.3): radius growth reaches the confining
// pressure in equilibrium with the requested mean radius, friction reduction densifies, a
// target porosity stops the reduction, and a gravity deposition is not declared settled while
// the cloud is still falling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dem/packing.hpp"
#include "dem/preparation.hpp"

using namespace mesogran::dem;

namespace {

struct Prepared {
  double porosity, mean_radius, friction_end, ufb;
  long steps;
  bool converged;
  int stages;
  double damping;
};

// stage_deg > 0: the staged reduction (a drop of phi, then equilibrium, then the porosity),
// with the reduction under reduction_damping (< 0: unchanged).
Prepared prepare_box(double final_phi_deg, double target_porosity, double stage_deg = 0,
                     double reduction_damping = -1) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 300;
  add_box_walls(sim, make_growth_cloud(sim, spec, 0.2), 0.0);
  sim.local_damping = 0.05;
  sim.initialize();
  PreparationSpec p;
  p.pressure = 1e5;
  p.initial_friction = std::tan(35 * M_PI / 180);
  p.final_friction = std::tan(final_phi_deg * M_PI / 180);
  p.target_porosity = target_porosity;
  p.reduction_steps = 20000;
  p.unbalanced_tolerance = 1e-5;
  p.growth_rate = 2e-5;
  p.max_steps = 600000;
  p.friction_stage = stage_deg * M_PI / 180;
  p.reduction_damping = reduction_damping;
  PreparationState st = start_preparation(sim, p);
  while (!advance_preparation(sim, p, st)) {
  }
  for (const Wall& w : sim.walls)
    EXPECT_NEAR(w.stress, 1e5, 0.011e5) << w.name;
  double rm = 0;
  for (double r : sim.grains.r)
    rm += r;
  return {sim.porosity(),  rm / static_cast<double>(sim.grains.size()),
          st.friction_end, sim.unbalanced_force(),
          st.steps,        st.converged,
          st.stages,       sim.local_damping};
}

} // namespace

TEST(Preparation, GrowthThenFrictionReductionDensifies) {
  const Prepared loose = prepare_box(35, 0), dense = prepare_box(0, 0);
  std::printf("loose: porosity %.4f, mean radius %.4g m, %ld steps; dense: %.4f, %.4g m, %ld\n",
              loose.porosity, loose.mean_radius, loose.steps, dense.porosity, dense.mean_radius,
              dense.steps);
  for (const Prepared& p : {loose, dense}) {
    EXPECT_TRUE(p.converged);
    EXPECT_LT(p.ufb, 1e-5);
    EXPECT_NEAR(p.mean_radius, 4e-3, 0.05 * 4e-3); // growth aims at the requested radius
  }
  EXPECT_LT(dense.porosity, loose.porosity - 0.02);
  EXPECT_NEAR(dense.friction_end, 0.0, 1e-12);
  // A target porosity between the two stops the reduction early, at an angle in between.
  const double target = 0.5 * (dense.porosity + loose.porosity);
  const Prepared mid = prepare_box(0, target);
  std::printf("target %.4f: porosity %.4f, friction %.1f deg\n", target, mid.porosity,
              std::atan(mid.friction_end) * 180 / M_PI);
  EXPECT_GT(mid.friction_end, 0.0);
  EXPECT_LT(mid.friction_end, std::tan(35 * M_PI / 180));
  EXPECT_LT(mid.porosity, target + 0.01);
}

// The staged reduction stops in equilibrium at the first stage whose porosity is at or below
// the target: its angle is a whole number of stages below 35 deg, one stage earlier would not
// have been dense enough (the porosity of the previous stage's equilibrium was above it).
TEST(Preparation, StagedReductionStopsAtTheFirstStageDenseEnough) {
  const Prepared loose = prepare_box(35, 0), dense = prepare_box(0, 0);
  const double target = 0.5 * (dense.porosity + loose.porosity);
  const Prepared staged = prepare_box(0, target, 5, 0.1);
  const double phi = std::atan(staged.friction_end) * 180 / M_PI;
  std::printf("target %.4f: staged porosity %.4f after %d stages, friction %.2f deg\n", target,
              staged.porosity, staged.stages, phi);
  EXPECT_TRUE(staged.converged);
  EXPECT_LT(staged.ufb, 1e-5);
  EXPECT_LE(staged.porosity, target + 1e-3); // the pressure servo moves it a little after
  EXPECT_NEAR(phi, 35 - 5 * staged.stages, 1e-9);
  EXPECT_GT(staged.stages, 0);
  EXPECT_DOUBLE_EQ(staged.damping, 0.1); // the reduction damping took over
  if (staged.stages > 1) {               // one stage fewer: not dense enough
    const Prepared before = prepare_box(35 - 5.0 * (staged.stages - 1), 0, 0);
    EXPECT_GT(before.porosity, target - 2e-3) << "stage " << staged.stages - 1;
  }
}

TEST(Preparation, DepositionWaitsForTheCloudToLand) {
  Simulation sim;
  CloudSpec spec;
  spec.count = 400;
  spec.density = 3000;
  spec.mean_radius = 5e-3;
  spec.aspect = 1.0;
  const Box box = make_cloud(sim, spec);
  for (std::size_t i = 0; i < sim.grains.size(); ++i)
    sim.grains.y[i] = box.y0 + 3.0 * (sim.grains.y[i] - box.y0); // a tall, sparse cloud
  sim.cell.periodic_x = true;
  sim.cell.h << box.x1 - box.x0, 0.0, 0.0, 3 * (box.y1 - box.y0);
  sim.cell.origin = Eigen::Vector2d(box.x0, box.y0);
  Wall bottom;
  bottom.name = "bottom";
  bottom.axis = 1;
  bottom.side = +1;
  bottom.position = box.y0;
  bottom.friction = 0.7;
  sim.walls.push_back(bottom);
  sim.gravity.magnitude = 9.81;
  sim.local_damping = 0.3;
  sim.initialize();
  PreparationSpec p;
  p.gravity_deposition = true;
  p.initial_friction = p.final_friction = 0.7;
  p.unbalanced_tolerance = 1e-2;
  p.max_steps = 150000; // settling to 1e-2 takes longer; landing is what is tested here
  PreparationState st = start_preparation(sim, p);
  while (!advance_preparation(sim, p, st)) {
  }
  double top = 0;
  for (std::size_t i = 0; i < sim.grains.size(); ++i)
    top = std::max(top, sim.grains.y[i] - box.y0);
  // The first rows land at once; their collisions make the unbalanced force (2.30) small while
  // the rest of the cloud still falls (thesis-size pbc cloud: 5e-3 at coordination 0.004).
  const double fall = std::sqrt(2.0 * 2.0 * (box.y1 - box.y0) / 9.81); // from 2/3 of the cloud
  std::printf("deposited after %ld steps (%.3f s; free fall from the cloud top %.3f s), "
              "coordination %.2f, top %.4f m\n",
              st.steps, sim.time, fall, sim.coordination(), top);
  EXPECT_GT(sim.time, fall);
  EXPECT_GE(sim.coordination(), 2.0);
  EXPECT_LT(top, 1.2 * (box.y1 - box.y0)); // everything landed
}
