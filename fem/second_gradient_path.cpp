// Arc-length-controlled load steps of SecondGradientSolid (issue 19 items 3 and 4): the
// regularised solid past its peak, with QuasiStaticSolid's iterations (fem/arc_length.hpp);
// t, the last committed step, holds u, v and lambda.
#include <deal.II/base/mpi.h>
#include <deal.II/dofs/dof_tools.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "base/error.hpp"
#include "fem/arc_length.hpp"
#include "fem/boundary.hpp"
#include "fem/noise_floor.hpp"
#include "fem/second_gradient.hpp"

namespace mesogran::fem {

void SecondGradientSolid::make_motion_constraints(unsigned bc, const Vec2& direction) {
  // The lines of homogeneous_, with the moving boundary's inhomogeneity the unit motion and
  // every other boundary value held.
  const dealii::PETScWrappers::MPI::Vector zero(owned_, relevant_, comm_);
  fill_constraints(unit_motion_bcs(bcs_, bc, direction), zero, true, motion_);
}

StepReport SecondGradientSolid::solve(double& motion, const ArcLengthControl& control,
                                      const Vec2& gravity) {
  make_constraints(false);
  ArcLengthSystem sys;
  sys.assemble = [&](const dealii::PETScWrappers::MPI::Vector& st, double,
                     dealii::PETScWrappers::MPI::Vector& r) {
    return assemble(true, st, gravity, homogeneous_, &r);
  };
  sys.rhs = &rhs_;
  sys.solve = [&](dealii::PETScWrappers::MPI::Vector& d, dealii::PETScWrappers::MPI::Vector& a,
                  const dealii::PETScWrappers::MPI::Vector& r) {
    linear_solve({{&d, &rhs_}, {&a, &r}});
    homogeneous_.distribute(d);
    motion_.distribute(a);
  };
  sys.probe = [&](double, dealii::PETScWrappers::MPI::Vector& p) { probe_residuals(gravity, p); };
  sys.residual_at = [&](const dealii::PETScWrappers::MPI::Vector& trial, double) {
    const double sc = assemble(false, trial, gravity, homogeneous_);
    return rhs_.l2_norm() / std::max(sc, 1e-300);
  };
  sys.accepts = [&](double residual, StepReport& r) {
    return accept_residual(residual, newton_.tolerance, newton_.noise_factor, r);
  };
  // The correction criterion on the displacement dofs alone (v and lambda have other units).
  sys.small_correction = [&](const dealii::PETScWrappers::MPI::Vector& c, unsigned it, double,
                             StepReport& r) { return small_correction(u_norm(c), it, gravity, r); };
  sys.n_bcs = static_cast<unsigned>(bcs_.size()), sys.n_dofs = dof_.n_dofs();
  sys.make_motion = [&] { make_motion_constraints(control.boundary, control.direction); };
  sys.homogeneous = &homogeneous_, sys.motion = &motion_;
  sys.revert = [&] { revert(); };
  return arc_length_step(sys, newton_, control, last_step_, step_, motion);
}

} // namespace mesogran::fem
