// Gravity tilt test (thesis §5.1): a prepared sample in a rigid box (rbc) or periodic in x
// (pbc), gravity switched on, the grains touching the bottom fixed, the top wall lifted
// (rbc), then the gravity vector rotated at constant angular velocity up to the final angle.
// Reports the inertial number (5.1, 5.2), the phi_80 porosity (5.4), layer stresses (5.3) and
// the angle at which the layer leaves the quasi-static regime.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include "apps/parameters.hpp"
#include "apps/scenes/scene_run.hpp"

namespace mesogran::app {

void declare_tilt(dealii::ParameterHandler& ph);
// Runs the scene; returns the process exit code (0 completed, 3 interrupted, 4 blow-up).
int run_tilt(const SceneParameters& prm, const RunOptions& options);

} // namespace mesogran::app
