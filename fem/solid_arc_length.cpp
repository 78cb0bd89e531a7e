// Arc-length-controlled load steps of QuasiStaticSolid (issue 19 item 4): the path following
// of a multiscale biaxial test through the point where a platen-controlled step finds no
// equilibrium; the iterations are fem/arc_length.hpp's, one factorisation for both solves.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/error.hpp"
#include "fem/arc_length.hpp"
#include "fem/noise_floor.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem {

StepReport QuasiStaticSolid::solve(double& motion, const ArcLengthControl& control,
                                   const Vec2& gravity) {
  if (newton_.anderson_depth > 0)
    throw InputError("Anderson acceleration is for steps without path following");
  ArcLengthSystem sys;
  sys.assemble = [&](const dealii::PETScWrappers::MPI::Vector& st,
                     dealii::PETScWrappers::MPI::Vector& r) {
    Extras x;
    x.motion = &motion_, x.motion_rate = &r;
    return assemble(true, st, gravity, homogeneous_, &x);
  };
  sys.rhs = &rhs_;
  sys.solve = [&](dealii::PETScWrappers::MPI::Vector& d, dealii::PETScWrappers::MPI::Vector& a,
                  const dealii::PETScWrappers::MPI::Vector& r) {
    linear_solve({{&d, &rhs_}, {&a, &r}});
    homogeneous_.distribute(d);
    motion_.distribute(a);
  };
  sys.probe = [&](dealii::PETScWrappers::MPI::Vector& p) { probe_residuals(gravity, p); };
  sys.residual_at = [&](const dealii::PETScWrappers::MPI::Vector& trial) {
    const double st = assemble(false, trial, gravity, homogeneous_);
    return rhs_.l2_norm() / std::max(st, 1e-300);
  };
  sys.accepts = [&](double residual, StepReport& r) { return accepts(residual, r); };
  sys.small_correction = [&](const dealii::PETScWrappers::MPI::Vector& c, unsigned it,
                             StepReport& r) {
    return small_correction(c.l2_norm(), it, gravity, r);
  };
  sys.n_bcs = static_cast<unsigned>(bcs_.size()), sys.n_dofs = dof_.n_dofs();
  sys.make_motion = [&] { make_motion_constraints(control.boundary, control.direction); };
  sys.homogeneous = &homogeneous_, sys.motion = &motion_;
  sys.revert = [&] { revert(); };
  return arc_length_step(sys, newton_, control, last_step_, step_, motion);
}

} // namespace mesogran::fem
