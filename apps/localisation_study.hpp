// `mesogran localisation`: the shear-band study of issue 19 item 3 (fem/localisation.hpp) on
// several meshes, for the classical and the second-gradient solid: per run the curve, the
// peak, the stress at twice the peak strain and the band width in metres and in cells, with a
// table on standard error and JSON on standard output; with --geometry slope the same for a
// softening slope past its peak (fem/slope_localisation.hpp). Runs under mpirun -n N.
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

#include "fem/localisation.hpp"
#include "fem/slope_localisation.hpp"

namespace CLI {
class App;
}

namespace mesogran::app {

struct LocalisationOptions {
  std::vector<unsigned> cells{10, 20, 40}; // across the width
  std::vector<double> moduli{0, 100};      // D per model, N; 0: classical
  fem::BiaxialLocalisation setup;
  std::string fields;                // folder for each run's point field (CSV); empty: none
  std::string path = "displacement"; // or "dissipation" (the classical runs)
  // A multiscale biaxial scene file: its REV library is the first-gradient law (an REV per
  // Gauss point) and its geometry, confinement and Solver settings the test's; empty: the
  // Drucker-Prager law of setup.material.
  std::string rev_scene;
  std::vector<std::string> rev_sets; // "Subsection/Key=value" on that scene
  // "biaxial" (setup) or "slope" (slope: the softening slope past its peak by arc length,
  // fem/slope_localisation.hpp; cells are then per height, the material options set its law).
  std::string geometry = "biaxial";
  fem::SlopeLocalisation slope;
  bool path_given = false; // --path was on the command line (refused for the slope)
  // A study's interrupted folder (its --fields) to continue, the same command otherwise;
  // checkpoints of the run in progress every this many converged steps (apps/study_checkpoints).
  std::string resume;
  unsigned checkpoint_every = 10;
};

// A study's JSON (rank 0; "" elsewhere and when interrupted) and the program's exit code (0, or
// 3: interrupted, its checkpoint written).
struct StudyOutput {
  std::string json;
  int exit_code = 0;
};

// Adds the subcommand and its options (every entry of the setup, with units) to app.
CLI::App* add_localisation_command(CLI::App& app, LocalisationOptions& o);
// Runs every (D, mesh) pair, with checkpoints in its folder and --resume. Throws InputError for
// a setup the law or the mesh refuses.
StudyOutput run_localisation_study(const LocalisationOptions& o);
// The same for --geometry slope (apps/slope_localisation_study.cpp).
StudyOutput run_slope_localisation_study(const LocalisationOptions& o);

class RunDirectory;
// The study's folder, --fields (new) or --resume (an interrupted one), checked as
// RunDirectory::require (InputError) and not touched; "" without either.
std::string check_study_folder(const LocalisationOptions& o);
// The same folder taken on rank 0 (root), once every rank has passed check_study_folder
// (collective); null without either or off rank 0.
std::unique_ptr<RunDirectory> open_study_folder(const LocalisationOptions& o, bool root);
// The Drucker-Prager law's entries of a study's setup JSON, with units in their names.
nlohmann::json material_json(const fem::DruckerPragerParameters& m);
// A path's step acceptance (fem/solid.hpp) as the run's step_* entries.
nlohmann::json acceptance_json(const fem::StepAcceptance& a);
// One run's point field (x, y, a measure, its growth since the peak: four numbers a point) as
// FOLDER/classical_N<suffix>.csv or second_gradient_DD_N<suffix>.csv under header (checked
// write).
void write_point_field(const RunDirectory& folder, double D, unsigned n,
                       const std::vector<double>& field, const std::string& header,
                       const std::string& suffix = "");
// One run's points' kinetic energy and burst share at each of its steps (points as
// LocalisationRun::kinetics_points) as FOLDER/<run>_kinetics.csv (checked write).
void write_kinetics(const RunDirectory& folder, double D, unsigned n,
                    const std::vector<double>& points, std::size_t steps);
// Writes the study's JSON into folder (if any) and marks it completed; returns the JSON on
// rank 0 (root), "" elsewhere.
std::string finish_study(const RunDirectory* folder, const nlohmann::json& j, bool root);

} // namespace mesogran::app
