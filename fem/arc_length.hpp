// The Newton iterations of an arc-length-controlled load step (issue 19 items 3 and 4), shared
// by QuasiStaticSolid (fem/solid_arc_length.cpp) and SecondGradientSolid
// (fem/second_gradient_path.cpp). Each iteration solves, with one tangent, for the correction
// a at a fixed boundary motion and for the response b to a unit motion of the moving boundary
// (or to a unit change of the body load's factor, for a slope under gravity); the parameter's
// correction dl then keeps the iterate on the plane t . du = target, t the last committed step.
#pragma once

#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/petsc_vector.h>

#include <functional>

#include "fem/solid.hpp"

namespace mesogran::fem {

// What the iterations ask of a solver; every vector is locally owned. The path parameter is a
// boundary's motion (inside the dofs: step carries it) or, with body_load, the factor of the
// body load (outside them: the functions get its value).
struct ArcLengthSystem {
  using Vector = dealii::PETScWrappers::MPI::Vector;
  // rhs = f_ext - f_int at step and parameter value load (and the tangent, and rate = d rhs /
  // d parameter: -K_fc e_c of the unit motion, or the unit body load); returns the force scale
  // of the convergence test.
  std::function<double(const Vector& step, double load, Vector& rate)> assemble;
  const Vector* rhs = nullptr; // what assemble fills
  // delta = K^-1 rhs and along = K^-1 rate, each with its constraints distributed.
  std::function<void(Vector& delta, Vector& along, const Vector& rate)> solve;
  // The noise floor's probe sum at the solver's step and parameter value (fem/noise_floor.hpp).
  std::function<void(double load, Vector& probes)> probe;
  // Relative residual at a trial step and parameter value (backtracking).
  std::function<double(const Vector& trial, double load)> residual_at;
  // Newton's acceptance of a residual (tolerance or noise floor); sets the report.
  std::function<bool(double residual, StepReport& report)> accepts;
  // The correction criterion after iteration it for a correction of size s delta (the solver
  // measures it); true when it ended the step.
  std::function<bool(const Vector& correction, unsigned it, double load, StepReport& report)>
      small_correction;
  // The body load's factor is the parameter (make_motion, motion and n_bcs unused); last_load
  // is its change over last_step (the predictor's).
  bool body_load = false;
  double last_load = 0;
  unsigned n_bcs = 0;                         // displacement BCs of the solver
  dealii::types::global_dof_index n_dofs = 0; // all fields
  std::function<void()> make_motion;          // fills *motion for the control (a valid BC)
  const dealii::AffineConstraints<double>* homogeneous = nullptr;
  const dealii::AffineConstraints<double>* motion = nullptr;
  std::function<void()> revert; // the trial states back to the committed ones
};

// One arc-length step: checks the control (InputError), predicts from last_step (t) rescaled
// to the length asked for, iterates; step is the solver's step increment, motion the
// parameter's committed value on entry (the moving boundary's motion, or the body load's
// factor) and the converged one on success. On failure the trial state is the committed one
// again (sys.revert).
StepReport arc_length_step(const ArcLengthSystem& sys, const NewtonSettings& newton,
                           const ArcLengthControl& control,
                           const dealii::PETScWrappers::MPI::Vector& last_step,
                           dealii::PETScWrappers::MPI::Vector& step, double& motion);

// The same with the body load's factor as the parameter (sys.body_load): lambda the committed
// factor on entry, the converged one on success.
StepReport load_arc_length_step(ArcLengthSystem sys, const NewtonSettings& newton,
                                const LoadArcLengthControl& control,
                                const dealii::PETScWrappers::MPI::Vector& last_step,
                                dealii::PETScWrappers::MPI::Vector& step, double& lambda);

} // namespace mesogran::fem
