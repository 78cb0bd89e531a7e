// `mesogran localisation --geometry slope`: the softening slope past its peak
// (fem/slope_localisation.hpp) for every (D, mesh) pair: a table on standard error, JSON on
// standard output, and with --fields each run's point field and the study's JSON in a new
// folder, with a checkpoint of the run in progress every --checkpoint-every steps (and on
// SIGINT / SIGTERM) and each finished run's JSON, so that --resume continues the study.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "apps/localisation_rev.hpp"
#include "apps/localisation_study.hpp"
#include "apps/mpi_session.hpp"
#include "apps/run_directory.hpp"
#include "apps/scenes/continuum_run.hpp"
#include "apps/study_checkpoints.hpp"
#include "base/error.hpp"

namespace mesogran::app {

namespace {

// The row of one run's table (rank 0).
void print_row(const nlohmann::json& r) {
  std::fprintf(
      stderr,
      "%10.4g %12.4g %6u %8lu | %10.3f %9.5f %12.3f | %9.4f %6.2f %8.4f %7.2f | %8.1f "
      "%6u %s\n",
      r["modulus_N"].get<double>(), r["internal_length_m"].get<double>(),
      r["cells_per_height"].get<unsigned>(), r["dofs"].get<unsigned long>(),
      r["peak_gravity_factor"].get<double>(), r["crest_displacement_at_peak_m"].get<double>(),
      r["gravity_factor_at_twice_peak_displacement"].get<double>(), r["band_width_m"].get<double>(),
      r["band_width_cells"].get<double>(), r["band_area_m2"].get<double>(),
      r["band_point_scatter"].get<double>(), r["seconds"].get<double>(),
      r["newton_iterations"].get<unsigned>(), r["stopped"].get<std::string>().c_str());
}

// The slope's setup from the REV scene: its shape, gravity, first factor, ramp, first step
// and Newton settings (the density is the library's, once it is prepared).
void apply_rev_scene(const RevScene& r, fem::SlopeLocalisation& s) {
  if (r.in.loading != "gravity-increase")
    throw r.prm->invalid("Loading/Type", "the slope study raises gravity (gravity-increase)");
  // Loading/Ramp steps is declared Integer(1): the scene already refuses a ramp of none, which
  // REVs at rest (out of equilibrium under gravity) cannot do without.
  if (!(r.in.steps.start > 0))
    throw r.prm->invalid("Loading/Start", "the slope study needs a positive first gravity factor");
  s.geometry = read_slope_shape(*r.prm);
  s.gravity = r.in.gravity;
  s.start = r.in.steps.start;
  s.ramp_steps = static_cast<unsigned>(r.prm->get_integer("Loading/Ramp steps"));
  s.first_step = r.prm->get_double("Loading/Step");
  if (!(s.first_step > 0))
    throw r.prm->invalid("Loading/Step", "the load-controlled step after the ramp must be > 0");
  s.newton = r.in.newton;
  s.surcharge = r.in.pressure; // Loading/Confining pressure, by default the REVs' own
}

// The largest gravity factor of r's path and the crest's displacement there (0, 0: no step):
// with REVs the first limit point (peak_load) can be a dip within their noise.
std::pair<double, double> largest(const fem::SlopeLocalisationRun& r) {
  const auto k = std::max_element(r.load.begin(), r.load.end()) - r.load.begin();
  return r.load.empty() ? std::pair{0.0, 0.0} : std::pair{r.load[k], r.crest[k]};
}

// Step k of r's path (-1: none; factor and crest 0): its index, gravity factor and crest.
nlohmann::json path_step(const fem::SlopeLocalisationRun& r, long k) {
  const auto at = [k](const std::vector<double>& v) {
    return k >= 0 ? v.at(static_cast<std::size_t>(k)) : 0.0;
  };
  return {{"step", k}, {"gravity_factor", at(r.load)}, {"crest_displacement_m", at(r.crest)}};
}

// A band's entries of a run's JSON, with units in their names.
nlohmann::json band_json(const fem::SlopeBand& b) {
  return {{"band_area_m2", b.area},
          {"band_length_m", b.length},
          {"band_width_m", b.width},
          {"band_width_cells", b.cells},
          {"band_point_scatter", b.point_scatter}};
}

// The band where r's load first fell fem::kBandFall below its peak (step -1: it did not).
nlohmann::json band_at_fall(const fem::SlopeLocalisationRun& r) {
  nlohmann::json j = path_step(r, r.fall_step);
  j.update(band_json(r.band_at_fall));
  j["fall_from_peak"] = fem::kBandFall;
  return j;
}

// A first W2 <= 0 event of run r at step k (-1: none; factor and crest 0), at (x, y).
nlohmann::json first_event(const fem::SlopeLocalisationRun& r, long k, double x, double y) {
  nlohmann::json j = path_step(r, k);
  j["x_m"] = x, j["y_m"] = y;
  return j;
}

} // namespace

StudyOutput run_slope_localisation_study(const LocalisationOptions& o) {
  if (o.path_given)
    throw InputError("the slope is followed by arc length on its gravity factor; --path is "
                     "the biaxial test's",
                     "localisation", 0, "--path");
  const MpiSession mpi;
  const bool root = dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
  fem::SlopeLocalisation sl = o.slope;
  const std::unique_ptr<RevScene> rev = read_rev_scene(o, "slope");
  if (rev) apply_rev_scene(*rev, sl);
  for (const double D : o.moduli) { // every input before the folder is touched
    fem::SlopeLocalisation s = sl;
    s.modulus = D;
    fem::check_slope_localisation(s, rev != nullptr);
  }
  for (const unsigned n : o.cells)
    if (n < 1) throw InputError("cells per height must be >= 1", "localisation", 0, "--cells");
  const std::string dir = check_study_folder(o); // before the library's preparation
  if (rev) { // geostatic REVs: levels over the slope at the first factor
    prepare_rev_library(*rev, &sl.geometry);
    sl.density = library_density(rev->lib.samples); // grains' mass over the cell volume
  }
  const auto& m = sl.material;
  const double shear = rev ? rev_shear_modulus(*rev) : m.young / (2 * (1 + m.poisson));
  nlohmann::json j;
  j["setup"] = {{"geometry", "slope"},
                {"height_m", sl.geometry.height},
                {"angle_deg", sl.geometry.angle_deg},
                {"crest_width_m", sl.geometry.crest_width},
                {"density_kg_per_m3", sl.density},
                {"first_gravity_factor", sl.start},
                {"arc_length_m", sl.length},
                {"past_peak", sl.past_peak},
                {"max_steps", sl.max_steps},
                {"ranks", dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD)},
                {"ramp_steps", sl.ramp_steps},
                {"first_step", sl.first_step},
                {"surcharge_Pa", sl.surcharge},
                {"shear_modulus_Pa", shear}};
  j["setup"].update(rev ? rev_setup_json(o, *rev) : material_json(m));
  // What a resumed study must repeat: its setup and its runs, in the same order.
  const nlohmann::json study = {{"setup", j["setup"]}, {"cells", o.cells}, {"moduli", o.moduli}};
  const StudyCheckpoints checkpoints(dir, !o.resume.empty(), study, o.checkpoint_every, root);
  const std::unique_ptr<RunDirectory> folder = open_study_folder(o, root);
  checkpoints.begin();
  if (root)
    std::fprintf(stderr, "%10s %12s %6s %8s | %10s %9s %12s | %9s %6s %8s %7s | %8s %6s %s\n",
                 "D [N]", "l=sqrt(D/G)", "cells", "dofs", "peak [g]", "crest [m]", "2x crest [g]",
                 "band [m]", "cells", "area", "scatter", "time [s]", "iter", "stopped");
  for (const double D : o.moduli)
    for (const unsigned n : o.cells) {
      const std::string tag = run_tag(D, n);
      if (const auto done = checkpoints.finished(tag)) { // finished before the stop
        j["runs"].push_back(*done);
        if (root) print_row(*done);
        continue;
      }
      fem::SlopeLocalisation s = sl;
      s.modulus = D;
      // A fresh law per run: it is attached to that run's points.
      const std::unique_ptr<coupling::RevLaw> law = rev ? make_rev_law(*rev) : nullptr;
      const fem::SlopeLocalisationRun r =
          fem::run_slope_localisation(s, n, checkpoints.run(tag), law.get());
      if (r.interrupted) {
        if (folder) folder->finish("interrupted (checkpoint written)");
        checkpoints.interrupted(tag, r.load.size());
        return {"", 3};
      }
      const std::pair<double, double> top = largest(r);
      j["runs"].push_back(
          {{"model", D > 0 ? "second-gradient" : "classical"},
           {"modulus_N", D},
           {"internal_length_m", std::sqrt(D / shear)},
           {"cells_per_height", n},
           {"cells", r.cells},
           {"dofs", r.dofs},
           {"peak_gravity_factor", r.peak_load},
           {"largest_gravity_factor", top.first},
           {"crest_displacement_at_largest_m", top.second},
           {"crest_displacement_at_peak_m", r.crest_at_peak},
           {"gravity_factor_at_twice_peak_displacement", r.load_at_twice_peak},
           {"end_crest_displacement_m", r.end_crest},
           {"vertical_equilibrium_misfit", r.vertical_equilibrium},
           {"stopped", r.stopped},
           {"band_at_fall", band_at_fall(r)},
           {"seconds", r.seconds},
           {"resumed_at_step", r.resumed_at},
           {"newton_iterations", r.iterations},
           {"peak_rss_MB_per_rank", peak_rss_mb(MPI_COMM_WORLD)},
           {"failed_steps", r.failed_steps},
           {"first_arc_length_step", r.first_arc_step},
           {"first_w2_negative", first_event(r, r.first_w2_step, r.first_w2_x, r.first_w2_y)},
           {"first_meso_w2_negative",
            first_event(r, r.first_meso_w2_step, r.first_meso_w2_x, r.first_meso_w2_y)},
           {"w2_negative_area_fraction", r.w2_negative_fraction},
           {"w2_min_normalised", r.w2_min_normalised},
           {"meso_w2_negative_area_fraction", r.meso_w2_negative_fraction},
           {"meso_w2_min_normalised", r.meso_w2_min_normalised},
           {"kinetic_mean_J", r.kinetic_mean},
           {"gravity_factor", r.load},
           {"crest_displacement_m", r.crest}});
      j["runs"].back().update(band_json(r.band));
      j["runs"].back().update(acceptance_json(r.acceptance));
      if (law)
        j["runs"].back()["rev_pressure_at_end"] =
            rev_pressure_report(*law, rev->in.pressure_range, tag);
      if (root) print_row(j["runs"].back());
      const char* header = rev ? "x_m,y_m,shear_strain,growth_since_peak\n"
                               : "x_m,y_m,plastic_shear_strain,growth_since_peak\n";
      if (folder) write_point_field(*folder, D, n, r.field, header);
      if (folder && r.fall_step >= 0)
        write_point_field(*folder, D, n, r.field_at_fall, header, "_fall");
      checkpoints.finish(tag, j["runs"].back());
    }
  return {finish_study(folder.get(), j, root), 0};
}

} // namespace mesogran::app
