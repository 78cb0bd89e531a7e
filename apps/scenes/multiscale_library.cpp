#include "apps/scenes/multiscale_library.hpp"

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cmath>

#include "base/error.hpp"
#include "coupling/rev.hpp"
#include "coupling/rev_library.hpp"

namespace mesogran::app {

namespace {

// The samples of the seeds of spec: each rank prepares its share of the missing ones (sample k
// on rank k mod ranks), then every rank reads them all. prepared: how many were made.
std::vector<dem::Simulation> prepared_seeds(const coupling::RevSampleSpec& spec, int seeds,
                                            const std::string& dir, MPI_Comm comm,
                                            unsigned& prepared) {
  const std::vector<coupling::RevSampleSpec> specs = coupling::library_specs(spec, seeds);
  const unsigned rank = dealii::Utilities::MPI::this_mpi_process(comm),
                 ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
  unsigned mine = 0;
  for (std::size_t k = rank; k < specs.size(); k += ranks) {
    bool made = false;
    coupling::load_or_prepare(specs[k], dir, &made);
    mine += made ? 1 : 0;
  }
  prepared += dealii::Utilities::MPI::sum(mine, comm);
  std::vector<dem::Simulation> samples;
  for (const coupling::RevSampleSpec& s : specs)
    samples.push_back(coupling::load_or_prepare(s, dir));
  return samples;
}

} // namespace

std::vector<dem::Simulation> RevLibrary::level(std::size_t k) const {
  return {samples.begin() + static_cast<long>(k * seeds),
          samples.begin() + static_cast<long>((k + 1) * seeds)};
}

double geostatic_pressure(const fem::SlopeGeometry& geo, double p0, double factor, double g,
                          double rho, const dealii::Point<2>& x) {
  return p0 + factor * g * rho * std::max(0.0, fem::slope_surface(geo, x[0]) - x[1]);
}

std::size_t nearest_level(const RevLibrary& lib, double p) {
  std::size_t best = 0;
  for (std::size_t k = 1; k < lib.levels.size(); ++k)
    if (std::fabs(std::log(p / lib.levels[k])) < std::fabs(std::log(p / lib.levels[best])))
      best = k;
  return best;
}

std::size_t RevLibrary::level_at(const dealii::Point<2>& x) const {
  return slope ? nearest_level(*this, geostatic_pressure(*slope, p0, factor, gravity, rho, x)) : 0;
}

std::function<std::size_t(const fem::QuadraturePointKey&)> RevLibrary::groups() const {
  if (!slope) return nullptr;
  return [this](const fem::QuadraturePointKey& key) { return level_at(key.position); };
}

std::vector<double> points_per_level(const RevLibrary& lib, const coupling::RevLaw& law,
                                     MPI_Comm comm) {
  std::vector<double> n(lib.levels.size(), 0.0);
  for (unsigned k : law.sample_index())
    n.at(k / lib.seeds) += 1;
  dealii::Utilities::MPI::sum(dealii::ArrayView<const double>(n.data(), n.size()), comm,
                              dealii::ArrayView<double>(n.data(), n.size()));
  return n;
}

RevLibrary prepare_library(const MultiscaleInput& in, const fem::SlopeGeometry* geo,
                           const std::string& dir, MPI_Comm comm) {
  RevLibrary lib;
  lib.seeds = static_cast<std::size_t>(in.library_seeds);
  lib.samples = prepared_seeds(in.spec, in.library_seeds, dir, comm, lib.prepared);
  lib.levels.push_back(in.spec.pressure);
  if (!in.geostatic) return lib;
  MESOGRAN_REQUIRE(geo != nullptr, "geostatic REVs need a slope");
  // The deepest point's pressure at the first gravity factor, with the first level's density.
  lib.slope = *geo;
  lib.p0 = in.spec.pressure, lib.factor = in.steps.start, lib.gravity = in.gravity;
  lib.rho = library_density(lib.samples);
  const double deepest =
      lib.p0 + lib.factor * lib.gravity * lib.rho * (geo->height + geo->foundation_depth);
  for (double p = in.spec.pressure * in.level_ratio; p < deepest * std::sqrt(in.level_ratio);
       p *= in.level_ratio) {
    coupling::RevSampleSpec spec = in.spec;
    spec.pressure = p;
    const std::vector<dem::Simulation> more =
        prepared_seeds(spec, in.library_seeds, dir, comm, lib.prepared);
    lib.samples.insert(lib.samples.end(), more.begin(), more.end());
    lib.levels.push_back(p);
  }
  MESOGRAN_REQUIRE(lib.groups() != nullptr, "geostatic REVs need their levels");
  return lib;
}

nlohmann::json library_report(const std::vector<dem::Simulation>& samples) {
  // Per sample: porosity, mean stress p (compression positive, Pa), q / p, and the
  // contact tangent's C_xxxx, C_yyyy, C_xxyy, C_xyxy (Pa): the REV-to-REV scatter at rest.
  const std::vector<std::string> names{"porosity", "p",      "q_over_p", "C_xxxx",
                                       "C_yyyy",   "C_xxyy", "C_xyxy"};
  std::vector<std::vector<double>> v(names.size());
  for (const dem::Simulation& sim : samples) {
    const coupling::Rev rev(sim);
    const coupling::Matrix2 st = rev.stress(true);
    const coupling::Tangent3 c = rev.contact_tangent(false);
    const double p = coupling::pressure_p(st);
    // q = sigma_1 - sigma_3, the thesis's 2D deviator, as the envelope's and the run's q
    // (before, half of it here: two conventions in one report).
    const double q = coupling::deviator_q(st);
    const double row[] = {sim.porosity(), p, q / p, c(0, 0), c(1, 1), c(0, 1), c(2, 2)};
    for (std::size_t k = 0; k < names.size(); ++k)
      v[k].push_back(row[k]);
  }
  nlohmann::json j;
  j["samples"] = samples.size();
  for (std::size_t k = 0; k < names.size(); ++k) {
    double mean = 0, var = 0;
    for (double x : v[k])
      mean += x / static_cast<double>(v[k].size());
    for (double x : v[k])
      var += (x - mean) * (x - mean) / std::max<double>(1.0, static_cast<double>(v[k].size()) - 1);
    j[names[k]] = {{"mean", mean}, {"sd", std::sqrt(var)}, {"values", v[k]}};
  }
  return j;
}

double library_density(const std::vector<dem::Simulation>& samples) {
  double density = 0;
  for (const dem::Simulation& s : samples) {
    double mass = 0;
    for (double m : s.grains.m)
      mass += m;
    density += mass / (s.cell.area() * s.thickness) / static_cast<double>(samples.size());
  }
  return density;
}

// The library's seeds, files and scatter at rest, into the report's facts.
void add_library_facts(nlohmann::json& facts, const MultiscaleInput& in, const std::string& library,
                       const std::vector<dem::Simulation>& samples) {
  facts["rev_library_seeds"] = in.library_seeds;
  facts["rev_library_files"] = nlohmann::json::array();
  for (const coupling::RevSampleSpec& s : coupling::library_specs(in.spec, in.library_seeds))
    facts["rev_library_files"].push_back(coupling::library_path(s, library));
  facts["rev_library"] = library_report(samples);
}

void add_library_facts(nlohmann::json& facts, const MultiscaleInput& in, const std::string& dir,
                       const RevLibrary& lib, const std::vector<double>& points_per_level) {
  facts["rev_library_seeds"] = in.library_seeds;
  facts["rev_library_files"] = nlohmann::json::array();
  for (double p : lib.levels) {
    coupling::RevSampleSpec spec = in.spec;
    spec.pressure = p;
    for (const coupling::RevSampleSpec& s : coupling::library_specs(spec, in.library_seeds))
      facts["rev_library_files"].push_back(coupling::library_path(s, dir));
  }
  facts["rev_library"] = library_report(lib.level(0));
  facts["rev_preparation"] = in.geostatic ? "geostatic" : "isotropic";
  facts["rev_lateral_ratio"] = in.spec.lateral_ratio;
  if (!in.geostatic) return;
  nlohmann::json levels = nlohmann::json::array();
  for (std::size_t k = 0; k < lib.levels.size(); ++k)
    levels.push_back({{"pressure", lib.levels[k]},
                      {"gauss_points", std::lround(points_per_level.at(k))},
                      {"at_rest", library_report(lib.level(k))}});
  facts["rev_geostatic_levels"] = levels;
}

} // namespace mesogran::app
