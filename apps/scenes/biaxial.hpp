// Drained biaxial test (thesis §4.1.2) on a box sample prepared by radius growth and friction
// reduction (§4.1.1): lateral walls stress-controlled at sigma_0, top wall at constant axial
// strain rate, frictionless walls.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include "apps/parameters.hpp"
#include "apps/scenes/scene_run.hpp"

namespace mesogran::app {

void declare_biaxial(dealii::ParameterHandler& ph);
// Runs the scene; returns the process exit code (0 completed, 3 interrupted, 4 blow-up).
int run_biaxial(const SceneParameters& prm, const RunOptions& options);

} // namespace mesogran::app
