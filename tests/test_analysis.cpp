// Grain stresses, layer stresses (5.3) and the slope measures (5.1, 5.2, 5.4) against exact
// results: the Love-Weber sum of a periodic packing, the wall stresses of a box in
// equilibrium, the infinite-slope ratio tau/sigma = tan(theta) of a static tilted layer,
// and exact areas of cut discs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/grain_stress.hpp"
#include "analysis/slope.hpp"
#include "dem/contacts.hpp"
#include "dem/packing.hpp"

using namespace mesogran;

namespace {
// Every DOF blocked: a step evaluates forces without moving, so the state is unchanged.
void freeze(dem::Simulation& sim) {
  for (auto& b : sim.grains.blocked)
    b = dem::kBlockAll;
  std::fill(sim.grains.vx.begin(), sim.grains.vx.end(), 0.0);
  std::fill(sim.grains.vy.begin(), sim.grains.vy.end(), 0.0);
  std::fill(sim.grains.w.begin(), sim.grains.w.end(), 0.0);
}

Eigen::Matrix2d total(const std::vector<Eigen::Matrix2d>& m) {
  Eigen::Matrix2d s = Eigen::Matrix2d::Zero();
  for (const auto& x : m)
    s += x;
  return s;
}
} // namespace

TEST(GrainStress, SumsToLoveWeberStressOfPeriodicCell) {
  dem::Simulation sim;
  dem::CloudSpec spec;
  spec.count = 150;
  dem::make_periodic_packing(sim, spec, 1e5);
  sim.law.friction = 0.7;
  for (int s = 0; s < 200; ++s) // some tangential history
    sim.advance();
  freeze(sim);
  sim.advance(true);
  const Eigen::Matrix2d sum = total(analysis::grain_stress_moments(sim, dem::active_contacts(sim)));
  const Eigen::Matrix2d expect = sim.stress() * sim.cell.area() * sim.thickness;
  EXPECT_LT((sum - expect).norm(), 1e-9 * expect.norm()) << sum << "\n" << expect;
}

TEST(GrainStress, BoxInEquilibriumCarriesTheWallStresses) {
  dem::Simulation sim;
  dem::CloudSpec spec;
  spec.count = 200;
  dem::add_box_walls(sim, dem::make_growth_cloud(sim, spec, 0.2), 0.0);
  sim.law.friction = 0.5;
  sim.local_damping = 0.3;
  sim.initialize();
  dem::grow_radii(sim, spec.density, spec.mass_model, 1e5, 0.01, 1e-5, 300000);
  sim.advance(true);
  const Eigen::Matrix2d sum = total(analysis::grain_stress_moments(sim, dem::active_contacts(sim)));
  const double V = sim.extent(0) * sim.extent(1) * sim.thickness;
  const double sxx = 0.5 * (sim.walls[0].stress + sim.walls[1].stress),
               syy = 0.5 * (sim.walls[2].stress + sim.walls[3].stress);
  std::printf("grain-averaged sxx %.6g syy %.6g sxy %.3g; walls %.6g %.6g; ufb %.2g\n",
              sum(0, 0) / V, sum(1, 1) / V, sum(0, 1) / V, sxx, syy, sim.unbalanced_force());
  EXPECT_NEAR(sum(0, 0) / V, sxx, 2e-3 * sxx);
  EXPECT_NEAR(sum(1, 1) / V, syy, 2e-3 * syy);
  EXPECT_LT(std::fabs(sum(0, 1) - sum(1, 0)) / V, 1e-3 * sxx); // static: symmetric
  EXPECT_NEAR(analysis::invariants(sum / V).p, 0.5 * (sxx + syy), 2e-3 * sxx);
}

TEST(LayerStress, TiltedLayerHasInfiniteSlopeStressRatio) {
  // A periodic-in-x layer on a fixed rough floor with gravity tilted by theta: the equilibrium
  // of the column gives sigma_xy / sigma_yy = tan(theta).
  dem::Simulation sim;
  sim.thickness = 0.01;
  const double r = 4e-3, W = 60 * 2 * r, theta = 5.0 * M_PI / 180;
  sim.cell.periodic_x = true;
  sim.cell.h << W, 0.0, 0.0, 1.0;
  for (int k = 0; k < 60; ++k)
    sim.grains.add((k + 0.5) * 2 * r, r, r, 3000, dem::MassModel::kSphere, 0.01, dem::kBlockAll);
  for (int row = 0; row < 12; ++row)
    for (int k = 0; k < 45; ++k)
      sim.grains.add((k + 0.3 * (row % 2) + 0.5) * W / 45, 4 * r + row * 2.6 * r,
                     r * (0.7 + 0.3 * ((k * 7 + row * 3) % 5) / 4.0), 3000, dem::MassModel::kSphere,
                     0.01);
  sim.gravity.magnitude = 9.81;
  sim.gravity.angle = theta;
  sim.law.friction = std::tan(35 * M_PI / 180);
  sim.local_damping = 0.3;
  sim.initialize();
  // 5 deg: well below the layer's internal friction angle (~16-18 deg for discs without rolling
  // resistance, thesis §5.2.2); at 12 deg this layer still creeps after 1 s.
  // The deposit creeps for a long time at the thesis-like damping; the stress identity needs
  // it at rest, however reached: settle, then quench with strong damping.
  for (long s = 0; s < 150000; ++s)
    sim.advance();
  sim.local_damping = 0.9;
  for (long s = 0; s < 100000; ++s)
    sim.advance(s == 99999);
  std::printf("kinetic energy per grain %.3g J, unbalanced force %.3g\n",
              sim.energy.kinetic / static_cast<double>(sim.grains.size()), sim.unbalanced_force());
  const auto contacts = dem::active_contacts(sim);
  const auto m = analysis::grain_stress_moments(sim, contacts);
  const dem::Grains& g = sim.grains;
  // Exact in any state: summed over the free grains, sigma_p V_p (y lever) equals
  //   -sum_ext f (x) y_c + sum_p (R_p - m_p g) y_p,
  // R_p the resultant on p, f the forces of the fixed grains on free ones at the contact
  // points y_c: the internal contacts cancel. Only the y lever is defined across the period.
  const Eigen::Vector2d gv = sim.gravity.vector();
  std::vector<Eigen::Vector2d> R(g.size(), Eigen::Vector2d::Zero());
  Eigen::Vector2d ext = Eigen::Vector2d::Zero(), total_y = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < contacts.size(); ++k) {
    const std::size_t i = contacts.i[k], j = static_cast<std::size_t>(contacts.j[k]);
    const Eigen::Vector2d F(contacts.force_x(k), contacts.force_y(k)); // of i on j
    const double yc = g.y[i] + contacts.ai[k] * contacts.ny[k];
    R[i] -= F;
    R[j] += F;
    if (g.blocked[i] && !g.blocked[j]) ext -= F * yc; // minus the force on the free grain j
    if (g.blocked[j] && !g.blocked[i]) ext += F * yc; // minus (-F) on the free grain i
  }
  Eigen::Vector2d dynamic = Eigen::Vector2d::Zero(), weight = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (g.blocked[i]) continue;
    total_y += m[i].col(1);
    dynamic += (R[i] + g.m[i] * gv) * g.y[i]; // m a y: zero at rest
    weight -= g.m[i] * gv * g.y[i];
  }
  const Eigen::Vector2d identity = ext + dynamic + weight;
  std::printf("sum sigma_p V_p (y lever) %.6g %.6g; identity %.6g %.6g; dynamic part %.3g %.3g\n",
              total_y.x(), total_y.y(), identity.x(), identity.y(), dynamic.x(), dynamic.y());
  EXPECT_LT((total_y - identity).norm(), 1e-9 * total_y.norm());
  // Infinite slope: without the inertial part, the column's stress ratio is tan(theta) up to
  // the spread of the floor contacts' heights (a few % of the column).
  const Eigen::Vector2d statics = total_y - dynamic;
  const double ratio = -statics.x() / statics.y();
  std::printf("-sxy/syy of the column at rest %.4f (tan theta %.4f); with the inertial part %.4f\n",
              ratio, std::tan(theta), -total_y.x() / total_y.y());
  EXPECT_NEAR(ratio, std::tan(theta), 0.05 * std::tan(theta));
  // Layers (5.3): their sum is the column's stress over its volume; overburden of the bottom
  // layer's centre within 15 %.
  const auto surf = analysis::free_surface(sim, 0.0, 0.0, W);
  const auto layers = analysis::layer_stresses(sim, m, 2 * r, surf.height, W, 4);
  for (std::size_t k = 0; k < layers.size(); ++k)
    std::printf("layer %zu: %d grains, syy %.4g Pa, -sxy/syy %.4f\n", k, layers[k].grains,
                layers[k].sigma(1, 1), -layers[k].sigma(0, 1) / layers[k].sigma(1, 1));
  double weight_above = 0;
  const double ymid = 0.5 * (layers[0].y0 + layers[0].y1);
  for (std::size_t i = 0; i < g.size(); ++i)
    if (g.y[i] > ymid) weight_above += g.m[i] * 9.81 * std::cos(theta);
  EXPECT_NEAR(layers[0].sigma(1, 1), weight_above / (W * sim.thickness),
              0.15 * weight_above / (W * sim.thickness));
  const auto I = analysis::slope_inertial_number(surf, 0.2, 3000, 9.81, 2 * r);
  EXPECT_LT(I.value, 1e-3); // quasi-static
  EXPECT_GT(I.pressure, 0);
}

TEST(SlopeMeasures, DiscSegmentAreasAreExact) {
  const double r = 0.3;
  EXPECT_DOUBLE_EQ(analysis::disc_area_below(r, 0, 0), 0.5 * M_PI * r * r);
  EXPECT_NEAR(analysis::disc_area_below(r, 0, 1), M_PI * r * r, 1e-15);
  EXPECT_NEAR(analysis::disc_area_below(r, 0, -1), 0.0, 1e-15);
  // Against a midpoint quadrature of the chord lengths.
  for (double y : {-0.25, -0.1, 0.05, 0.2}) {
    const int n = 200000;
    double a = 0;
    for (int k = 0; k < n; ++k) {
      const double s = -r + (y + r) * (k + 0.5) / n;
      a += 2 * std::sqrt(r * r - s * s) * (y + r) / n;
    }
    EXPECT_NEAR(analysis::disc_area_below(r, 0, y), a, 1e-9);
  }
}

TEST(SlopeMeasures, StripPorosityOfSquareLatticeIsExact) {
  dem::Simulation sim;
  const double r = 1e-3;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i)
      sim.grains.add((2 * i + 1) * r, (2 * j + 1) * r, r, 3000, dem::MassModel::kSphere, 1.0);
  // Whole rows, and a cut through the centres of row 5: both give 1 - pi/4.
  EXPECT_NEAR(analysis::strip_porosity(sim, 0, 20 * r, 0, 8 * r), 1 - M_PI / 4, 1e-12);
  EXPECT_NEAR(analysis::strip_porosity(sim, 0, 20 * r, 0, 11 * r), 1 - M_PI / 4, 1e-12);
  // A cut at a quarter of row 0's height: the exact segment areas.
  const double y = 0.5 * r;
  const double solid = 10 * analysis::disc_area_below(r, r, y);
  EXPECT_NEAR(analysis::strip_porosity(sim, 0, 20 * r, 0, y), 1 - solid / (20 * r * y), 1e-12);
}

// Fig. 5.4 on a square lattice sheared at a known rate: each layer holds one row, its porosity
// is 1 - pi/4, its speed the imposed one, the shear rate the imposed one, the pressure the
// weight of the rows above plus half its own, and I follows (2.5).
TEST(SlopeMeasures, DepthProfileOfAShearedLatticeIsExact) {
  dem::Simulation sim;
  const double r = 1e-3, rate = 3.0, rho = 3000, g = 9.81;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) {
      const double y = (2 * j + 1) * r;
      sim.grains.add((2 * i + 1) * r, y, r, rho, dem::MassModel::kSphere, 1.0);
      const std::size_t k = sim.grains.size() - 1;
      if (j == 0)
        sim.grains.blocked[k] = dem::kBlockAll;
      else
        sim.grains.vx[k] = rate * y;
    }
  analysis::FreeSurface s;
  s.bottom = 0, s.fixed_top = 2 * r, s.height = 20 * r;
  const auto p = analysis::depth_profile(sim, s, 0, 20 * r, 9, rho, g, 2 * r);
  ASSERT_EQ(p.size(), 9u);
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double yc = (2 * static_cast<double>(k) + 3) * r;
    EXPECT_EQ(p[k].grains, 10);
    // The layers' bounds touch the discs: acos(-h/r) near h = -r turns a rounding of 1e-16
    // into sqrt(2e-16) rad, a few 1e-9 of the porosity.
    EXPECT_NEAR(p[k].porosity, 1 - M_PI / 4, 1e-8);
    EXPECT_NEAR(p[k].speed, rate * yc, 1e-12);
    EXPECT_NEAR(p[k].vx, rate * yc, 1e-12);
    EXPECT_NEAR(p[k].depth, 20 * r - yc, 1e-15);
    EXPECT_NEAR(p[k].shear_rate, rate, 1e-9);
    const double P = rho * g * M_PI / 4 * 2 * r * (8.5 - static_cast<double>(k));
    EXPECT_NEAR(p[k].pressure, P, 1e-8 * P);
    EXPECT_NEAR(p[k].inertial, rate * 2 * r / std::sqrt(P / rho), 1e-8);
  }
}

// The transition over a window (§5.2.1): a slip at 18 deg that settles again is not it; the
// lasting rise at 31 deg is. The first-crossing rule would say 18. Quasi-static level: the
// largest 1-degree median below 20 deg sees the slip's median only if it lasts a degree.
TEST(SlopeMeasures, TransitionIgnoresASlipThatSettles) {
  std::vector<double> angle, inertial;
  for (int k = 0; k <= 4000; ++k) { // 0.01 deg per row, up to 40 deg
    const double a = 0.01 * k;
    double i = 1e-8;
    if (a >= 18.0 && a < 18.3) i = 3e-3; // a slip of 0.3 deg
    if (a >= 31.0) i = 2e-3 * std::exp(a - 31.0);
    angle.push_back(a);
    inertial.push_back(i);
  }
  EXPECT_NEAR(analysis::transition_angle(angle, inertial, 1e-3, 1.0), 31.0, 0.011);
  EXPECT_NEAR(analysis::transition_angle(angle, inertial, 1e-3, 0.2), 18.0, 0.011);
  EXPECT_TRUE(std::isnan(analysis::transition_angle(angle, inertial, 1e3, 1.0)));
  EXPECT_DOUBLE_EQ(analysis::quasi_static_inertial(angle, inertial, 20.0), 1e-8);
  const double top = 2e-3 * std::exp(34.5 - 31.0); // the band [34, 35): its median near 34.5 deg
  EXPECT_NEAR(analysis::quasi_static_inertial(angle, inertial, 35.0), top, 0.01 * top);
}
