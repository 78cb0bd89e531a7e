// Multiscale FEM x DEM (issue 6): the plane-strain continuum model of fem/ with a periodic
// DEM sample (coupling/Rev) at every Gauss point. Two geometries: Guo & Zhao's biaxial sample
// (8 x 16 elements, 2 x 2 Gauss points (Q1: Q2 with 2 x 2 has spurious modes), smooth platens,
// confining traction on the sides) and a slope (gravity increase or rotation, under a surface
// traction equal to the REVs' confinement, which holds their initial isotropic stress in
// equilibrium). Every REV also reports its meso-analysis (loops, meso W2, kinetic energy, bursts)
// beside the macro W2 of its Gauss point. Writes timeseries.csv, Gauss-point fields
// (fields/gauss_*.pvtu, gauss.pvd), mesh fields (mesh.pvd), multiscale_report.json (macro vs meso
// W2), checkpoints and plots. Runs serial or under mpirun -n N, with threads inside each rank.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include "apps/parameters.hpp"
#include "apps/scenes/continuum_run.hpp"
#include "apps/scenes/scene_run.hpp"

namespace mesogran::app {

void declare_multiscale(dealii::ParameterHandler& ph);
// Runs the scene; returns the process exit code (0 completed, 2 bad input, 4 no step, 9 stopped
// at the limit).
int run_multiscale(const SceneParameters& prm, const RunOptions& options);

} // namespace mesogran::app
