// Meso quantities of grain loops (thesis chapter 3) against exact results: disc-polygon areas,
// the porosity of a lattice triangle, partitions that add up (kinetic 3.12, elastic 3.16,
// slip 3.17, grain-averaged stress 3.38), the meso-strain of an affine field (3.26) and the
// network-boundary strain of a box, rattlers inside a loop (3.8, 3.10).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "analysis/domain_stats.hpp"
#include "analysis/geometry.hpp"
#include "analysis/grain_stress.hpp"
#include "analysis/lifespan.hpp"
#include "analysis/meso.hpp"
#include "analysis/meso_map.hpp"
#include "analysis/slope.hpp"
#include "dem/contacts.hpp"
#include "dem/packing.hpp"
#include "tests/lattice_fixture.hpp"

using namespace mesogran;
using analysis::Tensor2;
using test_fixtures::Lattice;
constexpr double kPi = 3.14159265358979323846;

TEST(MesoGeometry, DiscPolygonAreasAreExact) {
  const double sx[4] = {0, 1, 1, 0}, sy[4] = {0, 0, 1, 1}, r = 0.2;
  EXPECT_NEAR(analysis::disc_polygon_area(0.5, 0.5, r, sx, sy, 4), kPi * r * r, 1e-15);
  EXPECT_NEAR(analysis::disc_polygon_area(0, 0, r, sx, sy, 4), kPi * r * r / 4, 1e-15);
  EXPECT_NEAR(analysis::disc_polygon_area(1, 0.5, r, sx, sy, 4), kPi * r * r / 2, 1e-15);
  EXPECT_EQ(analysis::disc_polygon_area(2, 2, r, sx, sy, 4), 0.0);
  // A disc cut by the bottom edge: the segment area of slope.hpp.
  for (double yc : {0.05, 0.15, -0.1, 0.0}) {
    const double exact = r * r * kPi - analysis::disc_area_below(r, yc, 0.0);
    EXPECT_NEAR(analysis::disc_polygon_area(0.5, yc, r, sx, sy, 4), exact, 1e-15) << yc;
  }
  // Cut by two edges at a corner: against a fine 1D quadrature of the chord lengths.
  const double cx = 0.1, cy = 0.05, rr = 0.15;
  double q = 0;
  const int N = 2000000;
  for (int a = 0; a < N; ++a) {
    const double x = cx - rr + 2 * rr * (a + 0.5) / N;
    if (x < 0) continue;
    const double h = std::sqrt(std::max(0.0, rr * rr - (x - cx) * (x - cx)));
    q += std::max(0.0, cy + h - std::max(0.0, cy - h)) * 2 * rr / N;
  }
  EXPECT_NEAR(analysis::disc_polygon_area(cx, cy, rr, sx, sy, 4), q, 1e-6 * kPi * rr * rr);
  // The disc of a vertex of an equilateral triangle: its 60 degree sector.
  const double tx[3] = {0, 2, 1}, ty[3] = {0, 0, std::sqrt(3.0)};
  EXPECT_NEAR(analysis::disc_polygon_area(0, 0, 0.9, tx, ty, 3), kPi * 0.81 / 6, 1e-15);
  EXPECT_NEAR(analysis::disc_polygon_area_at_vertex(0, 0.9, tx, ty, 3), kPi * 0.81 / 6, 1e-15);
}

// The interior angles of the disc areas: atan2_fast against libm over all quadrants and
// magnitudes, the axes and signed zeros included.
TEST(MesoGeometry, FastAtan2MatchesLibm) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> e(-30.0, 30.0);
  double worst = 0;
  for (int k = 0; k < 1000000; ++k) {
    const double s = std::pow(10.0, e(rng) / 10);
    const double y = n(rng) * s, x = n(rng) * s;
    worst = std::max(worst, std::fabs(analysis::atan2_fast(y, x) - std::atan2(y, x)));
  }
  for (double y : {0.0, -0.0, 1.0, -1.0})
    for (double x : {0.0, -0.0, 1.0, -1.0})
      worst = std::max(worst, std::fabs(analysis::atan2_fast(y, x) - std::atan2(y, x)));
  std::printf("atan2_fast: largest difference from libm over 1e6 pairs %.3e rad\n", worst);
  EXPECT_LT(worst, 1e-15);
}

// The vertex-centred fast path agrees with the general area on star-shaped random polygons
// whose discs are cut by other sides, and on a polygon that meets its centre twice.
TEST(MesoGeometry, VertexCentredDiscAreaMatchesTheGeneralOne) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int cut = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const std::size_t n = 3 + static_cast<std::size_t>(u(rng) * 6);
    std::vector<double> x(n), y(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double a = 2 * kPi * (static_cast<double>(k) + 0.8 * u(rng)) / static_cast<double>(n);
      const double rho = 0.5 + u(rng);
      x[k] = rho * std::cos(a), y[k] = rho * std::sin(a);
    }
    const std::size_t k = trial % n;
    const double r = 0.2 + 1.2 * u(rng);
    const double general = analysis::disc_polygon_area(x[k], y[k], r, x.data(), y.data(), n);
    const double fast = analysis::disc_polygon_area_at_vertex(k, r, x.data(), y.data(), n);
    ASSERT_NEAR(fast, general, 1e-13) << trial;
    const std::size_t k0 = (k + n - 1) % n, k1 = (k + 1) % n;
    double th = std::atan2((x[k1] - x[k]) * (y[k0] - y[k]) - (y[k1] - y[k]) * (x[k0] - x[k]),
                           (x[k1] - x[k]) * (x[k0] - x[k]) + (y[k1] - y[k]) * (y[k0] - y[k]));
    if (th < 0) th += 2 * kPi;
    cut += std::fabs(general - 0.5 * r * r * th) > 1e-9 ? 1 : 0; // another side cuts the disc
  }
  std::printf("2000 random polygons: %d discs cut by a side not their own\n", cut);
  EXPECT_GT(cut, 200);
  // A bow-tie walk through the same point twice (a member met twice): the general case.
  const double bx[6] = {0, 1, 1, 0, -1, -1}, by[6] = {0, -0.5, 0.5, 0, 0.5, -0.5};
  EXPECT_NEAR(analysis::disc_polygon_area_at_vertex(0, 0.3, bx, by, 6),
              analysis::disc_polygon_area(0, 0, 0.3, bx, by, 6), 1e-15);
}

TEST(MesoQuantities, LatticeTrianglePorosityAndPartitions) {
  Lattice lat;
  auto& sim = lat.sim;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t i = 0; i < sim.grains.size(); ++i) {
    sim.grains.vx[i] = 0.01 * u(rng);
    sim.grains.vy[i] = 0.01 * u(rng);
    sim.grains.w[i] = 5 * u(rng);
  }
  for (double& s : sim.pairs.slip)
    s = 1e-6 * (1 + u(rng));
  const auto c = dem::active_contacts(sim);
  const auto st = analysis::meso_state(sim, c, 0.0);
  const auto& m = st.m;
  ASSERT_EQ(m.size(), 96u);
  // Each L3: three 60 degree sectors of solid (3.7), no rattler: real = effective.
  const double tri = 0.25 * std::sqrt(3.0) * lat.a * lat.a;
  const double expected = 1 - 0.5 * kPi * lat.r * lat.r / tri;
  double ek_part = 0, ek = 0, ee_part = 0, ee = 0, slip = 0, area = 0;
  Tensor2 weighted = Tensor2::Zero();
  for (std::size_t l = 0; l < m.size(); ++l) {
    EXPECT_NEAR(m.porosity_real[l], expected, 1e-12);
    EXPECT_EQ(m.porosity_real[l], m.porosity_eff[l]);
    ek_part += m.ek_part_real[l];
    ee_part += m.ee_part[l];
    weighted += m.area[l] * sim.thickness * m.sigma_grain[l];
    area += m.area[l];
  }
  EXPECT_NEAR(analysis::weighted_porosity(m, analysis::Domain::all()), expected, 1e-12); // (4.3)
  for (std::size_t i = 0; i < sim.grains.size(); ++i) {
    const auto& g = sim.grains;
    ek += 0.5 * (g.m[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i]) + g.J[i] * g.w[i] * g.w[i]);
  }
  for (std::size_t k = 0; k < c.size(); ++k) {
    ee += 0.5 * c.fn[k] * c.fn[k] / c.kn[k] + 0.5 * c.ft[k] * c.ft[k] / c.kt[k];
    slip += c.slip[k];
  }
  EXPECT_NEAR(ek_part, ek, 1e-12 * ek);              // (3.12) partitions the kinetic energy
  EXPECT_NEAR(ee_part, ee, 1e-12 * ee);              // (3.16) partitions the elastic energy
  EXPECT_NEAR(st.slip_in_loops, slip, 1e-12 * slip); // slip shares partition (3.17)
  EXPECT_NEAR(area, sim.cell.area(), 1e-12 * area);
  // (3.38): the area-weighted grain-averaged meso-stress is the Love-Weber stress.
  Tensor2 lw = Tensor2::Zero();
  for (const auto& M : analysis::grain_stress_moments(sim, c))
    lw += 0.5 * (M + M.transpose());
  EXPECT_LT((weighted - lw).norm(), 1e-12 * lw.norm());
  EXPECT_LT((st.macro_stress * sim.cell.area() * sim.thickness - lw).norm(), 1e-12 * lw.norm());
}

namespace {
// The state sim with every grain and the periodic cell moved by the displacement gradient G.
dem::Simulation affinely_deformed(const dem::Simulation& sim, const Tensor2& G) {
  dem::Simulation b = sim;
  for (std::size_t i = 0; i < b.grains.size(); ++i) {
    const Eigen::Vector2d x(b.grains.x[i], b.grains.y[i]);
    const Eigen::Vector2d y = x + G * (x - sim.cell.origin);
    b.grains.x[i] = y.x(), b.grains.y[i] = y.y();
  }
  b.cell.h = (Tensor2::Identity() + G) * sim.cell.h;
  return b;
}
} // namespace

TEST(MesoQuantities, AffineIncrementGivesTheCellStrainInEveryLoop) {
  Lattice lat;
  auto& sim = lat.sim;
  const auto st = analysis::meso_state(sim, dem::active_contacts(sim), 0.0);
  Tensor2 G;
  G << -2e-4, 3e-5, 1e-5, -1e-4; // small affine displacement gradient
  const dem::Simulation b = affinely_deformed(sim, G);
  const auto inc = analysis::meso_increment(st, b, dem::active_contacts(b));
  const Tensor2 expected = -0.5 * (G + G.transpose()); // compression positive
  double w2 = 0, area = 0;
  Tensor2 dsig = Tensor2::Zero();
  for (std::size_t l = 0; l < inc.deps.size(); ++l) {
    EXPECT_LT((inc.deps[l] - expected).norm(), 1e-9 * expected.norm()) << l;
    w2 += st.m.area[l] * inc.w2_grain[l];
    dsig += st.m.area[l] * inc.dsig_grain[l];
    area += st.m.area[l];
  }
  EXPECT_LT((inc.macro_deps - expected).norm(), 1e-9 * expected.norm());
  EXPECT_GT(inc.w2_macro, 0); // compressing a stable lattice: positive second-order work
  // The loops' stress increments (3.39, domains of the first state) add up to the change of
  // the Love-Weber sum over the first state's volume; the macro stress divides by the current
  // volume, so the two W2 differ by the volume change term.
  Tensor2 lw_a = Tensor2::Zero(), lw_b = Tensor2::Zero();
  for (const auto& M : analysis::grain_stress_moments(sim, dem::active_contacts(sim)))
    lw_a += 0.5 * (M + M.transpose());
  for (const auto& M : analysis::grain_stress_moments(b, dem::active_contacts(b)))
    lw_b += 0.5 * (M + M.transpose());
  const Tensor2 fixed = (lw_b - lw_a) / (sim.cell.area() * sim.thickness);
  EXPECT_LT((dsig / area - fixed).norm(), 1e-12 * fixed.norm());
  EXPECT_NEAR(w2 / area, analysis::contract(fixed, expected), 1e-9 * std::fabs(w2 / area));
  EXPECT_NEAR(w2 / area, inc.w2_macro, 0.05 * inc.w2_macro);
  std::printf("affine lattice: W2 macro %.6e Pa, weighted grain-averaged %.6e Pa\n", inc.w2_macro,
              w2 / area);
}

// Over a large interval the loops need not survive: meso_strain follows their vertices, and
// (3.26) integrates a linear field exactly, so a 5 % affine strain is recovered in every loop.
TEST(MesoQuantities, IntervalMesoStrainOfALargeAffineDeformation) {
  Lattice lat;
  auto& sim = lat.sim;
  const auto st = analysis::meso_state(sim, dem::active_contacts(sim), 0.0);
  Tensor2 G;
  G << -0.05, 0.02, 0.01, 0.03;
  const dem::Simulation b = affinely_deformed(sim, G);
  const auto eps = analysis::meso_strain(st, b);
  ASSERT_EQ(eps.size(), st.loops.loops.size());
  const Tensor2 expected = -0.5 * (G + G.transpose());
  for (std::size_t l = 0; l < eps.size(); ++l)
    EXPECT_LT((eps[l] - expected).norm(), 1e-9 * expected.norm()) << l;
}

// The interval maps (4.1, 4.2) on the same affine field: the deviatoric rate of every loop is
// the deviator of the imposed strain over the loading change; the weights of (4.2) cover the
// solid of each loop (they sum to 1 - its real porosity), so grains of equal kinetic energy
// give each loop that energy times its solid fraction.
TEST(MesoQuantities, IntervalMapsOfAnAffineDeformation) {
  Lattice lat;
  auto& sim = lat.sim;
  const auto st = analysis::meso_state(sim, dem::active_contacts(sim), 0.0);
  Tensor2 G;
  G << -0.05, 0.02, 0.01, 0.03;
  const dem::Simulation b = affinely_deformed(sim, G);
  const auto w = analysis::map_weights(st, sim);
  std::vector<double> ek_sum;
  const std::vector<double> ek(sim.grains.size(), 2e-6);
  for (int k = 0; k < 4; ++k)
    analysis::add_kinetic_by_id(sim, ek, ek_sum);
  const auto map = analysis::interval_map(st, b, 0.5, w, ek_sum, 4);
  const double dev = analysis::deviator(-0.5 * (G + G.transpose()));
  for (std::size_t l = 0; l < st.loops.loops.size(); ++l) {
    double sum = 0;
    for (std::size_t v = st.loops.vertex_first[l]; v < st.loops.vertex_first[l + 1]; ++v)
      sum += w[v];
    EXPECT_NEAR(sum, 1 - st.m.porosity_real[l], 1e-12) << l;
    EXPECT_NEAR(map.deviatoric_rate[l], dev / 0.5, 1e-8 * dev) << l;
    EXPECT_NEAR(map.kinetic[l], 2e-6 * sum, 1e-18) << l;
  }
}

// Lifespans (thesis Fig. 5.9): formation and disappearance of the loops alive at a reference.
TEST(MesoEvolution, LoopLifeTablesRecordFormationAndDisappearance) {
  auto set = [](std::vector<std::uint64_t> keys) {
    analysis::LoopSet s;
    for (auto k : keys) {
      analysis::GrainLoop L;
      L.key = k;
      s.loops.push_back(L);
    }
    return s;
  };
  analysis::LoopLifeTracker life({1.0, 5.0});
  life.update(0.0, set({1, 2}));
  life.update(1.0, set({1, 2, 3}));
  life.update(2.0, set({2, 3})); // 1 disappears
  life.update(3.0, set({2, 1})); // 3 disappears; 1 is a new loop with the same grains
  const auto& t = life.tables();
  ASSERT_TRUE(t[0].taken);
  EXPECT_FALSE(t[1].taken); // the run never reached 5
  ASSERT_EQ(t[0].birth.size(), 3u);
  EXPECT_EQ(t[0].birth, (std::vector<double>{0.0, 0.0, 1.0}));
  EXPECT_EQ(t[0].death[0], 2.0);
  EXPECT_TRUE(std::isnan(t[0].death[1])); // alive at the end
  EXPECT_EQ(t[0].death[2], 3.0);
  EXPECT_EQ(life.birth(1), 3.0);
  EXPECT_EQ(analysis::histogram(t[0].birth, 0.0, 4.0, 4), (std::vector<double>{2, 1, 0, 0}));
}

TEST(MesoQuantities, BoxMesoStrainIsTheStrainOfTheNetworkBoundary) {
  dem::Simulation sim;
  dem::CloudSpec spec;
  spec.count = 300;
  dem::make_dense_box(sim, spec, 1e5);
  sim.advance(true);
  const auto st = analysis::meso_state(sim, dem::active_contacts(sim), 0.0);
  const double W = sim.extent(0), H = sim.extent(1);
  ASSERT_NEAR(st.loops.enclosed_area, W * H, 1e-9 * W * H);
  // Any displacement of the grains, walls moved apart/together: the loops' strains add up
  // to the strain of the box they tile (interior sides cancel exactly).
  dem::Simulation b = sim;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t i = 0; i < b.grains.size(); ++i) {
    b.grains.x[i] += 1e-6 * u(rng);
    b.grains.y[i] += 1e-6 * u(rng);
  }
  const double dw[4] = {2e-6, -1e-6, 3e-6, -4e-6};
  for (std::size_t w = 0; w < b.walls.size(); ++w)
    b.walls[w].position += dw[w];
  const auto inc = analysis::meso_increment(st, b, dem::active_contacts(b));
  Tensor2 sum = Tensor2::Zero();
  for (std::size_t l = 0; l < inc.deps.size(); ++l)
    sum += st.m.area[l] * inc.deps[l];
  sum /= W * H;
  // The network's boundary, built here from the wall contacts of the first state: the wall
  // points of each wall in counterclockwise order between the box corners; a wall point moves
  // with its wall across it and with its grain along it, a corner with both walls (the
  // interpolation 3.26 uses along the sides).
  const auto ca = dem::active_contacts(sim);
  std::vector<Eigen::Vector2d> poly, disp;
  int wall_of[2][2]; // [axis][side > 0]
  for (std::size_t w = 0; w < sim.walls.size(); ++w)
    wall_of[sim.walls[w].axis][sim.walls[w].side > 0] = static_cast<int>(w);
  auto pos = [&](int axis, bool low) {
    return sim.walls[static_cast<std::size_t>(wall_of[axis][low])].position;
  };
  auto move = [&](int axis, bool low) { return dw[wall_of[axis][low]]; };
  // Sides in ccw order: bottom (y low), right (x high), top (y high), left (x low).
  const int side_axis[4] = {1, 0, 1, 0};
  const bool side_low[4] = {true, false, false, true};
  for (int sd = 0; sd < 4; ++sd) {
    const int ax = side_axis[sd], other = 1 - ax;
    const bool low = side_low[sd];
    const bool forward = (sd == 0 || sd == 1); // along +other on bottom/right
    // Start corner of this side.
    const bool c_low_other = forward;
    Eigen::Vector2d corner, cd;
    corner[ax] = pos(ax, low), corner[other] = pos(other, c_low_other);
    cd[ax] = move(ax, low), cd[other] = move(other, c_low_other);
    poly.push_back(corner);
    disp.push_back(cd);
    std::vector<std::pair<double, std::size_t>> t; // along the wall, grain
    const int w = wall_of[ax][low];
    for (std::size_t k = 0; k < ca.size(); ++k)
      if (ca.j[k] == -1 - w) {
        const std::size_t i = ca.i[k];
        t.emplace_back(other == 0 ? sim.grains.x[i] : sim.grains.y[i], i);
      }
    std::sort(t.begin(), t.end());
    if (!forward) std::reverse(t.begin(), t.end());
    for (const auto& [v, i] : t) {
      Eigen::Vector2d p, d = Eigen::Vector2d::Zero();
      p[ax] = pos(ax, low), p[other] = v;
      d[ax] = move(ax, low);
      d[other] = other == 0 ? b.grains.x[i] - sim.grains.x[i] : b.grains.y[i] - sim.grains.y[i];
      poly.push_back(p);
      disp.push_back(d);
    }
  }
  Tensor2 box = Tensor2::Zero();
  double box_area = 0;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const std::size_t k1 = (k + 1) % poly.size();
    const Eigen::Vector2d e = poly[k1] - poly[k], nrm(e.y(), -e.x());
    box += 0.5 * (disp[k] + disp[k1]) * nrm.transpose();
    box_area += 0.5 * (poly[k].x() * poly[k1].y() - poly[k1].x() * poly[k].y());
  }
  ASSERT_NEAR(box_area, W * H, 1e-12 * W * H);
  box = (-0.5 * (box + box.transpose()) / box_area).eval();
  EXPECT_LT((sum - box).norm(), 1e-9 * box.norm()) << sum << "\n\n" << box;
  std::printf("box: area-weighted meso-strain %.9e %.9e %.9e, boundary strain %.9e %.9e %.9e\n",
              sum(0, 0), sum(1, 1), sum(0, 1), box(0, 0), box(1, 1), box(0, 1));
}

TEST(MesoQuantities, RattlerInsideAVacancyCountsOnlyInTheEffectivePorosity) {
  Lattice lat;
  auto& sim = lat.sim;
  sim.grains.r[3 * 8 + 4] = 0.3 * lat.r;
  sim.grains.update_masses(3000, dem::MassModel::kSphere, 1.0);
  sim.grains.vx[3 * 8 + 4] = 0.1;
  sim.initialize(1.0);
  const auto st = analysis::meso_state(sim, dem::active_contacts(sim), 0.0);
  int found = 0;
  for (std::size_t l = 0; l < st.m.size(); ++l) {
    if (st.loops.loops[l].order != 6) continue;
    ++found;
    EXPECT_EQ(st.m.rattlers[l], 1);
    const double ar = kPi * 0.09 * lat.r * lat.r;
    EXPECT_NEAR(st.m.porosity_real[l] - st.m.porosity_eff[l], ar / st.m.area[l], 1e-12);
    EXPECT_GT(st.m.ek_struct_eff[l], st.m.ek_struct_real[l]); // (3.10) adds the rattler
  }
  EXPECT_EQ(found, 1);
}

TEST(MesoQuantities, GrainAveragedMesoStressAddsUpToLoveWeberInAStaticPeriodicPacking) {
  dem::Simulation sim;
  dem::CloudSpec spec;
  spec.count = 400;
  dem::make_periodic_packing(sim, spec, 1e5);
  sim.advance(true);
  const auto c = dem::active_contacts(sim);
  const auto st = analysis::meso_state(sim, c, 0.0);
  Tensor2 weighted = Tensor2::Zero(), kept = Tensor2::Zero(), all = Tensor2::Zero();
  double area = 0;
  for (std::size_t l = 0; l < st.m.size(); ++l) {
    weighted += st.m.area[l] * st.m.sigma_grain[l];
    area += st.m.area[l];
  }
  const auto M = analysis::grain_stress_moments(sim, c);
  std::vector<char> rattler(sim.grains.size(), 0);
  for (auto id : st.loops.rattler_ids)
    for (std::size_t i = 0; i < sim.grains.size(); ++i)
      if (sim.grains.id[i] == id) rattler[i] = 1;
  for (std::size_t i = 0; i < M.size(); ++i) {
    const Tensor2 s = 0.5 * (M[i] + M[i].transpose());
    all += s;
    if (!rattler[i]) kept += s;
  }
  const double V = sim.cell.area() * sim.thickness;
  EXPECT_NEAR(area, sim.cell.area(), 1e-12 * area); // the loops tile the torus
  // (3.38) exactly over the grains of the network; the rattlers' own contacts (a single one
  // each, in equilibrium only up to the packing's unbalanced force) are what is left out.
  EXPECT_LT((weighted * sim.thickness - kept).norm(), 1e-12 * kept.norm());
  EXPECT_LT((weighted * sim.thickness - all).norm(), 1e-3 * all.norm());
  std::printf("periodic packing: %zu loops, %ld rattlers; p meso %.6f Pa, Love-Weber %.6f Pa\n",
              st.m.size(), st.loops.rattlers, 0.5 * weighted.trace() / area, 0.5 * all.trace() / V);
}

namespace {
// Weighted sums of the partition forms of (3.42) and (3.41) over the loops, N m, against the
// Love-Weber sum of every contact of the packing (what no loop took reported apart).
void expect_partition_stresses_add_up(const dem::Simulation& sim, const char* what) {
  const auto c = dem::active_contacts(sim);
  const auto st = analysis::meso_state(sim, c, 0.0);
  Tensor2 weber = Tensor2::Zero(), bagi = Tensor2::Zero(), grain = Tensor2::Zero();
  double area = 0;
  for (std::size_t l = 0; l < st.m.size(); ++l) {
    weber += st.m.area[l] * sim.thickness * st.m.sigma_weber_part[l];
    bagi += st.m.area[l] * sim.thickness * st.m.sigma_bagi_part[l];
    grain += st.m.area[l] * sim.thickness * st.m.sigma_grain[l];
    area += st.m.area[l];
  }
  Tensor2 all = Tensor2::Zero();
  for (const auto& M : analysis::grain_stress_moments(sim, c))
    all += 0.5 * (M + M.transpose());
  const double tol = 1e-12 * all.norm();
  EXPECT_LT((st.moment_sum - all).norm(), tol);
  EXPECT_LT((weber + st.weber_unassigned - all).norm(), tol) << what;
  EXPECT_LT((bagi + st.bagi_unassigned - all).norm(), tol) << what;
  // Nothing is left out here: every contact bounds a loop or touches a placed rattler.
  EXPECT_LT(st.weber_unassigned.norm(), tol) << what;
  EXPECT_LT(st.bagi_unassigned.norm(), tol) << what;
  // The thesis's structural forms, weighted by |V^struct|, count contacts and grains several
  // times: what the partition weights correct.
  Tensor2 weber_struct = Tensor2::Zero(), bagi_struct = Tensor2::Zero();
  double vs = 0;
  for (std::size_t l = 0; l < st.m.size(); ++l) {
    weber_struct += st.m.v_struct[l] * st.m.sigma_weber[l];
    bagi_struct += st.m.v_struct[l] * st.m.sigma_bagi[l];
    vs += st.m.v_struct[l];
  }
  const double p_all = 0.5 * all.trace() / (area * sim.thickness);
  std::printf("%s: %zu loops; p Love-Weber %.6g Pa; partition Weber %.6g, Bagi %.6g, grain %.6g; "
              "structural (|V^struct|-weighted) Weber %.4f x, Bagi %.4f x; sum V^struct / sum A "
              "= %.4f\n",
              what, st.m.size(), p_all, 0.5 * weber.trace() / (area * sim.thickness),
              0.5 * bagi.trace() / (area * sim.thickness),
              0.5 * grain.trace() / (area * sim.thickness), 0.5 * weber_struct.trace() / vs / p_all,
              0.5 * bagi_struct.trace() / vs / p_all, vs / area);
}
} // namespace

TEST(MesoQuantities, PartitionWeberAndBagiStressesAddUpToLoveWeberInABox) {
  dem::Simulation sim;
  dem::CloudSpec spec;
  spec.count = 300;
  dem::make_dense_box(sim, spec, 1e5);
  sim.advance(true);
  expect_partition_stresses_add_up(sim, "box");
}

TEST(MesoQuantities, PartitionWeberAndBagiStressesAddUpToLoveWeberInAPeriodicCell) {
  dem::Simulation sim;
  dem::CloudSpec spec;
  spec.count = 400;
  dem::make_periodic_packing(sim, spec, 1e5);
  sim.advance(true);
  expect_partition_stresses_add_up(sim, "periodic");
  // The cell: the loops tile it, so the weighted averages are its macro stress.
  const auto c = dem::active_contacts(sim);
  const auto st = analysis::meso_state(sim, c, 0.0);
  Tensor2 weber = Tensor2::Zero();
  for (std::size_t l = 0; l < st.m.size(); ++l)
    weber += st.m.area[l] * st.m.sigma_weber_part[l];
  EXPECT_LT((weber / sim.cell.area() - st.macro_stress).norm(), 1e-12 * st.macro_stress.norm());
}

// (3.23) at rest: no motion, no change of force, no residue; and a rigid rotation of every
// grain about its own centre (theta only) with unchanged forces gives none either.
TEST(MesoQuantities, ResidueVanishesWithoutChange) {
  dem::Simulation sim;
  dem::CloudSpec spec;
  spec.count = 300;
  dem::make_dense_box(sim, spec, 1e5);
  sim.advance(true);
  const auto st = analysis::meso_state(sim, dem::active_contacts(sim), 0.0);
  dem::Simulation b = sim;
  for (auto& th : b.grains.theta)
    th += 1e-3;
  const auto inc = analysis::meso_increment(st, b, dem::active_contacts(b));
  for (std::size_t l = 0; l < inc.residue_weber.size(); ++l) {
    ASSERT_NEAR(inc.residue_weber[l], 0.0, 1e-20);
    ASSERT_NEAR(inc.residue_bagi[l], 0.0, 1e-20);
    ASSERT_NEAR(inc.w2_weber_part[l], 0.0, 1e-20);
  }
}
