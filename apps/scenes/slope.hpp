// Continuum slope (issue 5): a plane-strain slope of linear elastic or Drucker-Prager
// (Mohr-Coulomb matched) material, loaded by gravity increase, rotation of the gravity
// vector (as in the DEM tilt test) or strength reduction, step by step with adaptive steps,
// until the end of the loading or the loss of equilibrium (Newton fails at the smallest
// step). Writes timeseries.csv, slope_summary.json, VTU/PVTU fields with slope.pvd, plots and
// checkpoints (--resume). Runs serial or under mpirun -n N.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include "apps/parameters.hpp"
#include "apps/scenes/scene_run.hpp"
#include "fem/solid.hpp"

namespace mesogran::app {

void declare_slope(dealii::ParameterHandler& ph);
// Gravity (m/s^2) at load level: factor x magnitude for gravity-increase, rotated by level
// degrees towards +x for gravity-rotation, the magnitude straight down otherwise.
fem::Vec2 gravity_of_loading(const std::string& loading, double gravity, double level);
// Runs the scene; returns the process exit code (0 completed, 2 bad input).
int run_slope(const SceneParameters& prm, const RunOptions& options);

} // namespace mesogran::app
