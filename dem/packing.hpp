// Sample generation: random loose clouds, lattices, and the walls of a rectangular box.
#pragma once

#include <cstdint>

#include "dem/simulation.hpp"

namespace mesogran::dem {

struct CloudSpec {
  long count = 400;
  double mean_radius = 4e-3; // m
  double size_ratio = 2.0;   // Dmax / Dmin, radii uniform in [rmin, rmax]
  double aspect = 1.5;       // height / width of the box
  double gap = 0.05;         // clearance between grid sites, fraction of Dmax
  double density = 24000;    // kg/m^3 (thesis S2)
  MassModel mass_model = MassModel::kSphere;
  double thickness = 0.04; // m, out-of-plane thickness for stresses (and disc mass)
  std::uint64_t seed = 1;
};

struct Box {
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0; // m
};

// Adds non-overlapping grains on a jittered square grid, in a box of the requested aspect,
// sets sim.thickness; returns the box.
Box make_cloud(Simulation& sim, const CloudSpec& spec);

// The cloud of spec shrunk homothetically (positions, radii and box by one factor) so that
// radius growth to a packing of porosity expected_porosity restores the radii of spec
// (§4.1.1: grains start smaller than targeted). Returns the shrunk box.
Box make_growth_cloud(Simulation& sim, const CloudSpec& spec, double expected_porosity);

// Four frictionless walls named left, right, bottom, top on the box edges.
void add_box_walls(Simulation& sim, const Box& box, double wall_friction);

// Triangular (hexagonal) lattice of nx x ny equal grains of radius r at spacing a, for a
// fully periodic cell with edges (nx a, 0) and (0, ny a sqrt(3)/2); ny must be even.
void make_hex_lattice(Simulation& sim, int nx, int ny, double r, double a, double density,
                      MassModel model);

// Drives the four box walls in stress control to pressure p (Pa) until the wall stresses are
// within tolerance of p and the unbalanced force is below ufb, or max_steps pass.
// Returns the number of steps taken; throws NumericalError on blow-up.
long compress_isotropic(Simulation& sim, double p, double tolerance, double ufb, long max_steps);

// A dense box sample: the cloud of spec in four walls, compressed frictionless (damping 0.3,
// walls at up to 0.2 m/s) to pressure p within 1% and unbalanced force < 1e-3 (§4.1.1).
// Friction and damping are left at 0 and 0.3: set the test's values afterwards.
void make_dense_box(Simulation& sim, const CloudSpec& spec, double p);

// A cloud of spec turned into a fully periodic cell and compressed by the cell (strain-rate
// feedback on the mean Love-Weber stress) to pressure p, frictionless with strong damping,
// until within 2% of p with unbalanced force < 1e-3; the cell is then at rest (L = 0).
void make_periodic_packing(Simulation& sim, const CloudSpec& spec, double p);

// Axial compression of a box sample (§4.1.2): bottom wall fixed, top wall driven down at
// strain_rate * current height, lateral walls left as they are (stress-controlled after
// compress_isotropic). Returns the initial height.
double start_axial_compression(Simulation& sim, double strain_rate);

// Homothetic radius growth inside fixed walls to pressure p (thesis §4.1.1): every radius is
// multiplied each step by 1 + rate (1 - p_walls / p), rate capped at max_rate; masses follow.
// Stops when the wall stresses are within tolerance of p and the unbalanced force is below ufb.
// Returns the steps taken.
long grow_radii(Simulation& sim, double density, MassModel model, double p, double tolerance,
                double ufb, long max_steps, double max_rate = 2e-4);

} // namespace mesogran::dem
