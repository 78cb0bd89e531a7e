// Local second-gradient continuum (Chambon, Caillerie & Matsushima 2001; Matsushima, Chambon &
// Caillerie 2002), issue 19 item 3: a regularised plane-strain solid whose shear bands keep a
// width set by a material length instead of the cell size. Mixed u-v-lambda formulation:
//   find u (Q2), v ~ grad u (Q1, a 2x2 tensor field) and lambda (Q0, its Lagrange multiplier)
//   with, for every virtual u*, v*, lambda*,
//     int sigma : grad u* + Sigma : grad v* - lambda : (grad u* - v*)  =  int f.u* + int t.u*
//     int lambda* : (grad u - v)                                         =  0
// sigma from a first-gradient law of the small strain sym(grad u) (a ConstitutiveLaw, or any
// PointLaw: an REV per Gauss point, coupling/), and the elastic
// second-gradient law Sigma_ijk = D dv_ij/dx_k (the one-parameter law of Matsushima et al.);
// D (N, i.e. Pa m^2) sets an internal length ~ sqrt(D / G); it must be positive (D = 0 leaves
// v undetermined between the cell means that lambda fixes).
// The Newton system is the saddle point of those three fields (symmetric for an associated
// law), solved by MUMPS, with the residual backtracking of QuasiStaticSolid and, for a rough
// law (REVs), its NewtonSettings' correction criterion (on the displacement dofs), noise
// floor criterion and stabilisation.
#pragma once

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/quadrature_point_data.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/petsc_sparse_matrix.h>
#include <deal.II/lac/petsc_vector.h>

#include <cmath>
#include <functional>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "fem/constitutive.hpp"
#include "fem/point_history.hpp"
#include "fem/point_law.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem {

// A PETSc option set for one scope, unless the user gave it (PETSC_OPTIONS, kept): cleared on
// leaving, so that solvers elsewhere keep PETSc's default.
class ScopedPetscOption {
public:
  ScopedPetscOption(const char* name, const char* value);
  ~ScopedPetscOption();
  ScopedPetscOption(const ScopedPetscOption&) = delete;
  ScopedPetscOption& operator=(const ScopedPetscOption&) = delete;

private:
  std::string name_;
  bool set_ = false;
};

class SecondGradientSolid {
public:
  // law and tria must outlive the solver; density kg/m^3; modulus D of Sigma = D grad v (N).
  // bcs act on u only (v and lambda carry natural conditions: no double traction).
  SecondGradientSolid(Triangulation& tria, const ConstitutiveLaw& law, double density,
                      double modulus, std::vector<DisplacementBC> bcs, NewtonSettings newton);
  // The same with a law that keeps its points' states itself (an REV per Gauss point),
  // attached at once; it must outlive the solver. Its elastic tangent scales the multiplier.
  SecondGradientSolid(Triangulation& tria, PointLaw& law, double density, double modulus,
                      std::vector<DisplacementBC> bcs, NewtonSettings newton);

  void set_tractions(std::vector<TractionBC> t) { tractions_ = std::move(t); }
  // Equilibrium under density * gravity and the boundary values, from the committed state; on
  // failure the trial state is the committed one again.
  StepReport solve(const Vec2& gravity);
  // The same under arc-length control (fem/solid.hpp, ArcLengthControl): boundary
  // control.boundary moves by the unknown motion (m, along control.direction; the committed
  // motion on entry, the converged one on success), the step as long as control.length in
  // root-mean-square dof change, in the direction of the last committed step. Needs one.
  StepReport solve(double& motion, const ArcLengthControl& control, const Vec2& gravity = Vec2());
  // The same with the body load's factor lambda as the unknown (fem/solid.hpp,
  // LoadArcLengthControl): density * gravity(lambda), every boundary value held; lambda the
  // committed factor on entry, the converged one on success.
  StepReport solve(const std::function<Vec2(double)>& gravity, double& lambda,
                   const LoadArcLengthControl& control);
  // Root-mean-square dof change of the last committed step (all fields), for arc lengths.
  double last_step_rms() const {
    return last_step_.l2_norm() / std::sqrt(static_cast<double>(dof_.n_dofs()));
  }
  // An initial state out of equilibrium (REVs prepared at an estimated geostatic stress), as
  // QuasiStaticSolid::hold_imbalance: keeps the residual of the committed state under gravity
  // (m/s^2), added back to the following solves scaled by set_imbalance_scale (1: the
  // committed state is an equilibrium; 0, the default: the true problem). Kept by save/load.
  void hold_imbalance(const Vec2& gravity);
  void set_imbalance_scale(double s) { imbalance_scale_ = s; }
  // Accepts the last converged solve (a PointLaw gets each point's W2 = dsigma : deps).
  void commit();
  // Locally owned quadrature points in the order a PointLaw sees them.
  std::vector<QuadraturePointKey> point_keys() const;
  // Sets the committed state of every locally owned point from its position (before the
  // first step: an initial stress, a weakened zone).
  void set_initial_states(const std::function<void(const dealii::Point<2>&, MaterialState&)>& f);
  // Total committed displacement at the mesh vertex nearest p (all ranks), m.
  Vec2 displacement_near(const dealii::Point<2>& p) const;
  // Visits every locally owned quadrature point: position, JxW, committed state, and the
  // committed grad u, v and lambda there.
  void for_each_point(
      const std::function<void(const dealii::Point<2>&, double, const MaterialState&,
                               const dealii::Tensor<2, 2>& grad_u, const dealii::Tensor<2, 2>& v,
                               const dealii::Tensor<2, 2>& lambda)>& f) const;
  dealii::types::global_dof_index n_dofs() const { return dof_.n_dofs(); }
  // This rank's committed solution (u, v, lambda), last step and point states, cell by cell, to
  // a binary file (fem/cell_checkpoint.hpp: through path.tmp and renamed). A PointLaw that
  // keeps its points' states itself (an REV per point) saves them on its own.
  void save(const std::string& path) const;
  // Reads the files of save() (every rank's): the same mesh, any partition. Throws InputError
  // (key --resume) for a missing cell or a file of another element.
  void load(const std::vector<std::string>& paths);

private:
  void make_constraints(bool inhomogeneous);
  // rhs = f_ext - f_int at the step increment du (and the tangent when matrix); returns the
  // force scale of the convergence test.
  // With motion_rate (and matrix): also -K_fc e_c of motion's unit motion e into it. With
  // load_rate: also the body load of density * rate (its derivative by the gravity factor).
  double assemble(bool matrix, const dealii::PETScWrappers::MPI::Vector& du, const Vec2& gravity,
                  const dealii::AffineConstraints<double>& constraints,
                  dealii::PETScWrappers::MPI::Vector* motion_rate = nullptr,
                  dealii::PETScWrappers::MPI::Vector* load_rate = nullptr, const Vec2& rate = {});
  // The callbacks of an arc-length step at the body load gravity(parameter); with body_load
  // the parameter is the load's factor, else a boundary's motion (gravity then constant).
  ArcLengthSystem arc_length_system(std::function<Vec2(double)> gravity, bool body_load);
  // The homogeneous constraints with boundary bc's values the unit motion along direction.
  void make_motion_constraints(unsigned bc, const Vec2& direction);
  // The constraints of bcs from the committed displacement (ghosted) into c.
  void fill_constraints(const std::vector<DisplacementBC>& bcs,
                        const dealii::PETScWrappers::MPI::Vector& committed, bool inhomogeneous,
                        dealii::AffineConstraints<double>& c) const;
  // MUMPS on each (x, b) with one factorisation of the tangent.
  void linear_solve(
      std::initializer_list<
          std::pair<dealii::PETScWrappers::MPI::Vector*, const dealii::PETScWrappers::MPI::Vector*>>
          systems);
  // The noise floor's probe sum at step_ (fem/noise_floor.hpp), states left at step_'s.
  void probe_residuals(const Vec2& gravity, dealii::PETScWrappers::MPI::Vector& sum);
  // The correction criterion (NewtonSettings::correction_tolerance) after iteration it, with
  // the states then set at step_; true when it ended the step (report says how).
  bool small_correction(double correction, unsigned it, const Vec2& gravity, StepReport& report);
  void revert();
  // StepReport::stabilisation_share of step_ under density * gravity (collective).
  double stabilisation_share(const Vec2& gravity) const;
  // r with its stabilisation share when it converged, for returning (collective).
  StepReport finished(StepReport r, const Vec2& gravity) const;
  // L2 norm of x's displacement dofs, all ranks (collective).
  double u_norm(const dealii::PETScWrappers::MPI::Vector& x) const;

  void setup();

  MPI_Comm comm_;
  Triangulation& tria_;
  PointwiseLaw pointwise_; // the ConstitutiveLaw of the first constructor
  PointLaw* law_;          // pointwise_ or the PointLaw of the second
  // Of every locally owned point, in point_keys() order: committed states, this assembly's
  // increments (and gradients, for a law that wants them) and responses.
  std::vector<MaterialState> committed_;
  std::vector<Tensor2> increments_;
  std::vector<dealii::Tensor<2, 2>> gradients_;
  std::vector<MaterialResponse> responses_;
  double density_, modulus_;
  dealii::FESystem<2> fe_;
  dealii::QGauss<2> quadrature_;
  dealii::DoFHandler<2> dof_;
  std::vector<DisplacementBC> bcs_;
  std::vector<TractionBC> tractions_;
  NewtonSettings newton_;
  // The dofs of lambda are lambda / lambda_scale_ (the law's elastic shear modulus): its rows
  // and columns then weigh like the displacement's, where with D << G l^2 of a cell the
  // unscaled saddle point was too ill-conditioned for MUMPS's pivoting.
  double lambda_scale_;
  dealii::IndexSet owned_, relevant_;
  dealii::IndexSet u_dofs_; // locally owned displacement dofs (the correction criterion)
  dealii::AffineConstraints<double> homogeneous_, inhomogeneous_, motion_;
  dealii::PETScWrappers::MPI::SparseMatrix tangent_;
  dealii::PETScWrappers::MPI::Vector rhs_, step_, total_, last_step_;
  dealii::PETScWrappers::MPI::Vector imbalance_; // hold_imbalance's residual (empty: none)
  double imbalance_scale_ = 0;
  PointStorage history_;
};

} // namespace mesogran::fem
