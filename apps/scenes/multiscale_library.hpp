// The REV library of a multiscale run (issue 19, item 1): the seeds of REV/Library seeds,
// prepared isotropically at the confining pressure, or, for a slope with geostatic REVs, at a
// ladder of pressure levels p0 r^k that covers the slope's geostatic stress at the first
// gravity factor; every Gauss point then draws its sample among the seeds of the level nearest
// its own geostatic pressure. Collective: each rank prepares its share of the missing samples.
#pragma once

#include <mpi.h>

#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "apps/scenes/multiscale_input.hpp"
#include "coupling/rev_law.hpp"
#include "fem/geometry.hpp"

namespace mesogran::app {

struct RevLibrary {
  std::vector<dem::Simulation> samples; // level by level, the seeds of each in order
  std::vector<double> levels;           // preparation pressure of each level, Pa
  std::size_t seeds = 1;                // samples per level
  unsigned prepared = 0;                // made by this run (all ranks)
  // Geostatic: the slope, and p0 + factor g rho depth's terms (Pa, -, m/s^2, kg/m^3).
  std::optional<fem::SlopeGeometry> slope;
  double p0 = 0, factor = 0, gravity = 0, rho = 0;

  // The samples of level k.
  std::vector<dem::Simulation> level(std::size_t k) const;
  // The level of the overburden at x (geostatic_pressure), 0 for an isotropic library.
  std::size_t level_at(const dealii::Point<2>& x) const;
  // Each Gauss point's level for RevLaw::set_groups; null for an isotropic library.
  std::function<std::size_t(const fem::QuadraturePointKey&)> groups() const;
};

// The isotropic library (one level at in.spec.pressure), or the geostatic ladder for slope
// geometry geo: levels up to p0 + Start g rho (H + foundation depth), rho the bulk density of
// the first level's samples (collective).
RevLibrary prepare_library(const MultiscaleInput& in, const fem::SlopeGeometry* geo,
                           const std::string& dir, MPI_Comm comm);

// Geostatic mean pressure at point x of slope geo under gravity factor (isotropic, K0 = 1: the
// vertical overburden p0 + factor g rho (surface(x) - y), an equilibrium state under level
// ground, near one under the face), Pa.
double geostatic_pressure(const fem::SlopeGeometry& geo, double p0, double factor, double g,
                          double rho, const dealii::Point<2>& x);

// The level of lib nearest pressure p (in log).
std::size_t nearest_level(const RevLibrary& lib, double p);

// The Gauss points of law on each level, summed over ranks (collective).
std::vector<double> points_per_level(const RevLibrary& lib, const coupling::RevLaw& law,
                                     MPI_Comm comm);

// The samples at rest, each and as mean and standard deviation: porosity, p, q/p and the
// contact tangent's components (the REV scatter reported beside the results).
nlohmann::json library_report(const std::vector<dem::Simulation>& samples);

// The continuum's bulk density: grain mass over cell volume, the samples' mean, kg/m^3.
double library_density(const std::vector<dem::Simulation>& samples);

// Into the report: the seeds and files, the scatter at rest of each level and, for the
// geostatic ladder, each level's pressure and its Gauss points (counted over ranks by the
// caller: points_per_level).
void add_library_facts(nlohmann::json& facts, const MultiscaleInput& in, const std::string& dir,
                       const RevLibrary& lib, const std::vector<double>& points_per_level);

} // namespace mesogran::app
