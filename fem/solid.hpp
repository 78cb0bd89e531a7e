// Quasi-static small-strain plane-strain solid under gravity (issue 5): Q_p elements on a
// parallel::distributed::Triangulation, PETSc matrices and vectors, the quadrature-point
// history of step-44, and a Newton iteration with line search on the step's displacement
// increment. The caller drives the load (gravity factor, gravity direction, strength
// reduction) and owns the step control: solve() either converges or reverts to the last
// committed state, and commit() accepts a converged step.
#pragma once

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/base/quadrature_point_data.h>
#include <deal.II/base/tensor.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/petsc_sparse_matrix.h>
#include <deal.II/lac/petsc_vector.h>
#include <deal.II/lac/vector.h>

#include <array>
#include <cmath>
#include <functional>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "fem/constitutive.hpp"
#include "fem/point_history.hpp"
#include "fem/point_law.hpp"

namespace mesogran::fem {

using Triangulation = dealii::parallel::distributed::Triangulation<2>;
using Vec2 = dealii::Tensor<1, 2>;

// Dirichlet condition on boundary id: the x and/or y displacement (m) held at value(p),
// the total displacement at the end of the step (empty: zero).
struct DisplacementBC {
  unsigned id = 0;
  bool x = true, y = true;
  std::function<Vec2(const dealii::Point<2>&)> value;
  // Only the boundary nodes where this holds (empty: all): pins one point, e.g. the centre
  // of a biaxial sample's base against rigid sliding.
  std::function<bool(const dealii::Point<2>&)> where;
};

// Traction (N/m^2, a force per unit area of boundary) on boundary id, from the point and the
// outward unit normal: a confining pressure p is value = -p n.
struct TractionBC {
  unsigned id = 0;
  std::function<Vec2(const dealii::Point<2>&, const Vec2&)> value;
};

// Below this many dofs the direct solver is a sequential LU on every rank (PETSc PCREDUNDANT).
inline constexpr dealii::types::global_dof_index kRedundantLimit = 5000;

// Steps that converge before this iteration are not probed for their noise floor: they pay
// nothing for it.
inline constexpr unsigned kNoiseProbeIteration = 5;

struct NewtonSettings {
  unsigned max_iterations = 30;
  double tolerance = 1e-9; // |residual| over |external or internal forces|
  // > 0: also converged when |correction| <= this x |step displacement| (L2 of the dof
  // vectors), the criterion of Guo & Zhao's FEMxDEM (rtol = 1e-2); the states are then
  // updated to the corrected displacement before the step is accepted.
  double correction_tolerance = 0;
  bool line_search = true;
  // > 0: Anderson acceleration (fem/anderson.hpp) over this many previous iterations, for a
  // tangent that is not the consistent one (an REV's contact tangent); steps without
  // displacement control only.
  unsigned anderson_depth = 0;
  // > 0: a step is also converged when its residual is at most this many times the noise of
  // the law's response (fem/noise_floor.hpp), measured once per step at iteration
  // kNoiseProbeIteration. For a law whose stress is a rough function of the strain (a chaotic
  // DEM sample), below which Newton cannot go; the report says which steps it accepted so.
  double noise_factor = 0;
  // Size of the probe changes of the step that measure the noise, a fraction of the step.
  double noise_probe = 0.25;
  // "mumps" (direct; up to kRedundantLimit dofs a sequential LU on every rank) or "gmres-amg"
  std::string linear_solver = "mumps";
  // > 0 (1/s^2; SecondGradientSolid only): a stabilising body force -density x this x the
  // step's displacement, as though each step's motion were resisted by a spring to the
  // committed state (the proximal point of a viscous pseudo-time step; Abaqus's STABILIZE in
  // spirit). It adds density x this to the tangent's mass-like block, so that Newton
  // contracts where the law's tangent is poor past a peak; the equilibrium it finds is off
  // by that force, whose share of the body load's work each step reports.
  double stabilisation = 0;
};

// Indirect displacement control of a load step (Batoz & Dhatt 1979): the load factor lambda
// of the body load density * gravity(lambda) becomes an unknown, found with the displacement
// so that one displacement component at one vertex changes by a prescribed amount. Unlike
// load control it follows the load through a limit point and past it (the failure load of a
// slope is the peak of lambda). Tractions and boundary values are held during the step.
struct DisplacementControl {
  dealii::Point<2> point; // the vertex nearest this point carries the controlled dof
  unsigned component = 1; // 0: x, 1: y
  double increment = 0;   // m, prescribed change of that displacement over the step
  // Nonzero: the controlled displacement is direction . u at the vertex (direction normalised;
  // component unused), e.g. an advance along the vertex's own last motion.
  Vec2 direction;
  // Start from the last committed step rescaled to the increment, lambda changed by as much of
  // last_load_increment (the arc-length predictor; every boundary value held), when that step
  // moved the controlled displacement the same way: past a peak the first iteration then keeps
  // the plastic points loading, where a start from rest finds elastic unloading.
  bool from_last_step = false;
  double last_load_increment = 0;
};

// Dissipation control of a load step (Gutierrez 2004; Verhoosel, Remmers & Gutierrez 2009;
// fem/dissipation.hpp): one Dirichlet boundary moves rigidly by an unknown amount along
// direction, found so that the step dissipates a prescribed plastic work. Unlike displacement
// control it follows a snap-back, where the platen moves back while a band slides on. Every
// other boundary value and the body load are held over the step; the first iteration
// predicts from the last committed step (which must have dissipated).
struct DissipationControl {
  unsigned boundary = 0;   // index of the moving boundary in the solver's DisplacementBCs
  Vec2 direction{{0, 1}};  // its displacement per unit of the motion (m/m)
  double dissipation = 0;  // J per metre of thickness to dissipate over the step, > 0
  double tolerance = 1e-6; // on |dissipated - dissipation| / dissipation
};

// Arc-length control of a load step (Riks 1979; Crisfield 1981, the normal plane), for any
// point law, an REV's included (dissipation control needs a constant elastic stiffness): one
// Dirichlet boundary moves rigidly by an unknown amount along direction, found so that the
// step's displacement increment du has the projection length sqrt(n) on the last committed
// step t, t . du = |t| length sqrt(n) (n the number of dofs: length is a root-mean-square
// nodal displacement, m). Every correction stays in the plane normal to t. Unlike
// displacement control of the boundary it follows a snap-back, where the platen moves back
// while a band slides on. Every other boundary value and the body load are held.
struct ArcLengthControl {
  unsigned boundary = 0;  // index of the moving boundary in the solver's DisplacementBCs
  Vec2 direction{{0, 1}}; // its displacement per unit of the motion (m/m)
  double length = 0;      // m, > 0
};

// Arc-length control with the body load's factor lambda as the unknown instead of a boundary's
// motion (a slope past its peak under gravity increase or rotation; Crisfield 1981's normal
// plane as in ArcLengthControl): the body load is density * gravity(lambda), every boundary
// value and traction is held. Unlike DisplacementControl of one vertex it follows a snap-back
// of that vertex, and needs no choice of where the mechanism will show.
struct LoadArcLengthControl {
  double length = 0;         // m, > 0: the root-mean-square nodal displacement of the step
  double last_increment = 0; // lambda's change over the last committed step (the predictor)
};

// d gravity / d lambda by central differences (exact for a linear gravity increase).
Vec2 gravity_rate(const std::function<Vec2(double)>& gravity, double lambda);

struct ArcLengthSystem; // fem/arc_length.hpp

struct StepReport {
  bool converged = false;
  unsigned iterations = 0;
  double residual = 0;         // relative residual at exit
  unsigned line_searches = 0;  // iterations whose full Newton step was cut
  unsigned accelerated = 0;    // iterations whose correction the Anderson mixer combined
  double noise = 0;            // relative residual noise measured in the step (0: not measured)
  bool at_noise_floor = false; // converged by the noise criterion, its residual above tolerance
  // NewtonSettings::stabilisation's work over the body load's in the step: int density k
  // |du|^2 / |int density g.du| (0: off)
  double stabilisation_share = 0;
  std::string failure; // why it did not converge
};

// Throws InputError (key Solver/Stabilisation) for a stabilisation outside the
// second-gradient solid (modulus D = 0 picks the classical one).
void check_stabilisation(const NewtonSettings& newton, double modulus);

// How Newton accepted each committed step of a path: its relative residual at exit, the
// residual noise measured in it (0: not measured), 1 where the noise criterion accepted it
// (its residual above the tolerance), its iterations and its stabilisation share. A rough law's
// steps end at different residuals, which a comparison of two runs must see.
struct StepAcceptance {
  std::vector<double> residual, noise, at_noise_floor, iterations;
  std::vector<double> stabilisation_share; // StepReport's
  // Appends the entries of r, a converged step.
  void record(const StepReport& r) {
    residual.push_back(r.residual), noise.push_back(r.noise);
    at_noise_floor.push_back(r.at_noise_floor ? 1 : 0), iterations.push_back(r.iterations);
    stabilisation_share.push_back(r.stabilisation_share);
  }
  std::size_t size() const { return residual.size(); }
  template <class Archive> void serialize(Archive& ar, unsigned) {
    ar& residual& noise& at_noise_floor& iterations& stabilisation_share;
  }
};

// Backtracking on the residual norm: the first s of 1, 1/2, ..., 1/32 with
// residual_at(s) < (1 - 1e-4 s) residual, else 1 (the full step; Newton decides).
double backtrack(double residual, const std::function<double(double)>& residual_at);

// Second-order work of a committed step at the quadrature points, W2 = dsigma : deps (Pa).
struct SecondOrderWork {
  double mean = 0;                   // area-weighted, Pa
  double area_fraction_negative = 0; // of the domain where W2 <= 0
  unsigned points_negative = 0;
  double min_normalised = 1;        // min over points of W2 / (|dsigma| |deps|)
  dealii::Point<2> where_min;       // point of that minimum
  double plastic_area_fraction = 0; // of the domain that flowed plastically in the step
  double dissipation = 0;           // J/m: plastic work of the step (fem/dissipation.hpp); 0 for a
                                    // PointLaw that keeps its own states (an REV)
};

// The in-plane strain of a plane-strain problem as a 3D tensor (zz, xz, yz zero).
inline Tensor2 embed(const dealii::SymmetricTensor<2, 2>& e) {
  Tensor2 out;
  out[0][0] = e[0][0], out[1][1] = e[1][1], out[0][1] = e[0][1];
  return out;
}

class QuasiStaticSolid {
public:
  // law and tria must outlive the solver; density in kg/m^3.
  // periodic_x: the kLeft and kRight boundaries are a periodic pair (make_layer).
  QuasiStaticSolid(Triangulation& tria, const ConstitutiveLaw& law, double density, unsigned degree,
                   std::vector<DisplacementBC> bcs, NewtonSettings newton, bool periodic_x = false,
                   unsigned quadrature_order = 0);
  // quadrature_order: Gauss points per direction (0: degree + 1; Guo & Zhao's REV runs use 2
  // with Q2 elements).
  // The same with a law that keeps its points' states itself, attached at once (use_point_law).
  QuasiStaticSolid(Triangulation& tria, PointLaw& law, double density, unsigned degree,
                   std::vector<DisplacementBC> bcs, NewtonSettings newton, bool periodic_x = false,
                   unsigned quadrature_order = 0);

  // Hands the points to a law that keeps their states itself (one REV per point); it becomes
  // the law of every following step and must outlive the solver.
  void use_point_law(PointLaw& law);
  // Boundary tractions of the following steps (replacing earlier ones).
  void set_tractions(std::vector<TractionBC> t) { tractions_ = std::move(t); }
  // Locally owned quadrature points in the order a PointLaw sees them (reference positions
  // and weights).
  std::vector<QuadraturePointKey> point_keys() const;
  // The same on the committed configuration: moved positions and weights under updated
  // Lagrangian, else point_keys().
  std::vector<QuadraturePointKey> configuration_keys() const;
  // Updated Lagrangian (fem/kinematics.hpp; Guo & Zhao's scheme): each step's strain and spin
  // measured on the configuration of the last commit, equilibrium on the step's own (the
  // reference body load kept: mass is conserved), tractions on the moved boundary, a
  // ConstitutiveLaw's committed stress turned by the step's spin (Hughes & Winget). A PointLaw
  // with its own states gets the spatial gradient increments and set_configuration() after
  // each commit. Call after load() (a resumed run) and before the next step; off: small strain.
  void set_updated_lagrangian(bool on);
  bool updated_lagrangian() const { return updated_lagrangian_; }

  // Equilibrium under the body force density * gravity (m/s^2) and the boundary values, from
  // the committed state. On failure the trial state is the committed one again.
  StepReport solve(const Vec2& gravity);
  // The same under displacement control: gravity(lambda) in m/s^2 (smooth in lambda),
  // lambda the committed load factor on entry and the converged one on success.
  StepReport solve(const std::function<Vec2(double)>& gravity, double& lambda,
                   const DisplacementControl& control);
  // The same under dissipation control: motion, the moving boundary's committed displacement
  // along the direction on entry, is the converged one on success (m). Fails, saying why,
  // when no committed step dissipated yet (always, for an REV law). gravity in m/s^2, held.
  StepReport solve(double& motion, const DissipationControl& control, const Vec2& gravity = Vec2());
  // The same under arc-length control; fails, saying why, when no step is committed yet (the
  // first step is load-controlled). gravity in m/s^2, held.
  StepReport solve(double& motion, const ArcLengthControl& control, const Vec2& gravity = Vec2());
  // The same with the body load's factor lambda as the unknown (LoadArcLengthControl): lambda
  // the committed factor on entry and the converged one on success; fails, saying why, when
  // no step is committed yet.
  StepReport solve(const std::function<Vec2(double)>& gravity, double& lambda,
                   const LoadArcLengthControl& control);
  // An initial state out of equilibrium (REVs prepared at an estimated geostatic stress):
  // keeps the residual of the committed state under gravity (m/s^2) as an imbalance, which the
  // following solves add back scaled by set_imbalance_scale (1: the committed state is an
  // equilibrium; 0, the default: the true problem). Ramping the scale from 1 to 0 brings the
  // out-of-balance force on in steps. Kept by save() and load().
  void hold_imbalance(const Vec2& gravity);
  void set_imbalance_scale(double s) { imbalance_scale_ = s; }
  // Accepts the last converged solve: point states, displacement, and W2 of the step.
  SecondOrderWork commit();
  // The law for the following steps (strength reduction changes it between steps), applied
  // point by point.
  void set_law(const ConstitutiveLaw& law) {
    pointwise_.set(law);
    law_ = &pointwise_;
  }
  // Sets the committed state of every locally owned point from its position, before the first
  // step (an initial stress, a weakened zone); a PointLaw's own states are not touched.
  void set_initial_states(const std::function<void(const dealii::Point<2>&, MaterialState&)>& f);
  // An extra body force field (N/m^3) added to density * gravity (manufactured solutions).
  void set_body_force(std::function<Vec2(const dealii::Point<2>&)> f) {
    body_force_ = std::move(f);
  }
  // L2 norm of u_h - u (m^2... m times m) and energy norm sqrt(int (e_h - e) : C : (e_h - e))
  // of the committed displacement against an exact field and its strain, over all ranks.
  std::pair<double, double>
  errors(const std::function<Vec2(const dealii::Point<2>&)>& u,
         const std::function<dealii::SymmetricTensor<2, 2>(const dealii::Point<2>&)>& strain) const;

  // Total committed displacement at the mesh vertex nearest p (all ranks get it), m.
  Vec2 displacement_near(const dealii::Point<2>& p) const;
  // Visits the committed state of every locally owned quadrature point (position and weight
  // on the committed configuration: moved under updated Lagrangian).
  void for_each_point(const std::function<void(const dealii::Point<2>&, double jxw,
                                               const MaterialState&)>& f) const;
  // The same with the committed displacement gradient du/dX there (reference mesh).
  void for_each_point_with_gradient(
      const std::function<void(const dealii::Point<2>&, double jxw, const MaterialState&,
                               const dealii::Tensor<2, 2>& grad_u)>& f) const;
  // Writes DIR/NAME_NNNN.pvtu (and its .vtu pieces) with the displacement and the cell means
  // of stress, plastic multiplier and the last step's W2; returns the .pvtu file name.
  std::string write_vtu(const std::string& dir, const std::string& name, unsigned index) const;

  // This rank's committed displacement and point states, cell by cell, to a binary file
  // (written through path.tmp and renamed).
  void save(const std::string& path) const;
  // Reads the files of save() (those of every rank that wrote them): the same mesh, any
  // partition. Throws InputError if a locally owned cell is missing.
  void load(const std::vector<std::string>& paths);

  // One rank only: the residual f_ext - f_int at the step increment du (its constrained entries
  // taken as zero: every boundary value held) from the committed state under gravity (m/s^2),
  // and the tangent d f_int / d du there, dense, the constrained rows and columns zero: for
  // checks of the tangent against finite differences. Leaves the trial states at du.
  void linearise(const dealii::Vector<double>& du, const Vec2& gravity,
                 dealii::Vector<double>& residual, dealii::FullMatrix<double>& tangent);
  dealii::types::global_dof_index n_dofs() const { return dof_.n_dofs(); }
  // Root-mean-square nodal displacement of the last committed step, m (the unit of
  // ArcLengthControl::length; collective).
  double last_step_rms() const {
    return last_step_.l2_norm() / std::sqrt(static_cast<double>(dof_.n_dofs()));
  }
  MPI_Comm communicator() const { return comm_; }

private:
  void setup();
  void make_constraints(bool inhomogeneous);
  // The lines of every constraint into c: hanging nodes, the periodic pair, then bcs (their
  // change from committed, ghosted, when inhomogeneous; else zero).
  void fill_constraints(const std::vector<DisplacementBC>& bcs,
                        const dealii::PETScWrappers::MPI::Vector& committed, bool inhomogeneous,
                        dealii::AffineConstraints<double>& c) const;
  // What an assembly computes besides the residual and the tangent (path following).
  struct Extras {
    dealii::PETScWrappers::MPI::Vector* load_rate = nullptr; // body load d/d lambda, density * rate
    Vec2 rate;
    // With the tangent: -K_fc e_c, the load of a unit motion e of motion's inhomogeneities.
    dealii::PETScWrappers::MPI::Vector* motion_rate = nullptr;
    const dealii::AffineConstraints<double>* motion = nullptr;
    dealii::PETScWrappers::MPI::Vector* dissipation_gradient = nullptr; // d dissipation / d du
    bool want_dissipation = false; // compute the step's plastic work, with compliance
    Tensor4 compliance;            // the law's elastic compliance
    double dissipation = 0;        // out: the step's plastic work at du, J/m (all ranks)
  };
  // Assembles rhs = f_ext - f_int (and the tangent when matrix) at the step increment du,
  // updating the trial states; returns the reference force norm for the convergence test.
  double assemble(bool matrix, const dealii::PETScWrappers::MPI::Vector& du, const Vec2& gravity,
                  const dealii::AffineConstraints<double>& constraints, Extras* extras = nullptr);
  // The callbacks of an arc-length step at the body load gravity(parameter); with body_load
  // the parameter is the load's factor, else a boundary's motion (gravity then constant).
  ArcLengthSystem arc_length_system(std::function<Vec2(double)> gravity, bool body_load);
  // The constraints of a unit rigid motion of bcs_[bc] along direction (every other
  // boundary value held), into motion_.
  void make_motion_constraints(unsigned bc, const Vec2& direction);
  // Newton on the step; with control, lambda is an unknown (see DisplacementControl).
  StepReport newton(const std::function<Vec2(double)>& gravity, double& lambda,
                    const DisplacementControl* control);
  // Global x and y dofs of the mesh vertex nearest p (the same on every rank; collective), and
  // a dof's value on all ranks.
  std::array<dealii::types::global_dof_index, 2>
  nearest_vertex_dofs(const dealii::Point<2>& p) const;
  double dof_value(const dealii::PETScWrappers::MPI::Vector& v,
                   dealii::types::global_dof_index dof) const;
  // Solves tangent x = b for every (x, b), with one factorisation (or one AMG set-up).
  void linear_solve(
      std::initializer_list<
          std::pair<dealii::PETScWrappers::MPI::Vector*, const dealii::PETScWrappers::MPI::Vector*>>
          systems);
  void revert();
  // The committed displacement with ghosts.
  dealii::PETScWrappers::MPI::Vector ghosted_total() const;
  // Whether residual ends the step: at most the tolerance, or the noise factor times the
  // floor measured in report; sets report.converged and at_noise_floor when it does.
  bool accepts(double residual, StepReport& report) const;
  // Guo & Zhao's criterion (NewtonSettings::correction_tolerance) after iteration it's
  // correction: false when it does not apply; else the states and the report's residual at
  // step_, and report.converged says whether the step is accepted.
  bool small_correction(double correction, unsigned it, const Vec2& gravity, StepReport& report);
  // r(step_ (1 + 2 p)) - 3 r(step_ (1 + p)) - r(step_ (1 - p)), p = noise_probe, into sum, for
  // residual_noise(); leaves the trial states at the last probe.
  void probe_residuals(const Vec2& gravity, dealii::PETScWrappers::MPI::Vector& sum);

  MPI_Comm comm_;
  Triangulation& tria_;
  PointwiseLaw pointwise_; // the ConstitutiveLaw of the constructor or of set_law
  PointLaw* law_;          // pointwise_ or the law of use_point_law
  // Of every locally owned point, in point_keys() order: the committed states, this
  // iteration's increments and responses, and the W2 of the step being committed.
  std::vector<MaterialState> committed_;
  std::vector<Tensor2> increments_;
  std::vector<dealii::Tensor<2, 2>> gradients_; // when the law wants_gradients()
  std::vector<MaterialResponse> responses_;
  std::vector<double> w2_;
  std::vector<TractionBC> tractions_;
  double density_;
  dealii::FESystem<2> fe_;
  dealii::QGauss<2> quadrature_;
  dealii::DoFHandler<2> dof_;
  std::vector<DisplacementBC> bcs_;
  NewtonSettings newton_;
  bool periodic_x_;
  dealii::IndexSet owned_, relevant_;
  dealii::AffineConstraints<double> homogeneous_, inhomogeneous_, motion_;
  dealii::PETScWrappers::MPI::SparseMatrix tangent_;
  dealii::PETScWrappers::MPI::Vector rhs_, step_, total_; // owned: rhs, step increment, committed u
  dealii::PETScWrappers::MPI::Vector last_step_; // the increment of the last committed step
  double last_dissipation_ = 0;                  // ... and its plastic work, J/m
  dealii::PETScWrappers::MPI::Vector imbalance_; // hold_imbalance's residual (empty: none)
  double imbalance_scale_ = 0;
  PointStorage history_;
  dealii::Vector<float> cell_w2_, cell_w2_normalised_; // last committed step, per active cell
  std::function<Vec2(const dealii::Point<2>&)> body_force_;
  bool updated_lagrangian_ = false;
};

} // namespace mesogran::fem
