// The multiscale scene's parameters, declared and read side by side: the Geometry, REV,
// Driving, Loading, Solver, Meso analysis and Output sections, and the checked values that
// run_multiscale works from.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <string>

#include "apps/parameters.hpp"
#include "apps/scenes/scene_run.hpp"
#include "coupling/rev_law.hpp"
#include "coupling/rev_library.hpp"
#include "fem/load_stepping.hpp"
#include "fem/solid.hpp"

namespace mesogran::app {

// Everything the Geometry, REV, Driving, Loading, Solver and Output sections say, checked.
struct MultiscaleInput {
  bool biaxial = true;
  bool arc_length = false; // biaxial under arc-length control (Loading/Control)
  std::string loading;
  coupling::RevSampleSpec spec; // the library's first sample
  int library_seeds = 8;        // samples in the library (seeds spec.seed, spec.seed + 1, ...)
  double pressure_range = 4;    // warn outside [p0 / this, this p0]
  bool envelope = true;         // the library driven beside the run (REV/Envelope)
  bool geostatic = false;       // slope REVs prepared at their geostatic pressure
  double level_ratio = 1.25;    // ... on a ladder of pressures p0 r^k
  coupling::RevLawSettings settings;
  fem::LoadStepSettings steps;
  fem::NewtonSettings newton;
  double pressure = 0, gravity = 0;
  bool retry = true;
  bool updated_lagrangian = false; // Driving/Kinematics = updated-lagrangian
  unsigned component = 1;          // of the control displacement: x (tilt) or y
  double sense = -1;               // ... and its sign: downslope or down
  long field_interval = 1, checkpoint_interval = 0, rebalance_interval = 0;
  double rebalance_threshold = 1.2;
  unsigned degree = 1, gauss = 2;
};

// Reads and checks every section (throws InputError naming the key).
MultiscaleInput read_multiscale_input(const SceneParameters& prm, const RunOptions& options);
// Folder of prepared REVs: REV/Library, else $MESOGRAN_REV_LIBRARY, else the user cache.
std::string library_dir(const SceneParameters& prm);

} // namespace mesogran::app
