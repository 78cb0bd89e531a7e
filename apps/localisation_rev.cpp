#include "apps/localisation_rev.hpp"

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cstdio>

#include "apps/scenes/multiscale.hpp"
#include "base/error.hpp"

namespace mesogran::app {

std::unique_ptr<RevScene> read_rev_scene(const LocalisationOptions& o,
                                         const std::string& geometry) {
  if (o.rev_scene.empty()) {
    if (!o.rev_sets.empty())
      throw InputError("--rev-set needs --rev-scene", "localisation", 0, "--rev-set");
    return nullptr;
  }
  auto r = std::make_unique<RevScene>();
  r->prm = std::make_unique<SceneParameters>(declare_multiscale);
  r->prm->parse_file(o.rev_scene);
  for (const std::string& a : o.rev_sets)
    r->prm->apply_set(a);
  r->prm->check_mandatory();
  if (r->prm->get("Geometry/Type") != geometry)
    throw r->prm->invalid("Geometry/Type", "the localisation study with --geometry " + geometry +
                                               " needs a " + geometry + " scene");
  if (r->prm->get("Driving/Kinematics") == "updated-lagrangian")
    throw r->prm->invalid("Driving/Kinematics",
                          "the localisation study is small strain (small-strain or full-gradient)");
  RunOptions run;
  run.threads = 1;
  r->in = read_multiscale_input(*r->prm, run);
  r->dir = library_dir(*r->prm);
  return r;
}

void prepare_rev_library(RevScene& r, const fem::SlopeGeometry* geo) {
  r.lib = prepare_library(r.in, geo, r.dir, MPI_COMM_WORLD);
}

std::unique_ptr<coupling::RevLaw> make_rev_law(const RevScene& r) {
  auto law = std::make_unique<coupling::RevLaw>(r.lib.samples, r.in.settings);
  if (auto groups = r.lib.groups()) law->set_groups(r.lib.seeds, std::move(groups));
  return law;
}

double rev_shear_modulus(const RevScene& r) {
  return coupling::RevLaw(r.lib.level(0), r.in.settings).elastic_tangent()[0][1][0][1];
}

nlohmann::json rev_pressure_report(const coupling::RevLaw& law, double range,
                                   const std::string& run) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  double least = 1e300, most = 0, outside = 0;
  for (std::size_t k = 0; k < law.committed().size(); ++k) {
    const double ratio =
        coupling::pressure_p(law.committed()[k].stress(true)) / law.preparation_pressure(k);
    least = std::min(least, ratio), most = std::max(most, ratio);
    if (ratio < 1 / range || ratio > range) outside += 1;
  }
  least = dealii::Utilities::MPI::min(least, comm), most = dealii::Utilities::MPI::max(most, comm);
  outside = dealii::Utilities::MPI::sum(outside, comm);
  const double points =
      dealii::Utilities::MPI::sum(static_cast<double>(law.committed().size()), comm);
  if (outside > 0 && dealii::Utilities::MPI::this_mpi_process(comm) == 0)
    std::fprintf(stderr,
                 "warning: %s: %.0f of %.0f REVs end at a mean pressure outside [p0 / %g, %g p0] "
                 "of their preparation (p / p0 from %.3g to %.3g; REV/Pressure range)\n",
                 run.c_str(), outside, points, range, range, least, most);
  return {{"least", least}, {"largest", most}, {"outside", outside}, {"range", range}};
}

nlohmann::json rev_setup_json(const LocalisationOptions& o, const RevScene& r) {
  nlohmann::json j{{"law", "REV library"},
                   {"rev_scene", o.rev_scene},
                   {"rev_sets", o.rev_sets},
                   {"rev_library", library_report(r.lib.level(0))},
                   {"rev_grains", r.lib.samples.front().grains.size()},
                   {"newton_tolerance", r.in.newton.tolerance},
                   {"correction_tolerance", r.in.newton.correction_tolerance}};
  if (r.lib.levels.size() > 1) {
    nlohmann::json levels = nlohmann::json::array();
    for (std::size_t k = 0; k < r.lib.levels.size(); ++k)
      levels.push_back(
          {{"pressure_Pa", r.lib.levels[k]}, {"at_rest", library_report(r.lib.level(k))}});
    j["rev_geostatic_levels"] = levels;
  }
  return j;
}

} // namespace mesogran::app
