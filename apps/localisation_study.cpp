#include "apps/localisation_study.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <memory>

#include "apps/localisation_rev.hpp"
#include "apps/mpi_session.hpp"
#include "apps/parameters.hpp"
#include "apps/run_directory.hpp"
#include "apps/scenes/multiscale.hpp"
#include "apps/scenes/multiscale_library.hpp"
#include "apps/study_checkpoints.hpp"
#include "base/error.hpp"
#include "coupling/rev_law.hpp"
#include "dem/io/output.hpp"

namespace mesogran::app {

namespace {

// "a (slope: b)": the default of an option both geometries read.
std::string both_defaults(double a, double b) {
  char text[64];
  std::snprintf(text, sizeof text, "%g (slope: %g)", a, b);
  return text;
}

} // namespace

CLI::App* add_localisation_command(CLI::App& app, LocalisationOptions& o) {
  auto* c = app.add_subcommand(
      "localisation", "Shear band in a softening plane-strain biaxial test, classical and "
                      "second-gradient, on several meshes: load-displacement curves and band "
                      "widths in metres (JSON on stdout); runs under mpirun -n N");
  auto& s = o.setup;
  auto& m = s.material;
  auto& sl = o.slope;
  c->add_option("--geometry", o.geometry,
                "biaxial, or slope: a softening Drucker-Prager slope (1 m, 45 degrees, on a "
                "rigid base; with --rev-scene a slope scene's shape and REVs) under gravity "
                "increase, past its peak by arc length (the gravity factor an unknown), to "
                "--past-peak times the crest's displacement at the peak")
      ->check(CLI::IsMember({"biaxial", "slope"}))
      ->capture_default_str();
  c->add_option("--cells", o.cells, "Cells across the width (slope: per height), one run each")
      ->capture_default_str();
  c->add_option("--moduli", o.moduli, "Second-gradient modulus D per model, N (0: classical)")
      ->capture_default_str();
  c->add_option("--width", s.width, "Sample width, m")->capture_default_str();
  c->add_option("--height", s.height, "Sample height, m")->capture_default_str();
  // The material options set both geometries' law (each keeps its own defaults).
  const auto material = [&](const char* name, double fem::DruckerPragerParameters::*field,
                            const std::string& what) {
    c->add_option_function<double>(
         name, [&o, field](double v) { o.setup.material.*field = v, o.slope.material.*field = v; },
         what)
        ->default_str(both_defaults(m.*field, sl.material.*field));
  };
  material("--young", &fem::DruckerPragerParameters::young, "Young's modulus, Pa");
  material("--poisson", &fem::DruckerPragerParameters::poisson, "Poisson's ratio");
  material("--cohesion", &fem::DruckerPragerParameters::cohesion, "Peak cohesion c, Pa");
  material("--friction", &fem::DruckerPragerParameters::friction_deg, "Friction angle, degrees");
  material("--dilatancy", &fem::DruckerPragerParameters::dilatancy_deg, "Dilatancy angle, degrees");
  material("--softening", &fem::DruckerPragerParameters::softening,
           "Softening modulus H, Pa (c falls by H per unit plastic shear strain)");
  material("--residual-cohesion", &fem::DruckerPragerParameters::residual_cohesion,
           "Residual cohesion c_r, Pa");
  c->add_option("--start", sl.start, "slope: gravity factor of the first, load-controlled step")
      ->capture_default_str();
  c->add_option("--arc-length", sl.length,
                "slope: length of an arc-length step, the root-mean-square nodal displacement, m")
      ->capture_default_str();
  c->add_option("--past-peak", sl.past_peak,
                "slope: the run ends below the peak once the crest moved this many times its "
                "displacement at the peak")
      ->capture_default_str();
  c->add_option("--density", sl.density, "slope: density, kg/m^3")->capture_default_str();
  c->add_option("--confining", s.confining, "Confining pressure, Pa")->capture_default_str();
  c->add_option("--axial-strain", s.axial_strain, "Top displacement at the end / height")
      ->capture_default_str();
  c->add_option("--steps", s.steps, "Displacement increments")->capture_default_str();
  c->add_option("--weak-size", s.weak_size, "Side of the weak square at the bottom-left, m")
      ->capture_default_str();
  c->add_option("--weak-cohesion", s.weak_cohesion, "Its cohesion over c")->capture_default_str();
  c->add_option("--path", o.path,
                "How the platen is driven: displacement (equal increments), dissipation (from "
                "near the peak on, each step dissipates a prescribed plastic work: follows a "
                "snap-back) or arc-length (from near the peak on, each step as long as the last "
                "displacement step, its platen motion an unknown: follows a snap-back, in both "
                "solids); dissipation control in the classical runs only, the second-gradient "
                "ones then stay under displacement control")
      ->check(CLI::IsMember({"displacement", "dissipation", "arc-length"}))
      ->capture_default_str()
      ->each([&o](const std::string&) { o.path_given = true; });
  c->add_option("--w2-window", s.w2_window,
                "W2 is also read over windows of this much platen travel over the height (0: "
                "one displacement step), so that path following's short steps are read at the "
                "resolution of the displacement steps")
      ->capture_default_str();
  c->add_option("--switch-slope", s.switch_slope,
                "Path following starts once a step's stress-strain slope falls below this "
                "fraction of the first step's")
      ->capture_default_str();
  c->add_option_function<unsigned>(
       "--max-steps", [&o](unsigned v) { o.setup.max_steps = v, o.slope.max_steps = v; },
       "Converged steps at most (a run that needs more stops, saying so)")
      ->default_str(both_defaults(s.max_steps, sl.max_steps));
  c->add_option("--rev-scene", o.rev_scene,
                "A multiscale scene (e.g. scenes/multiscale_biaxial_guo_zhao.prm): its REV "
                "library becomes the first-gradient law, one REV per Gauss point, and its "
                "Solver section the Newton settings. Biaxial: its width, height and "
                "confinement replace --width, --height and --confining; no weak zone (the "
                "REVs' own scatter seeds the band). Slope (a slope scene, e.g. "
                "scenes/multiscale_slope.prm): its shape, Loading/Gravity, Start, Step and Ramp "
                "steps replace the slope's and --start (the REVs' out-of-balance force at Start "
                "taken off in Ramp steps, then one load-controlled Step, then arc length), the "
                "density is the library's. The band is then read on the shear strain "
                "eps_1 - eps_2")
      ->check(CLI::ExistingFile);
  c->add_option("--rev-set", o.rev_sets,
                "Override an entry of the REV scene, e.g. \"REV/Library seeds=4\" (repeatable)");
  c->add_option("--fields", o.fields,
                "New folder for each run's final point field (x, y, plastic shear strain, its "
                "growth since the peak), one CSV per run, the study's JSON and its checkpoints");
  c->add_option("--resume", o.resume,
                "Continue the interrupted study in this folder (its --fields): the same command "
                "with --resume DIR in place of --fields DIR");
  c->add_option("--checkpoint-every", o.checkpoint_every,
                "With --fields: converged steps between checkpoints of the run in progress (0: "
                "on SIGINT / SIGTERM only)")
      ->capture_default_str();
  return c;
}

namespace {

// The biaxial test's setup from the REV scene: its geometry, confinement and Newton settings.
void apply_rev_scene(const RevScene& r, const LocalisationOptions& o,
                     fem::BiaxialLocalisation& setup) {
  if (o.path == "dissipation")
    throw InputError("dissipation control needs the plastic work, which REVs do not give",
                     "localisation", 0, "--path");
  setup.width = r.prm->get_double("Geometry/Width");
  setup.height = r.prm->get_double("Geometry/Height");
  setup.confining = r.in.pressure;
  setup.newton = r.in.newton;
  setup.weak_cohesion = 1;
}

// The row of one run's table (rank 0).
void print_row(const nlohmann::json& r) {
  std::fprintf(stderr,
               "%10.4g %12.4g %6u %8lu | %10.1f %9.5f %12.1f | %9.4f %6.2f %8.1f | %9.4f %8.1f "
               "| %8.1f %6u %s\n",
               r["modulus_N"].get<double>(), r["internal_length_m"].get<double>(),
               r["cells_x"].get<unsigned>(), r["dofs"].get<unsigned long>(),
               r["peak_stress_Pa"].get<double>(), r["peak_strain"].get<double>(),
               r["stress_at_twice_peak_strain_Pa"].get<double>(), r["band_width_m"].get<double>(),
               r["band_width_cells"].get<double>(), r["band_angle_deg"].get<double>(),
               r["band_across"]["width_m"].get<double>(),
               r["band_across"]["angle_deg"].get<double>(), r["seconds"].get<double>(),
               r["newton_iterations"].get<unsigned>(), r["stopped"].get<std::string>().c_str());
}

// W2 over windows of the platen's travel (fem/localisation.hpp) and where it first vanishes,
// against the band read across it and against places and windows drawn at random: the share
// of the area as close to the band, the band's share of the area, and the windows up to the
// peak (a first window drawn among them falls k windows before the peak with chance 1 / that).
// The strain and stress of step k of r (zeros for k < 0: no such step).
nlohmann::json at_step(const fem::LocalisationRun& r, long k) {
  const auto i = static_cast<std::size_t>(k);
  return {{"strain", k >= 0 ? r.strain[i] : 0.0}, {"stress_Pa", k >= 0 ? r.stress[i] : 0.0}};
}

nlohmann::json w2_window_json(const fem::LocalisationRun& r, const fem::BiaxialLocalisation& s) {
  long peak = 0;
  for (std::size_t k = 0; k < r.stress.size(); ++k)
    if (r.stress[k] == r.peak_stress) peak = static_cast<long>(k);
  long to_peak = 0;
  for (const long k : r.window_step)
    to_peak += k <= peak;
  nlohmann::json first = {{"window", r.first_window_w2}};
  if (r.first_window_w2 >= 0) {
    const auto i = static_cast<std::size_t>(r.first_window_w2);
    const long k = r.window_step[i];
    first.update(at_step(r, k));
    first.update({{"step", k},
                  {"x_m", r.first_window_w2_x},
                  {"y_m", r.first_window_w2_y},
                  {"distance_to_band_across_m", r.first_window_w2_distance},
                  {"area_share_as_close", r.first_window_w2_share_as_close},
                  {"negative_area_share_in_band",
                   r.window_negative_in_band.empty() ? -1.0 : r.window_negative_in_band[i]},
                  {"negative_points", r.window_negative_points[i]}});
  }
  return {{"travel_over_height", s.w2_window > 0 ? s.w2_window : s.axial_strain / s.steps},
          {"peak_step", peak},
          {"windows_to_peak", to_peak},
          {"band_area_share", r.band_area_share},
          {"step", r.window_step},
          {"negative_area_fraction", r.window_negative_fraction},
          {"min_normalised", r.window_min_normalised},
          {"negative_points", r.window_negative_points},
          {"negative_area_share_in_band", r.window_negative_in_band},
          {"first_negative", first}};
}

// The point law's own (an REV's meso) W2 step by step, and where it first vanishes.
nlohmann::json meso_w2_json(const fem::LocalisationRun& r) {
  nlohmann::json first = at_step(r, r.first_meso_w2_step);
  first.update({{"step", r.first_meso_w2_step},
                {"x_m", r.first_meso_w2_x},
                {"y_m", r.first_meso_w2_y},
                {"distance_to_band_across_m", r.first_meso_w2_distance},
                {"area_share_as_close", r.first_meso_w2_share_as_close}});
  return {{"negative_area_fraction", r.meso_w2_negative_fraction},
          {"min_normalised", r.meso_w2_min_normalised},
          {"first_negative", first}};
}

// The point law's internal motion (an REV's kinetic energy and grain bursts) step by step,
// and against the band (empty: no band or no such law).
nlohmann::json kinetics_json(const fem::LocalisationRun& r) {
  return {{"burst_area_fraction", r.burst_area_fraction},
          {"kinetic_mean_J", r.kinetic_mean},
          {"burst_area_share_in_band", r.burst_in_band},
          {"kinetic_in_band_over_outside", r.kinetic_band_ratio},
          {"band_area_share", r.band_area_share}};
}

// The study's folder: --resume (an interrupted study's, continued) or --fields (a new one).
const std::string& study_path(const LocalisationOptions& o) {
  return o.resume.empty() ? o.fields : o.resume;
}
FolderUse study_use(const LocalisationOptions& o) {
  return o.resume.empty() ? FolderUse::kNew : FolderUse::kResume;
}
} // namespace

StudyOutput run_localisation_study(const LocalisationOptions& o) {
  if (o.geometry == "slope") return run_slope_localisation_study(o);
  const MpiSession mpi;
  const bool root = dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0;
  fem::BiaxialLocalisation setup = o.setup;
  const std::unique_ptr<RevScene> rev = read_rev_scene(o, "biaxial");
  if (rev) apply_rev_scene(*rev, o, setup);
  for (const double D : o.moduli) // every input before the folder is touched
    for (const unsigned n : o.cells) {
      fem::BiaxialLocalisation s = setup;
      s.modulus = D;
      s.dissipation_control = o.path == "dissipation" && D == 0;
      s.arc_length = o.path == "arc-length";
      fem::check_biaxial_localisation(s, n);
    }
  const std::string dir = check_study_folder(o); // before the library's preparation
  if (rev) prepare_rev_library(*rev, nullptr);
  const auto& m = setup.material;
  double shear = m.young / (2 * (1 + m.poisson));
  if (rev) shear = rev_shear_modulus(*rev); // G of l = sqrt(D / G)
  nlohmann::json j;
  j["setup"] = {{"width_m", setup.width},
                {"height_m", setup.height},
                {"confining_Pa", setup.confining},
                {"axial_strain", o.setup.axial_strain},
                {"steps", o.setup.steps},
                {"weak_cohesion", setup.weak_cohesion},
                {"path", o.path},
                {"switch_slope", o.setup.switch_slope},
                {"max_steps", o.setup.max_steps},
                {"ranks", dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD)},
                {"shear_modulus_Pa", shear}};
  if (rev) {
    j["setup"].update(rev_setup_json(o, *rev));
  } else {
    j["setup"].update(material_json(m));
    j["setup"].update(
        {{"weak_size_m", o.setup.weak_size},
         {"mohr_coulomb_peak_Pa", fem::mohr_coulomb_axial_stress(setup, m.cohesion)},
         {"mohr_coulomb_residual_Pa", fem::mohr_coulomb_axial_stress(setup, m.residual_cohesion)}});
  }
  const nlohmann::json study = {
      {"setup", j["setup"]}, {"cells", o.cells}, {"moduli", o.moduli}, {"path", o.path}};
  const StudyCheckpoints checkpoints(dir, !o.resume.empty(), study, o.checkpoint_every, root);
  const std::unique_ptr<RunDirectory> folder = open_study_folder(o, root);
  checkpoints.begin();
  if (root)
    std::fprintf(stderr, "%10s %12s %6s %8s | %10s %9s %12s | %9s %6s %8s | %9s %8s | %8s %6s %s\n",
                 "D [N]", "l=sqrt(D/G)", "cells", "dofs", "peak [Pa]", "at strain", "2x peak [Pa]",
                 "band [m]", "cells", "angle", "across [m]", "angle", "time [s]", "iter",
                 "stopped");
  for (const double D : o.moduli)
    for (const unsigned n : o.cells) {
      fem::BiaxialLocalisation s = setup;
      s.modulus = D;
      s.dissipation_control = o.path == "dissipation" && D == 0;
      s.arc_length = o.path == "arc-length";
      const std::string tag = run_tag(D, n);
      if (const auto done = checkpoints.finished(tag)) { // finished before the stop
        j["runs"].push_back(*done);
        if (root) print_row(*done);
        continue;
      }
      // A fresh law per run: it is attached to that run's points.
      const std::unique_ptr<coupling::RevLaw> law = rev ? make_rev_law(*rev) : nullptr;
      const fem::LocalisationRun r =
          fem::run_biaxial_localisation(s, n, law.get(), checkpoints.run(tag));
      if (r.interrupted) {
        if (folder) folder->finish("interrupted (checkpoint written)");
        checkpoints.interrupted(tag, r.strain.size());
        return {"", 3};
      }
      const double l = std::sqrt(D / shear);
      j["runs"].push_back(
          {{"model", D > 0 ? "second-gradient" : "classical"},
           {"modulus_N", D},
           {"internal_length_m", l},
           {"cells_x", r.cells_x},
           {"cells_y", r.cells_y},
           {"dofs", r.dofs},
           {"peak_stress_Pa", r.peak_stress},
           {"peak_strain", r.peak_strain},
           {"stress_at_twice_peak_strain_Pa", r.stress_at_twice_peak},
           {"end_strain", r.end_strain},
           {"stopped", r.stopped},
           {"band_width_m", r.band_width},
           {"band_width_cells", r.band_cells},
           {"band_angle_deg", r.band_angle_deg},
           {"band_rows", r.band_rows},
           {"band_across",
            {{"width_m", r.profile.width},
             {"width_cells", r.profile.width > 0 ? r.profile.width * n / s.width : -1.0},
             {"angle_deg", r.profile.angle_deg},
             {"rises", r.profile.rises_right ? "right" : "left"},
             {"offset_m", r.profile.offset},
             {"peak", r.profile.peak},
             {"bin_m", r.profile.bin}}},
           {"seconds", r.seconds},
           {"newton_iterations", r.iterations},
           {"peak_rss_MB_per_rank", peak_rss_mb(MPI_COMM_WORLD)},
           {"failed_steps", r.failed_steps},
           {"first_controlled_step", r.first_controlled_step},
           {"snap_back_strain", r.snap_back},
           {"first_w2_negative",
            {{"step", r.first_w2_step},
             {"strain", r.first_w2_strain},
             {"stress_Pa", r.first_w2_stress},
             {"x_m", r.first_w2_x},
             {"y_m", r.first_w2_y},
             {"distance_to_band_m", r.first_w2_band_distance},
             {"distance_to_band_across_m", r.first_w2_profile_distance},
             {"area_share_as_close", r.first_w2_share_as_close}}},
           {"w2_window", w2_window_json(r, s)},
           {"meso_w2", meso_w2_json(r)},
           {"kinetics", kinetics_json(r)},
           {"band_line", {{"x_m", r.band_x}, {"y_m", r.band_y}, {"slope", r.band_slope}}},
           {"strain", r.strain},
           {"stress_Pa", r.stress},
           {"dissipation_J_per_m", r.dissipation},
           {"w2_negative_area_fraction", r.w2_negative_fraction},
           {"w2_min_normalised", r.w2_min_normalised}});
      j["runs"].back()["resumed_at_step"] = r.resumed_at;
      j["runs"].back().update(acceptance_json(r.acceptance));
      if (law)
        j["runs"].back()["rev_pressure_at_end"] =
            rev_pressure_report(*law, rev->in.pressure_range, tag);
      if (root) print_row(j["runs"].back());
      if (folder)
        write_point_field(*folder, D, n, r.field,
                          rev ? "x_m,y_m,shear_strain,growth_since_peak\n"
                              : "x_m,y_m,plastic_shear_strain,growth_since_peak\n");
      if (folder && !r.kinetics_points.empty())
        write_kinetics(*folder, D, n, r.kinetics_points, r.kinetic_mean.size() - 1);
      checkpoints.finish(tag, j["runs"].back());
    }
  return {finish_study(folder.get(), j, root), 0};
}

std::string check_study_folder(const LocalisationOptions& o) {
  if (!o.resume.empty() && !o.fields.empty())
    throw InputError("--resume continues the study in its folder: give it in place of --fields",
                     "localisation", 0, "--resume");
  const std::string& path = study_path(o);
  if (!path.empty()) RunDirectory::require(path, study_use(o));
  return path;
}

std::unique_ptr<RunDirectory> open_study_folder(const LocalisationOptions& o, bool root) {
  // Every rank has checked the folder (check_study_folder) before rank 0 takes it: a rank that
  // looked after that would find it in use and abort the study, leaving it 'running'.
  MPI_Barrier(MPI_COMM_WORLD);
  const std::string& path = study_path(o);
  if (path.empty() || !root) return nullptr; // RunDirectory's constructor checks it again
  return std::make_unique<RunDirectory>(path, study_use(o));
}

nlohmann::json material_json(const fem::DruckerPragerParameters& m) {
  return {{"law", "drucker-prager"},        {"young_Pa", m.young},
          {"poisson", m.poisson},           {"cohesion_Pa", m.cohesion},
          {"friction_deg", m.friction_deg}, {"dilatancy_deg", m.dilatancy_deg},
          {"softening_Pa", m.softening},    {"residual_cohesion_Pa", m.residual_cohesion}};
}

nlohmann::json acceptance_json(const fem::StepAcceptance& a) {
  return {{"step_residual", a.residual},
          {"step_residual_noise", a.noise},
          {"step_accepted_at_noise_floor", a.at_noise_floor},
          {"step_newton_iterations", a.iterations},
          {"step_stabilisation_share", a.stabilisation_share}};
}

// The run's file name in the study folder (without its extension).
std::string run_file(double D, unsigned n) {
  return (D > 0 ? "second_gradient_D" + std::to_string(std::lround(D)) : std::string("classical")) +
         "_" + std::to_string(n);
}

void write_kinetics(const RunDirectory& folder, double D, unsigned n,
                    const std::vector<double>& points, std::size_t steps) {
  std::string csv = "x_m,y_m,weight_m2";
  for (const char* what : {",kinetic_J_", ",burst_share_"})
    for (std::size_t t = 1; t <= steps; ++t)
      csv += what + std::to_string(t);
  csv += "\n";
  char value[32];
  for (std::size_t i = 0; i + 3 + 2 * steps <= points.size(); i += 3 + 2 * steps) {
    for (std::size_t k = 0; k < 3 + 2 * steps; ++k) {
      std::snprintf(value, sizeof value, k == 0 ? "%.6g" : ",%.6g", points[i + k]);
      csv += value;
    }
    csv += "\n";
  }
  io::write_atomically(folder.file(run_file(D, n) + "_kinetics.csv"), csv);
}

void write_point_field(const RunDirectory& folder, double D, unsigned n,
                       const std::vector<double>& field, const std::string& header,
                       const std::string& suffix) {
  std::string csv = header;
  char line[128];
  for (std::size_t i = 0; i + 3 < field.size(); i += 4) {
    std::snprintf(line, sizeof line, "%.6g,%.6g,%.6e,%.6e\n", field[i], field[i + 1], field[i + 2],
                  field[i + 3]);
    csv += line;
  }
  io::write_atomically(folder.file(run_file(D, n) + suffix + ".csv"), csv);
}

std::string finish_study(const RunDirectory* folder, const nlohmann::json& j, bool root) {
  if (folder) {
    io::write_atomically(folder->file("study.json"), j.dump(1) + "\n");
    folder->finish("completed");
  }
  return root ? j.dump(1) + "\n" : std::string();
}

} // namespace mesogran::app
