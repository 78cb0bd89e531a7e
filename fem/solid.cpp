#include "fem/solid.hpp"

#include "base/error.hpp"
#include "fem/anderson.hpp"
#include "fem/boundary.hpp"
#include "fem/dissipation.hpp"
#include "fem/geometry.hpp"
#include "fem/kinematics.hpp"
#include "fem/noise_floor.hpp"

#include <deal.II/base/mpi.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q1.h>
#include <deal.II/grid/filtered_iterator.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/petsc_precondition.h>
#include <deal.II/lac/petsc_solver.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/numerics/vector_tools.h>

#include <petscksp.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace mesogran::fem {

double backtrack(double residual, const std::function<double(double)>& residual_at) {
  double s = 1;
  for (int cut = 0; cut < 6; ++cut, s *= 0.5) {
    const double r = residual_at(s);
    if (std::isfinite(r) && r < (1 - 1e-4 * s) * residual) return s;
  }
  return 1; // no decrease found: take the full step, let Newton decide
}

QuasiStaticSolid::QuasiStaticSolid(Triangulation& tria, const ConstitutiveLaw& law, double density,
                                   unsigned degree, std::vector<DisplacementBC> bcs,
                                   NewtonSettings newton, bool periodic_x,
                                   unsigned quadrature_order)
    : comm_(tria.get_communicator()), tria_(tria), pointwise_(law), law_(&pointwise_),
      density_(density), fe_(dealii::FE_Q<2>(degree), 2),
      quadrature_(quadrature_order ? quadrature_order : degree + 1), dof_(tria),
      bcs_(std::move(bcs)), newton_(std::move(newton)), periodic_x_(periodic_x) {
  setup();
}

QuasiStaticSolid::QuasiStaticSolid(Triangulation& tria, PointLaw& law, double density,
                                   unsigned degree, std::vector<DisplacementBC> bcs,
                                   NewtonSettings newton, bool periodic_x,
                                   unsigned quadrature_order)
    : comm_(tria.get_communicator()), tria_(tria), law_(&law), density_(density),
      fe_(dealii::FE_Q<2>(degree), 2),
      quadrature_(quadrature_order ? quadrature_order : degree + 1), dof_(tria),
      bcs_(std::move(bcs)), newton_(std::move(newton)), periodic_x_(periodic_x) {
  setup();
  use_point_law(law);
}

void check_stabilisation(const NewtonSettings& newton, double modulus) {
  if (newton.stabilisation > 0 && !(modulus > 0))
    throw InputError("the stabilisation acts in the second-gradient solid only (mesogran "
                     "localisation with a modulus D > 0)",
                     {}, 0, "Solver/Stabilisation");
}

void QuasiStaticSolid::setup() {
  check_stabilisation(newton_, 0);
  dof_.distribute_dofs(fe_);
  owned_ = dof_.locally_owned_dofs();
  dealii::DoFTools::extract_locally_relevant_dofs(dof_, relevant_);
  make_constraints(false);
  dealii::DynamicSparsityPattern dsp(relevant_);
  dealii::DoFTools::make_sparsity_pattern(dof_, dsp, homogeneous_, false);
  dealii::SparsityTools::distribute_sparsity_pattern(dsp, owned_, comm_, relevant_);
  tangent_.reinit(owned_, owned_, dsp, comm_);
  rhs_.reinit(owned_, comm_);
  step_.reinit(owned_, comm_);
  total_.reinit(owned_, comm_);
  last_step_.reinit(owned_, comm_);
  const std::size_t points = initialize_history(tria_, quadrature_.size(), history_);
  committed_.resize(points);
  increments_.resize(points);
  responses_.resize(points);
  w2_.resize(points);
  cell_w2_.reinit(tria_.n_active_cells());
  cell_w2_normalised_.reinit(tria_.n_active_cells());
}

std::vector<QuadraturePointKey> QuasiStaticSolid::point_keys() const {
  return point_keys_of(dof_, fe_, quadrature_);
}

void QuasiStaticSolid::use_point_law(PointLaw& law) {
  attach_point_law(law, point_keys(), dof_, history_);
  law_ = &law;
}

// Homogeneous: every Newton correction after the first keeps the boundary values. The first
// correction of a step carries the change of the boundary values over the step.
void QuasiStaticSolid::make_constraints(bool inhomogeneous) {
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = total_;
  fill_constraints(bcs_, ghosted, inhomogeneous, inhomogeneous ? inhomogeneous_ : homogeneous_);
}

void QuasiStaticSolid::fill_constraints(const std::vector<DisplacementBC>& bcs,
                                        const dealii::PETScWrappers::MPI::Vector& committed,
                                        bool inhomogeneous,
                                        dealii::AffineConstraints<double>& c) const {
  c.clear();
  c.reinit(relevant_);
  dealii::DoFTools::make_hanging_node_constraints(dof_, c);
  if (periodic_x_) dealii::DoFTools::make_periodicity_constraints(dof_, kLeft, kRight, 0, c);
  add_displacement_constraints(dof_, bcs, relevant_, committed, inhomogeneous, c);
  c.close();
}

double QuasiStaticSolid::assemble(bool matrix, const dealii::PETScWrappers::MPI::Vector& du,
                                  const Vec2& gravity,
                                  const dealii::AffineConstraints<double>& constraints,
                                  Extras* extras) {
  if (matrix) tangent_ = 0;
  rhs_ = 0;
  dealii::PETScWrappers::MPI::Vector* load_rate = extras ? extras->load_rate : nullptr;
  dealii::PETScWrappers::MPI::Vector* motion_rate =
      extras && matrix && extras->motion ? extras->motion_rate : nullptr;
  dealii::PETScWrappers::MPI::Vector* gradient_out =
      extras && extras->want_dissipation ? extras->dissipation_gradient : nullptr;
  const Vec2 rate = extras ? extras->rate : Vec2();
  if (load_rate) *load_rate = 0;
  if (motion_rate) *motion_rate = 0;
  if (gradient_out) *gradient_out = 0;
  double dissipation = 0;
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = du;
  // Updated Lagrangian (fem/kinematics.hpp): the committed and the trial configuration.
  const bool ul = updated_lagrangian_;
  dealii::PETScWrappers::MPI::Vector at_commit, at_trial;
  if (ul) {
    at_commit = ghosted_total();
    dealii::PETScWrappers::MPI::Vector sum(owned_, comm_);
    sum = total_;
    sum += du;
    at_trial.reinit(owned_, relevant_, comm_);
    at_trial = sum;
  }
  dealii::FEValues<2> fv(fe_, quadrature_,
                         dealii::update_values | dealii::update_gradients |
                             dealii::update_JxW_values | dealii::update_quadrature_points);
  const dealii::FEValuesExtractors::Vector u(0);
  const unsigned n = fe_.n_dofs_per_cell(), nq = quadrature_.size();
  dealii::FullMatrix<double> cell_matrix(n, n);
  dealii::Vector<double> cell_rhs(n), cell_rate(n), cell_gradient(n), zero(n);
  std::vector<dealii::types::global_dof_index> dofs(n);
  std::vector<dealii::SymmetricTensor<2, 2>> strain(nq);
  std::vector<dealii::Tensor<2, 2>> gradient(nq), grad_n(nq), grad_t(nq);
  // Symmetric gradients of the shape functions, 3D: B on the configuration of equilibrium,
  // Bn on the one the strain is measured on (the same but under updated Lagrangian).
  std::vector<Tensor2> B(n), Bn(ul ? n : 0);
  const std::vector<Tensor2>& Bs = ul ? Bn : B;
  // Updated Lagrangian: the shape gradients on both configurations, and the change of the
  // turned committed stress with each shape function (the spin's part of the tangent).
  std::vector<dealii::Tensor<2, 2>> G(ul ? n : 0), Gn(ul ? n : 0);
  std::vector<Tensor2> turn(ul ? n : 0);
  double f_ext2 = 0, f_int2 = 0;
  {
    // All points in one call, so that a law can run its samples side by side.
    std::size_t k = 0;
    const bool gradients = law_->wants_gradients();
    const bool rotate = ul && law_ == &pointwise_; // a law with own states turns them itself
    gradients_.resize(gradients ? increments_.size() : 0);
    for (const auto& cell : dof_.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      fv.reinit(cell);
      if (!ul) fv[u].get_function_symmetric_gradients(ghosted, strain);
      if (gradients || ul) fv[u].get_function_gradients(ghosted, gradient);
      if (ul) fv[u].get_function_gradients(at_commit, grad_n);
      const auto points = history_.get_data(cell);
      for (unsigned q = 0; q < nq; ++q, ++k) {
        committed_[k] = points[q]->committed;
        if (!ul) {
          increments_[k] = embed(strain[q]);
          if (gradients) gradients_[k] = gradient[q];
          continue;
        }
        const dealii::Tensor<2, 2> L = kinematics::spatial_increment(gradient[q], grad_n[q]);
        increments_[k] = embed(dealii::symmetrize(L));
        if (gradients) gradients_[k] = L;
        if (rotate) {
          const dealii::Tensor<2, 2> R = kinematics::incremental_rotation(L);
          committed_[k].stress = kinematics::rotate_in_plane(committed_[k].stress, R);
          committed_[k].plastic_strain =
              kinematics::rotate_in_plane(committed_[k].plastic_strain, R);
        }
      }
    }
    update_all_points(*law_, committed_, increments_, gradients_, responses_, comm_);
  }
  // A ConstitutiveLaw's stress depends on its turned committed stress through the elastic
  // predictor only, so d sigma / d sigma_n = C_t : C_e^-1 (exact for the laws of fem/).
  const bool turn_tangent = matrix && ul && law_ == &pointwise_;
  const Tensor4 compliance =
      turn_tangent ? dealii::invert(pointwise_.elastic_tangent()) : Tensor4();
  dealii::FEFaceValues<2> ffv(fe_, dealii::QGauss<1>(fe_.degree + 1),
                              dealii::update_values | dealii::update_JxW_values |
                                  dealii::update_quadrature_points | dealii::update_normal_vectors |
                                  (ul ? dealii::update_gradients : dealii::update_default));
  std::size_t k = 0;
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    if (ul) {
      fv[u].get_function_gradients(at_commit, grad_n);
      fv[u].get_function_gradients(at_trial, grad_t);
    }
    cell_matrix = 0;
    cell_rhs = 0;
    cell_rate = 0;
    cell_gradient = 0;
    const auto points = history_.get_data(cell);
    for (unsigned q = 0; q < nq; ++q, ++k) {
      const MaterialResponse& r = responses_[k];
      points[q]->trial = r.state;
      // The mass of a point is its reference one (rho_0 dX): jxw0 weighs the body load.
      const double jxw0 = fv.JxW(q);
      dealii::Tensor<2, 2> Fn_inv, Ft_inv;
      double jxw = jxw0; // on the configuration of equilibrium
      if (ul) {
        const dealii::Tensor<2, 2> Ft = kinematics::deformation_gradient(grad_t[q]);
        Fn_inv = dealii::invert(kinematics::deformation_gradient(grad_n[q]));
        Ft_inv = dealii::invert(Ft);
        jxw = jxw0 * dealii::determinant(Ft);
      }
      Tensor2 dissipation_rate; // d (plastic work) / d strain at this point
      if (extras && extras->want_dissipation) {
        const Tensor2& s0 = committed_[k].stress;
        dissipation +=
            step_dissipation(s0, r.state.stress, increments_[k], extras->compliance) * jxw;
        if (gradient_out)
          dissipation_rate = step_dissipation_gradient(s0, r.state.stress, increments_[k],
                                                       r.tangent, extras->compliance);
      }
      Vec2 b = density_ * gravity;
      if (body_force_) b += body_force_(fv.quadrature_point(q));
      for (unsigned i = 0; i < n; ++i) {
        if (!ul) {
          B[i] = embed(fv[u].symmetric_gradient(i, q));
          continue;
        }
        const dealii::Tensor<2, 2> g = fv[u].gradient(i, q);
        G[i] = g * Ft_inv, Gn[i] = g * Fn_inv;
        B[i] = embed(dealii::symmetrize(G[i]));
        Bn[i] = embed(dealii::symmetrize(Gn[i]));
      }
      if (turn_tangent) {
        const dealii::Tensor<2, 2> L =
            kinematics::spatial_increment(grad_t[q] - grad_n[q], grad_n[q]);
        const Tensor4 M = r.tangent * compliance;
        const kinematics::RotatedStressDerivative turned(points[q]->committed.stress, L);
        for (unsigned j = 0; j < n; ++j)
          turn[j] = M * turned.along(Gn[j]);
      }
      for (unsigned i = 0; i < n; ++i) {
        const double fi = B[i] * r.state.stress * jxw;    // internal force
        const double bi = (fv[u].value(i, q) * b) * jxw0; // body force
        cell_rhs(i) += bi - fi;
        if (load_rate) cell_rate(i) += (fv[u].value(i, q) * rate) * density_ * jxw0;
        if (gradient_out) cell_gradient(i) += (Bs[i] * dissipation_rate) * jxw;
        f_ext2 += bi * bi, f_int2 += fi * fi; // per-cell magnitudes: a scale, not a norm
        if (!matrix) continue;
        // Row i of B^T D (D need not be symmetric): the material part.
        const Tensor2 DBi = B[i] * r.tangent;
        for (unsigned j = 0; j < n; ++j)
          cell_matrix(i, j) += DBi * Bs[j] * jxw;
        if (!ul) continue;
        // The change of the configuration with du (the initial-stress part, of order
        // sigma / D against the material one) and of the committed stress's turn: Guo &
        // Zhao's FEMxDEM leaves both out, and Newton then stalls near a limit load.
        for (unsigned j = 0; j < n; ++j)
          cell_matrix(i, j) += (kinematics::initial_stress_stiffness(G[i], G[j], r.state.stress) +
                                (turn_tangent ? B[i] * turn[j] : 0.0)) *
                               jxw;
      }
    }
    add_tractions(cell, ffv, u, tractions_, cell_rhs, f_ext2, ul ? &at_trial : nullptr,
                  matrix && ul ? &cell_matrix : nullptr);
    cell->get_dof_indices(dofs);
    if (load_rate) homogeneous_.distribute_local_to_global(cell_rate, dofs, *load_rate);
    if (motion_rate)
      extras->motion->distribute_local_to_global(zero, dofs, *motion_rate, cell_matrix);
    if (gradient_out) gradient_out->add(dofs, cell_gradient); // unconstrained: a plain derivative
    if (matrix)
      constraints.distribute_local_to_global(cell_matrix, cell_rhs, dofs, tangent_, rhs_);
    else
      constraints.distribute_local_to_global(cell_rhs, dofs, rhs_);
  }
  if (matrix) tangent_.compress(dealii::VectorOperation::add);
  rhs_.compress(dealii::VectorOperation::add);
  if (imbalance_scale_ != 0 && imbalance_.size() == rhs_.size())
    rhs_.add(-imbalance_scale_, imbalance_);
  if (load_rate) load_rate->compress(dealii::VectorOperation::add);
  if (motion_rate) motion_rate->compress(dealii::VectorOperation::add);
  if (gradient_out) gradient_out->compress(dealii::VectorOperation::add);
  if (extras && extras->want_dissipation)
    extras->dissipation = dealii::Utilities::MPI::sum(dissipation, comm_);
  const double scale = dealii::Utilities::MPI::sum(std::max(f_ext2, f_int2), comm_);
  return std::sqrt(scale);
}

void QuasiStaticSolid::linear_solve(
    std::initializer_list<
        std::pair<dealii::PETScWrappers::MPI::Vector*, const dealii::PETScWrappers::MPI::Vector*>>
        systems) {
  // Every right-hand side reuses the first one's factorisation (or AMG set-up).
  if (newton_.linear_solver == "mumps" && dof_.n_dofs() <= kRedundantLimit) {
    // A small system (a few REV elements): every rank factors the whole matrix with PETSc's
    // sequential LU (PCREDUNDANT). MUMPS's parallel set-up costs 2.3 ms for 30 dofs, as much
    // as an REV call.
    KSP ksp;
    PC pc;
    PetscErrorCode ierr = KSPCreate(comm_, &ksp);
    ierr = ierr ? ierr : KSPSetOperators(ksp, tangent_, tangent_);
    ierr = ierr ? ierr : KSPSetType(ksp, KSPPREONLY);
    ierr = ierr ? ierr : KSPGetPC(ksp, &pc);
    ierr = ierr ? ierr : PCSetType(pc, PCREDUNDANT);
    KSPConvergedReason reason = KSP_CONVERGED_ITERATING;
    for (const auto& [x, b] : systems) {
      ierr = ierr ? ierr : KSPSolve(ksp, *b, *x);
      if (!ierr) KSPGetConvergedReason(ksp, &reason);
      if (reason < 0) break;
    }
    KSPDestroy(&ksp);
    if (ierr || reason < 0)
      throw NumericalError("the redundant LU solve failed (PETSc error " + std::to_string(ierr) +
                           ", reason " + std::to_string(reason) + ")");
    return;
  }
  if (newton_.linear_solver == "mumps") {
    dealii::SolverControl control(1, 0);
    dealii::PETScWrappers::SparseDirectMUMPS solver(control, comm_); // keeps its KSP
    for (const auto& [x, b] : systems)
      solver.solve(tangent_, *x, *b);
    return;
  }
  dealii::PETScWrappers::PreconditionBoomerAMG::AdditionalData data;
  data.symmetric_operator = false;
  dealii::PETScWrappers::PreconditionBoomerAMG amg(tangent_, data);
  for (const auto& [x, b] : systems) {
    dealii::SolverControl control(2000, 1e-12 * b->l2_norm());
    dealii::PETScWrappers::SolverGMRES solver(control, comm_);
    solver.solve(tangent_, *x, *b, amg);
  }
}

void QuasiStaticSolid::revert() {
  step_ = 0;
  law_->revert_points();
  for (const auto& cell : tria_.active_cell_iterators())
    if (cell->is_locally_owned())
      for (const auto& p : history_.get_data(cell))
        p->revert();
}

void QuasiStaticSolid::hold_imbalance(const Vec2& gravity) {
  make_constraints(true);
  step_ = 0;
  imbalance_scale_ = 0;
  assemble(false, step_, gravity, homogeneous_, nullptr);
  imbalance_.reinit(owned_, comm_);
  imbalance_ = rhs_;
  law_->revert_points(); // the zero increment ran no point; nothing to keep
}

Vec2 gravity_rate(const std::function<Vec2(double)>& gravity, double lambda) {
  const double h = 1e-6 * std::max(1.0, std::fabs(lambda));
  return (gravity(lambda + h) - gravity(lambda - h)) / (2 * h);
}

StepReport QuasiStaticSolid::solve(const Vec2& gravity) {
  double lambda = 0;
  return newton([gravity](double) { return gravity; }, lambda, nullptr);
}

StepReport QuasiStaticSolid::solve(const std::function<Vec2(double)>& gravity, double& lambda,
                                   const DisplacementControl& control) {
  return newton(gravity, lambda, &control);
}

std::array<dealii::types::global_dof_index, 2>
QuasiStaticSolid::nearest_vertex_dofs(const dealii::Point<2>& p) const {
  double best = std::numeric_limits<double>::infinity();
  std::array<dealii::types::global_dof_index, 2> dofs{{0, 0}};
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    for (const unsigned v : cell->vertex_indices()) {
      const double d = cell->vertex(v).distance(p);
      if (d >= best) continue;
      best = d;
      for (unsigned c = 0; c < 2; ++c)
        dofs[c] = cell->vertex_dof_index(v, c);
    }
  }
  const auto m = dealii::Utilities::MPI::min_max_avg(best, comm_);
  return dealii::Utilities::MPI::broadcast(comm_, dofs, m.min_index);
}

double QuasiStaticSolid::dof_value(const dealii::PETScWrappers::MPI::Vector& v,
                                   dealii::types::global_dof_index dof) const {
  return dealii::Utilities::MPI::sum(owned_.is_element(dof) ? v[dof] : 0.0, comm_);
}

StepReport QuasiStaticSolid::newton(const std::function<Vec2(double)>& gravity_of, double& lambda,
                                    const DisplacementControl* control) {
  StepReport report;
  if (control && control->component > 1)
    throw InputError("the controlled displacement component must be 0 (x) or 1 (y)");
  if (control && newton_.anderson_depth > 0)
    throw InputError("Anderson acceleration is for steps without displacement control");
  make_constraints(true);
  step_ = 0;
  dealii::PETScWrappers::MPI::Vector delta(owned_, comm_), trial(owned_, comm_);
  AndersonMixer mixer(newton_.anderson_depth);
  dealii::PETScWrappers::MPI::Vector rate_vec, along;
  // The controlled displacement n . u at the vertex: n a unit direction or a component's.
  const std::array<dealii::types::global_dof_index, 2> cdofs =
      control ? nearest_vertex_dofs(control->point)
              : std::array<dealii::types::global_dof_index, 2>{{0, 0}};
  Vec2 n;
  if (control && control->direction.norm() > 0)
    n = control->direction / control->direction.norm();
  else if (control)
    n[control->component] = 1;
  const auto controlled = [&](const dealii::PETScWrappers::MPI::Vector& v) {
    return n[0] * dof_value(v, cdofs[0]) + n[1] * dof_value(v, cdofs[1]);
  };
  if (control) rate_vec.reinit(owned_, comm_), along.reinit(owned_, comm_);
  double dlambda = 0; // change of the load factor over the step
  bool predicted = false;
  if (control && control->from_last_step) {
    const double advanced = controlled(last_step_);
    if (advanced * control->increment > 0) {
      const double scale = control->increment / advanced;
      step_ = last_step_;
      step_ *= scale;
      homogeneous_.set_zero(step_);
      homogeneous_.distribute(step_); // hanging nodes; every boundary value held
      dlambda = scale * control->last_load_increment;
      predicted = true;
    }
  }
  dealii::PETScWrappers::MPI::Vector probes;
  try {
    for (unsigned it = 0; it <= newton_.max_iterations; ++it) {
      const bool first = it == 0;
      const double l = lambda + dlambda;
      // The noise floor, probed before the assembly at step_, so that the trial states stay
      // step_'s.
      const bool probe = newton_.noise_factor > 0 && it == kNoiseProbeIteration;
      if (probe) probes.reinit(owned_, comm_), probe_residuals(gravity_of(l), probes);
      Extras extras;
      extras.load_rate = &rate_vec, extras.rate = control ? gravity_rate(gravity_of, l) : Vec2();
      // The first iteration brings the boundary values on, unless a predictor held them.
      const bool bc_step = first && !predicted;
      const double scale =
          assemble(true, step_, gravity_of(l), bc_step ? inhomogeneous_ : homogeneous_,
                   control ? &extras : nullptr);
      const double residual = rhs_.l2_norm() / std::max(scale, 1e-300);
      if (!std::isfinite(residual)) {
        report.failure = "the residual is not finite";
        break;
      }
      if (probe) report.noise = residual_noise(probes, rhs_, scale);
      if (!first) {
        report.iterations = it;
        report.residual = residual;
        if (accepts(residual, report)) {
          lambda = l;
          return report;
        }
        if (it == newton_.max_iterations) {
          report.failure = "no convergence in " + std::to_string(it) + " iterations";
          break;
        }
      }
      delta = 0;
      // Under displacement control also K b = dF/dlambda, with the same factorisation.
      if (control) {
        along = 0;
        linear_solve({{&delta, &rhs_}, {&along, &rate_vec}});
      } else {
        linear_solve({{&delta, &rhs_}});
      }
      (bc_step ? inhomogeneous_ : homogeneous_).distribute(delta);
      double dl = 0; // load factor correction
      if (control) {
        // delta = a + dl b keeps the controlled dof on target.
        homogeneous_.distribute(along);
        const double cb = controlled(along);
        if (!(std::fabs(cb) > 0)) {
          report.failure = "the controlled displacement does not respond to the load";
          break;
        }
        dl = (control->increment - controlled(step_) - controlled(delta)) / cb;
        delta.add(dl, along);
      }
      if (!std::isfinite(delta.l2_norm()) || !std::isfinite(dl)) {
        report.failure = "the Newton correction is not finite";
        break;
      }
      // The plain correction's size also enters the correction criterion: it says how far the
      // iterate is from its own update, whatever the mixer makes of it.
      const double plain = newton_.anderson_depth > 0 ? delta.l2_norm() : 0.0;
      if (!first) {
        mixer.accelerate(step_, delta);
        if (mixer.used() > 0) ++report.accelerated;
      }
      // Backtracking on the residual norm: near a limit load the full step overshoots. Under
      // displacement control every correction after the first leaves the controlled dof
      // alone, so a cut step keeps the constraint.
      double s = 1;
      if (newton_.line_search && !first) {
        s = backtrack(residual, [&](double t) {
          trial = step_;
          trial.add(t, delta);
          const double sc = assemble(false, trial, gravity_of(l + t * dl), homogeneous_);
          return rhs_.l2_norm() / std::max(sc, 1e-300);
        });
        if (s < 1) ++report.line_searches;
      }
      step_.add(s, delta);
      dlambda += s * dl;
      if (std::getenv("MESOGRAN_NEWTON_TRACE"))
        std::fprintf(stderr,
                     "  newton %u: residual %.3e |correction| %.3e |step| %.3e max %.3e "
                     "load factor %.6g noise %.3e\n",
                     it, residual, s * delta.l2_norm(), step_.l2_norm(), delta.linfty_norm(),
                     lambda + dlambda, report.noise);
      // Without the mixer: the applied correction, as before it existed.
      const double correction =
          newton_.anderson_depth > 0 ? std::max(plain, s * delta.l2_norm()) : s * delta.l2_norm();
      if (small_correction(correction, it, gravity_of(lambda + dlambda), report)) {
        if (report.converged) {
          lambda += dlambda;
          return report;
        }
        break;
      }
    }
  } catch (const std::exception& e) {
    report.failure = e.what();
  }
  revert();
  return report;
}

bool QuasiStaticSolid::accepts(double residual, StepReport& report) const {
  return accept_residual(residual, newton_.tolerance, newton_.noise_factor, report);
}

bool QuasiStaticSolid::small_correction(double correction, unsigned it, const Vec2& gravity,
                                        StepReport& report) {
  if (!(newton_.correction_tolerance > 0 && it > 0 &&
        correction <= newton_.correction_tolerance * step_.l2_norm()))
    return false;
  const double sc = assemble(false, step_, gravity, homogeneous_); // the states at the new step
  report.iterations = it + 1;
  report.residual = rhs_.l2_norm() / std::max(sc, 1e-300);
  report.converged = std::isfinite(report.residual);
  if (!report.converged) report.failure = "the residual is not finite";
  return true;
}

} // namespace mesogran::fem
