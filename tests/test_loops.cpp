// Grain loops (thesis §2.3.1, Fig. 2.8) against exact results: a hexagonal lattice gives only
// L3 and a square lattice only L4 (on the torus: 2N and N loops tiling the cell), Euler's
// relation loops = edges - nodes + components in a wall box, the loop areas tile the box
// exactly, and rattlers and dangling chains are pruned.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/evolution.hpp"
#include "analysis/loops.hpp"
#include "dem/contacts.hpp"
#include "dem/packing.hpp"

using namespace mesogran;

namespace {
// Loops of the lattice as built (no step: the grains stay where they were put).
analysis::LoopSet loops_of(dem::Simulation& sim) {
  sim.initialize(1.0);
  return analysis::find_loops(sim, dem::active_contacts(sim));
}
} // namespace

TEST(GrainLoops, HexagonalLatticeHasOnlyL3) {
  dem::Simulation sim;
  const double r = 1e-3;
  dem::make_hex_lattice(sim, 8, 6, r, 1.99 * r, 3000, dem::MassModel::kSphere);
  const auto L = loops_of(sim);
  EXPECT_EQ(L.rattlers, 0);
  EXPECT_EQ(L.count[0], 2 * 48);
  EXPECT_EQ(L.count[1] + L.count[2] + L.count[3], 0);
  EXPECT_NEAR(L.enclosed_area, sim.cell.area(), 1e-12 * sim.cell.area());
  EXPECT_EQ(L.edges, 3 * 48);
}

TEST(GrainLoops, SquareLatticeHasOnlyL4) {
  dem::Simulation sim;
  const double r = 1e-3, a = 1.99 * r;
  sim.cell.periodic_x = sim.cell.periodic_y = true;
  sim.cell.h << 7 * a, 0.0, 0.0, 5 * a;
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 7; ++i)
      sim.grains.add((i + 0.5) * a, (j + 0.5) * a, r, 3000, dem::MassModel::kSphere, 1.0);
  const auto L = loops_of(sim);
  EXPECT_EQ(L.count[1], 35);
  EXPECT_EQ(L.count[0] + L.count[2] + L.count[3], 0);
  EXPECT_NEAR(L.enclosed_area, sim.cell.area(), 1e-12 * sim.cell.area());
  for (const auto& loop : L.loops)
    EXPECT_NEAR(loop.area, a * a, 1e-12 * a * a);
}

TEST(GrainLoops, BoxPackingSatisfiesEulerAndTilesTheBox) {
  dem::Simulation sim;
  dem::CloudSpec spec;
  spec.count = 300;
  dem::add_box_walls(sim, dem::make_growth_cloud(sim, spec, 0.2), 0.0);
  sim.law.friction = 0.5;
  sim.local_damping = 0.3;
  sim.initialize();
  dem::grow_radii(sim, spec.density, spec.mass_model, 1e5, 0.02, 1e-4, 200000);
  sim.advance(true);
  const auto L = analysis::find_loops(sim, dem::active_contacts(sim));
  std::printf("%zu loops (L3 %ld, L4 %ld, L5 %ld, L6+ %ld), %ld rattlers, V %ld E %ld C %ld\n",
              L.loops.size(), L.count[0], L.count[1], L.count[2], L.count[3], L.rattlers, L.nodes,
              L.edges, L.components);
  EXPECT_EQ(static_cast<long>(L.loops.size()), L.edges - L.nodes + L.components); // Euler
  EXPECT_EQ(L.components, 1);
  EXPECT_GT(L.count[0], 0);
  const double box = sim.extent(0) * sim.extent(1);
  EXPECT_NEAR(L.enclosed_area, box, 1e-9 * box); // the wall chains close the network
  for (const auto& loop : L.loops) {
    EXPECT_GT(loop.area, 0);
    EXPECT_GE(loop.order, 3);
  }
  int with_walls = 0;
  for (const auto& loop : L.loops)
    with_walls += loop.walls > 0;
  EXPECT_GT(with_walls, 0); // walls take part (Fig. 2.8b)
}

TEST(GrainLoops, RattlersAndDanglingChainsArePruned) {
  {
    // A vacancy in the hexagonal lattice: its grain shrunk to a rattler, six L3 become one L6.
    dem::Simulation sim;
    const double r = 1e-3;
    dem::make_hex_lattice(sim, 8, 6, r, 1.99 * r, 3000, dem::MassModel::kSphere);
    sim.grains.r[3 * 8 + 4] = 0.3 * r;
    sim.grains.update_masses(3000, dem::MassModel::kSphere, 1.0);
    const auto L = loops_of(sim);
    EXPECT_EQ(L.rattlers, 1);
    EXPECT_EQ(L.count[0], 2 * 48 - 6);
    EXPECT_EQ(L.count[3], 1);
    EXPECT_NEAR(L.enclosed_area, sim.cell.area(), 1e-12 * sim.cell.area());
  }
  {
    // A triangle with a chain of three grains hanging from one corner: one L3, three pruned.
    dem::Simulation sim;
    const double r = 1e-3, d = 1.99 * r;
    const double xy[6][2] = {{0, 0},  {d, 0},      {0.5 * d, 0.5 * std::sqrt(3.0) * d},
                             {-d, 0}, {-2 * d, 0}, {-3 * d, 0}};
    for (const auto& p : xy)
      sim.grains.add(p[0], p[1], r, 3000, dem::MassModel::kSphere, 1.0);
    const auto L = loops_of(sim);
    EXPECT_EQ(L.rattlers, 3);
    ASSERT_EQ(L.loops.size(), 1u);
    EXPECT_EQ(L.loops[0].order, 3);
    EXPECT_NEAR(L.loops[0].area, 0.25 * std::sqrt(3.0) * d * d, 1e-15);
    EXPECT_EQ(static_cast<long>(L.loops.size()), L.edges - L.nodes + L.components);
  }
}

TEST(GrainLoops, PeriodicLayerOnAWallFollowsEulerOnTheCylinder) {
  // A layer deposited on a frictional bottom wall, periodic in x. The network wraps around the
  // cylinder; with the wall chain closing the bottom, the faces that are not loops are the two
  // that wind around (the wall's outside and the free surface's), so loops = E - V + C - 1.
  dem::Simulation sim;
  sim.thickness = 0.01;
  const double r = 4e-3, W = 40 * 2 * r;
  sim.cell.periodic_x = true;
  sim.cell.h << W, 0.0, 0.0, 1.0;
  dem::Wall bottom;
  bottom.name = "bottom";
  bottom.axis = 1;
  bottom.side = +1;
  bottom.position = 0;
  bottom.friction = 0.7;
  sim.walls.push_back(bottom);
  for (int row = 0; row < 8; ++row)
    for (int k = 0; k < 35; ++k)
      sim.grains.add((k + 0.3 * (row % 2) + 0.5) * W / 35, 1.2 * r + row * 2.4 * r,
                     r * (0.75 + 0.25 * ((k * 7 + row * 3) % 5) / 4.0), 3000,
                     dem::MassModel::kSphere, 0.01);
  sim.gravity.magnitude = 9.81;
  sim.law.friction = 0.5;
  sim.local_damping = 0.3;
  sim.initialize();
  for (int s = 0; s < 60000; ++s)
    sim.advance();
  const auto L = analysis::find_loops(sim, dem::active_contacts(sim));
  std::printf("%zu loops (L3 %ld, L4 %ld, L5 %ld, L6+ %ld), %ld rattlers, V %ld E %ld C %ld\n",
              L.loops.size(), L.count[0], L.count[1], L.count[2], L.count[3], L.rattlers, L.nodes,
              L.edges, L.components);
  ASSERT_EQ(L.components, 1);
  EXPECT_EQ(static_cast<long>(L.loops.size()), L.edges - L.nodes + L.components - 1);
  int with_wall = 0;
  for (const auto& loop : L.loops) {
    EXPECT_GT(loop.area, 0);
    EXPECT_LT(loop.area, 0.5 * W * W); // no face winding around the cell
    with_wall += loop.walls;
  }
  EXPECT_GT(with_wall, 0);
}

TEST(MesoEvolution, VacancyLosesSixL3AndGainsOneL6) {
  // Loss and gain (2.32, 2.33) and surviving rate (2.34) between a perfect hexagonal lattice
  // and the same lattice with one grain shrunk to a rattler; identities follow grain sets, so
  // the loops away from the vacancy survive although the list order changes.
  dem::Simulation a, b;
  const double r = 1e-3;
  dem::make_hex_lattice(a, 8, 6, r, 1.99 * r, 3000, dem::MassModel::kSphere);
  dem::make_hex_lattice(b, 8, 6, r, 1.99 * r, 3000, dem::MassModel::kSphere);
  b.grains.r[3 * 8 + 4] = 0.3 * r;
  b.grains.update_masses(3000, dem::MassModel::kSphere, 1.0);
  const auto sa = analysis::meso_set(loops_of(a)), sb = analysis::meso_set(loops_of(b));
  const auto e = analysis::relative_evolution(sa, sb, sa);
  EXPECT_DOUBLE_EQ(e.loss[analysis::kL3], 6.0 / 96.0);
  EXPECT_DOUBLE_EQ(e.gain[analysis::kL3], 0.0);
  EXPECT_EQ(sb.keys[analysis::kL6plus].size(), 1u);
  EXPECT_EQ(sb.keys[analysis::kRattler].size(), 1u);
  const auto back = analysis::relative_evolution(sb, sa, sa);
  EXPECT_DOUBLE_EQ(back.gain[analysis::kL3], 6.0 / 96.0);
  EXPECT_DOUBLE_EQ(analysis::surviving_rate(sa, sb)[analysis::kL3], 90.0 / 96.0);
  EXPECT_DOUBLE_EQ(analysis::surviving_rate(sa, sa)[analysis::kL3], 1.0);
  const auto same = analysis::relative_evolution(sa, sa, sa);
  for (int m = 0; m < analysis::kMesoKinds; ++m)
    EXPECT_EQ(same.loss[static_cast<std::size_t>(m)] + same.gain[static_cast<std::size_t>(m)], 0.0);
}
