#include "fem/second_gradient.hpp"

#include <deal.II/base/mpi.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_dgq.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/petsc_solver.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/numerics/vector_tools.h>

#include <petscsys.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "base/error.hpp"
#include "fem/anderson.hpp"
#include "fem/boundary.hpp"
#include "fem/cell_checkpoint.hpp"
#include "fem/collective.hpp"
#include "fem/noise_floor.hpp"

namespace mesogran::fem {

ScopedPetscOption::ScopedPetscOption(const char* name, const char* value) : name_(name) {
  PetscBool given = PETSC_FALSE;
  PetscOptionsHasName(nullptr, nullptr, name, &given);
  if (!given) set_ = PetscOptionsSetValue(nullptr, name, value) == 0;
}

ScopedPetscOption::~ScopedPetscOption() {
  if (set_) PetscOptionsClearValue(nullptr, name_.c_str());
}

namespace {

// Components: u 0-1, v 2-5 (v_00, v_01, v_10, v_11), lambda 6-9.
const dealii::FEValuesExtractors::Vector kU(0);
const dealii::FEValuesExtractors::Tensor<2> kV(2), kLambda(6);

// sym(g) as the FE's 3D tensor (plane strain).
Tensor2 strain_of(const dealii::Tensor<2, 2>& g) {
  Tensor2 e;
  e[0][0] = g[0][0], e[1][1] = g[1][1], e[0][1] = 0.5 * (g[0][1] + g[1][0]);
  return e;
}

} // namespace

SecondGradientSolid::SecondGradientSolid(Triangulation& tria, const ConstitutiveLaw& law,
                                         double density, double modulus,
                                         std::vector<DisplacementBC> bcs, NewtonSettings newton)
    : comm_(tria.get_communicator()), tria_(tria), pointwise_(law), law_(&pointwise_),
      density_(density), modulus_(modulus),
      fe_(dealii::FE_Q<2>(2), 2, dealii::FE_Q<2>(1), 4, dealii::FE_DGQ<2>(0), 4), quadrature_(3),
      dof_(tria), bcs_(std::move(bcs)), newton_(std::move(newton)),
      lambda_scale_(law.elastic_tangent()[0][1][0][1]) {
  setup();
}

SecondGradientSolid::SecondGradientSolid(Triangulation& tria, PointLaw& law, double density,
                                         double modulus, std::vector<DisplacementBC> bcs,
                                         NewtonSettings newton)
    : comm_(tria.get_communicator()), tria_(tria), law_(&law), density_(density), modulus_(modulus),
      fe_(dealii::FE_Q<2>(2), 2, dealii::FE_Q<2>(1), 4, dealii::FE_DGQ<2>(0), 4), quadrature_(3),
      dof_(tria), bcs_(std::move(bcs)), newton_(std::move(newton)),
      lambda_scale_(law.elastic_tangent()[0][1][0][1]) {
  setup();
  attach_point_law(law, point_keys(), dof_, history_);
}

std::vector<QuadraturePointKey> SecondGradientSolid::point_keys() const {
  return point_keys_of(dof_, fe_, quadrature_);
}

void SecondGradientSolid::setup() {
  if (!(modulus_ > 0))
    throw InputError("the second-gradient modulus D must be positive (D = 0 leaves v free)");
  if (!(lambda_scale_ > 0)) throw InputError("the first-gradient law has no shear stiffness");
  dof_.distribute_dofs(fe_);
  owned_ = dof_.locally_owned_dofs();
  u_dofs_ = dealii::DoFTools::extract_dofs(dof_, fe_.component_mask(kU)) & owned_;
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
}

void SecondGradientSolid::make_constraints(bool inhomogeneous) {
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = total_;
  fill_constraints(bcs_, ghosted, inhomogeneous, inhomogeneous ? inhomogeneous_ : homogeneous_);
}

void SecondGradientSolid::fill_constraints(const std::vector<DisplacementBC>& bcs,
                                           const dealii::PETScWrappers::MPI::Vector& committed,
                                           bool inhomogeneous,
                                           dealii::AffineConstraints<double>& c) const {
  c.clear();
  c.reinit(relevant_);
  dealii::DoFTools::make_hanging_node_constraints(dof_, c);
  add_displacement_constraints(dof_, bcs, relevant_, committed, inhomogeneous, c);
  c.close();
}

double SecondGradientSolid::assemble(bool matrix, const dealii::PETScWrappers::MPI::Vector& du,
                                     const Vec2& gravity,
                                     const dealii::AffineConstraints<double>& constraints,
                                     dealii::PETScWrappers::MPI::Vector* motion_rate,
                                     dealii::PETScWrappers::MPI::Vector* load_rate,
                                     const Vec2& rate) {
  if (matrix) tangent_ = 0;
  rhs_ = 0;
  if (!matrix) motion_rate = nullptr;
  if (motion_rate) *motion_rate = 0;
  if (load_rate) *load_rate = 0;
  const dealii::Vector<double> zero(fe_.n_dofs_per_cell());
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_),
      whole(owned_, relevant_, comm_);
  ghosted = du;
  {
    dealii::PETScWrappers::MPI::Vector sum(owned_, comm_);
    sum = total_;
    sum += du;
    whole = sum;
  }
  dealii::FEValues<2> fv(fe_, quadrature_,
                         dealii::update_values | dealii::update_gradients |
                             dealii::update_JxW_values | dealii::update_quadrature_points);
  dealii::FEFaceValues<2> ffv(fe_, dealii::QGauss<1>(3),
                              dealii::update_values | dealii::update_JxW_values |
                                  dealii::update_quadrature_points | dealii::update_normal_vectors);
  const unsigned n = fe_.n_dofs_per_cell(), nq = quadrature_.size();
  dealii::FullMatrix<double> cell_matrix(n, n);
  dealii::Vector<double> cell_rhs(n), cell_rate(n);
  std::vector<dealii::types::global_dof_index> dofs(n);
  std::vector<dealii::Tensor<2, 2>> dgrad(nq), grad(nq), v(nq), lam(nq);
  std::vector<Vec2> du_q(nq); // the step's displacement, for the stabilisation
  const double k_stab = density_ * newton_.stabilisation;
  std::vector<dealii::Tensor<3, 2>> gv(nq);
  std::vector<Tensor2> B(n);
  std::vector<dealii::Tensor<2, 2>> Gu(n), Pv(n), Pl(n);
  std::vector<Vec2> Nu(n);
  std::vector<dealii::Tensor<3, 2>> Gv(n);
  std::vector<unsigned> field(n); // 0 u, 1 v, 2 lambda
  for (unsigned i = 0; i < n; ++i)
    field[i] = fe_.system_to_base_index(i).first.first;
  double f_ext2 = 0, f_int2 = 0;
  {
    // All points in one call, so that a law can run its samples side by side.
    std::size_t k = 0;
    const bool gradients = law_->wants_gradients();
    gradients_.resize(gradients ? increments_.size() : 0);
    for (const auto& cell : dof_.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      fv.reinit(cell);
      fv[kU].get_function_gradients(ghosted, dgrad);
      const auto points = history_.get_data(cell);
      for (unsigned q = 0; q < nq; ++q, ++k) {
        increments_[k] = strain_of(dgrad[q]);
        if (gradients) gradients_[k] = dgrad[q];
        committed_[k] = points[q]->committed;
      }
    }
    update_all_points(*law_, committed_, increments_, gradients_, responses_, comm_);
  }
  std::size_t k = 0;
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv[kU].get_function_gradients(ghosted, dgrad);
    fv[kU].get_function_gradients(whole, grad);
    fv[kV].get_function_values(whole, v);
    fv[kV].get_function_gradients(whole, gv);
    fv[kLambda].get_function_values(whole, lam);
    if (k_stab > 0) fv[kU].get_function_values(ghosted, du_q);
    for (auto& l : lam)
      l *= lambda_scale_;
    const auto points = history_.get_data(cell);
    cell_matrix = 0;
    cell_rhs = 0;
    cell_rate = 0;
    for (unsigned q = 0; q < nq; ++q, ++k) {
      const MaterialResponse& r = responses_[k];
      points[q]->trial = r.state;
      const double jxw = fv.JxW(q);
      const Vec2 b = density_ * gravity;
      const dealii::Tensor<2, 2> c = grad[q] - v[q]; // the constraint grad u - v
      for (unsigned i = 0; i < n; ++i) {
        Nu[i] = fv[kU].value(i, q);
        Gu[i] = fv[kU].gradient(i, q);
        B[i] = strain_of(Gu[i]);
        Pv[i] = fv[kV].value(i, q);
        Gv[i] = fv[kV].gradient(i, q);
        Pl[i] = lambda_scale_ * fv[kLambda].value(i, q);
      }
      for (unsigned i = 0; i < n; ++i) {
        // internal: sigma : grad u* + D grad v : grad v* - lambda : (grad u* - v*)
        //           - lambda* : (grad u - v)
        const double fi =
            (B[i] * r.state.stress + modulus_ * dealii::scalar_product(gv[q], Gv[i]) -
             dealii::scalar_product(lam[q], Gu[i] - Pv[i]) - dealii::scalar_product(Pl[i], c)) *
            jxw;
        const double bi = (Nu[i] * b) * jxw;
        // The stabilisation resists the step's motion; a force on the solid, not in f_int's
        // scale, so that the convergence test weighs the solid's equilibrium.
        const double si = k_stab > 0 ? k_stab * (Nu[i] * du_q[q]) * jxw : 0.0;
        cell_rhs(i) += bi - fi - si;
        if (load_rate) cell_rate(i) += (Nu[i] * rate) * density_ * jxw;
        f_ext2 += bi * bi, f_int2 += fi * fi;
        if (!matrix) continue;
        // The derivative of fi, block by block (a shape function of one field is zero in the
        // others): u-u sigma, v-v Sigma, and the multiplier's couplings to u and v.
        const Tensor2 DBi = field[i] == 0 ? Tensor2(B[i] * r.tangent) : Tensor2();
        for (unsigned j = 0; j < n; ++j) {
          double a = 0;
          if (field[i] == 0)
            a = field[j] == 0 ? DBi * B[j] + (k_stab > 0 ? k_stab * (Nu[i] * Nu[j]) : 0.0)
                              : (field[j] == 2 ? -dealii::scalar_product(Pl[j], Gu[i]) : 0.0);
          else if (field[i] == 1)
            a = field[j] == 1 ? modulus_ * dealii::scalar_product(Gv[i], Gv[j])
                              : (field[j] == 2 ? dealii::scalar_product(Pl[j], Pv[i]) : 0.0);
          else if (field[j] != 2)
            a = field[j] == 0 ? -dealii::scalar_product(Pl[i], Gu[j])
                              : dealii::scalar_product(Pl[i], Pv[j]);
          cell_matrix(i, j) += a * jxw;
        }
      }
    }
    add_tractions(cell, ffv, kU, tractions_, cell_rhs, f_ext2);
    cell->get_dof_indices(dofs);
    if (motion_rate) motion_.distribute_local_to_global(zero, dofs, *motion_rate, cell_matrix);
    if (load_rate) homogeneous_.distribute_local_to_global(cell_rate, dofs, *load_rate);
    if (matrix)
      constraints.distribute_local_to_global(cell_matrix, cell_rhs, dofs, tangent_, rhs_);
    else
      constraints.distribute_local_to_global(cell_rhs, dofs, rhs_);
  }
  if (matrix) tangent_.compress(dealii::VectorOperation::add);
  rhs_.compress(dealii::VectorOperation::add);
  if (imbalance_scale_ != 0 && imbalance_.size() == rhs_.size())
    rhs_.add(-imbalance_scale_, imbalance_);
  if (motion_rate) motion_rate->compress(dealii::VectorOperation::add);
  if (load_rate) load_rate->compress(dealii::VectorOperation::add);
  return std::sqrt(dealii::Utilities::MPI::sum(std::max(f_ext2, f_int2), comm_));
}

double SecondGradientSolid::stabilisation_share(const Vec2& gravity) const {
  if (!(newton_.stabilisation > 0)) return 0;
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = step_;
  dealii::FEValues<2> fv(fe_, quadrature_, dealii::update_values | dealii::update_JxW_values);
  std::vector<Vec2> du(quadrature_.size());
  std::vector<double> sums{0, 0}; // int k |du|^2, int g.du (per density)
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv[kU].get_function_values(ghosted, du);
    for (unsigned q = 0; q < du.size(); ++q)
      sums[0] += newton_.stabilisation * du[q].norm_square() * fv.JxW(q),
          sums[1] += (gravity * du[q]) * fv.JxW(q);
  }
  dealii::Utilities::MPI::sum(sums, comm_, sums);
  return sums[0] / std::max(std::fabs(sums[1]), 1e-300);
}

StepReport SecondGradientSolid::finished(StepReport r, const Vec2& gravity) const {
  if (r.converged) r.stabilisation_share = stabilisation_share(gravity);
  return r;
}

void SecondGradientSolid::revert() {
  step_ = 0;
  law_->revert_points();
  for (const auto& cell : tria_.active_cell_iterators())
    if (cell->is_locally_owned())
      for (const auto& p : history_.get_data(cell))
        p->revert();
}

StepReport SecondGradientSolid::solve(const Vec2& gravity) {
  StepReport report;
  make_constraints(true);
  step_ = 0;
  dealii::PETScWrappers::MPI::Vector delta(owned_, comm_), trial(owned_, comm_), probes;
  AndersonMixer mixer(newton_.anderson_depth); // as QuasiStaticSolid's (fem/anderson.hpp)
  try {
    for (unsigned it = 0; it <= newton_.max_iterations; ++it) {
      const bool first = it == 0;
      // The noise floor (fem/noise_floor.hpp), probed before the assembly at step_, so that
      // the trial states stay step_'s.
      const bool probe = newton_.noise_factor > 0 && it == kNoiseProbeIteration;
      if (probe) probes.reinit(owned_, comm_), probe_residuals(gravity, probes);
      const double scale = assemble(true, step_, gravity, first ? inhomogeneous_ : homogeneous_);
      const double residual = rhs_.l2_norm() / std::max(scale, 1e-300);
      if (!std::isfinite(residual)) {
        report.failure = "the residual is not finite";
        break;
      }
      if (probe) report.noise = residual_noise(probes, rhs_, scale);
      if (!first) {
        report.iterations = it;
        report.residual = residual;
        if (accept_residual(residual, newton_.tolerance, newton_.noise_factor, report))
          return finished(report, gravity);
        if (it == newton_.max_iterations) {
          report.failure = "no convergence in " + std::to_string(it) + " iterations";
          break;
        }
      }
      delta = 0;
      linear_solve({{&delta, &rhs_}});
      (first ? inhomogeneous_ : homogeneous_).distribute(delta);
      if (!std::isfinite(delta.l2_norm())) {
        report.failure = "the Newton correction is not finite";
        break;
      }
      // The plain correction's size also enters the correction criterion (QuasiStaticSolid).
      const double plain = newton_.anderson_depth > 0 && !first ? u_norm(delta) : 0.0;
      if (!first) {
        mixer.accelerate(step_, delta);
        if (mixer.used() > 0) ++report.accelerated;
      }
      // Backtracking on the residual norm, as in QuasiStaticSolid: where the band forms the
      // full step overshoots.
      double s = 1;
      if (newton_.line_search && !first) {
        s = backtrack(residual, [&](double t) {
          trial = step_;
          trial.add(t, delta);
          const double sc = assemble(false, trial, gravity, homogeneous_);
          return rhs_.l2_norm() / std::max(sc, 1e-300);
        });
        if (s < 1) ++report.line_searches;
      }
      step_.add(s, delta);
      if (std::getenv("MESOGRAN_NEWTON_TRACE"))
        std::fprintf(stderr, "  newton %u: residual %.3e |correction| %.3e step %.3g\n", it,
                     residual, s * delta.l2_norm(), s);
      if (!first && small_correction(std::max(plain, s * u_norm(delta)), it, gravity, report)) {
        if (report.converged) return finished(report, gravity);
        break;
      }
    }
  } catch (const std::exception& e) {
    report.failure = e.what();
  }
  revert();
  return report;
}

void SecondGradientSolid::linear_solve(
    std::initializer_list<
        std::pair<dealii::PETScWrappers::MPI::Vector*, const dealii::PETScWrappers::MPI::Vector*>>
        systems) {
  dealii::SolverControl control(1, 0);
  dealii::PETScWrappers::SparseDirectMUMPS solver(control, comm_); // keeps its factorisation
  // The zero block of the multiplier makes MUMPS delay pivots beyond its default workspace
  // (20 % over the analysis's estimate); it then returned an infinite correction without an
  // error (8 x 16 cells on one rank, 20 x 40 on two). 200 % is enough on every mesh tried.
  // Only for this factorisation: other solvers keep PETSc's default.
  const ScopedPetscOption workspace("-mat_mumps_icntl_14", "200");
  for (const auto& [x, b] : systems)
    solver.solve(tangent_, *x, *b);
}

void SecondGradientSolid::probe_residuals(const Vec2& gravity,
                                          dealii::PETScWrappers::MPI::Vector& sum) {
  probe_sum(
      step_, newton_.noise_probe,
      [&](const dealii::PETScWrappers::MPI::Vector& trial)
          -> const dealii::PETScWrappers::MPI::Vector& {
        assemble(false, trial, gravity, homogeneous_);
        return rhs_;
      },
      sum);
}

bool SecondGradientSolid::small_correction(double correction, unsigned it, const Vec2& gravity,
                                           StepReport& report) {
  // Guo & Zhao's criterion on the displacement alone (v and lambda have other units); the
  // states are then those of the corrected step.
  if (!(newton_.correction_tolerance > 0 &&
        correction <= newton_.correction_tolerance * u_norm(step_)))
    return false;
  const double sc = assemble(false, step_, gravity, homogeneous_);
  report.iterations = it + 1;
  report.residual = rhs_.l2_norm() / std::max(sc, 1e-300);
  report.converged = std::isfinite(report.residual);
  if (!report.converged) report.failure = "the residual is not finite";
  return true;
}

double SecondGradientSolid::u_norm(const dealii::PETScWrappers::MPI::Vector& x) const {
  double sum = 0;
  for (const auto i : u_dofs_)
    sum += x[i] * x[i];
  return std::sqrt(dealii::Utilities::MPI::sum(sum, comm_));
}

void SecondGradientSolid::hold_imbalance(const Vec2& gravity) {
  make_constraints(true);
  step_ = 0;
  imbalance_scale_ = 0;
  assemble(false, step_, gravity, homogeneous_);
  imbalance_.reinit(owned_, comm_);
  imbalance_ = rhs_;
  law_->revert_points(); // the zero increment ran no point; nothing to keep
}

void SecondGradientSolid::commit() {
  // The last assembly was at the accepted step: its increments are the step's.
  std::vector<double> w2(increments_.size());
  std::size_t k = 0;
  for (const auto& cell : dof_.active_cell_iterators())
    if (cell->is_locally_owned())
      for (const auto& p : history_.get_data(cell)) {
        w2[k] = (p->trial.stress - p->committed.stress) * increments_[k]; // (2.4)
        ++k;
        p->commit();
      }
  law_->commit_points(increments_, w2);
  total_ += step_;
  last_step_ = step_;
  step_ = 0;
}

void SecondGradientSolid::set_initial_states(
    const std::function<void(const dealii::Point<2>&, MaterialState&)>& f) {
  set_point_states(dof_, fe_, quadrature_, history_, f);
}

Vec2 SecondGradientSolid::displacement_near(const dealii::Point<2>& p) const {
  double best = std::numeric_limits<double>::infinity();
  Vec2 u;
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = total_;
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    for (const unsigned vx : cell->vertex_indices()) {
      const double d = cell->vertex(vx).distance(p);
      if (d >= best) continue;
      best = d;
      for (unsigned c = 0; c < 2; ++c)
        u[c] = ghosted[cell->vertex_dof_index(vx, c)];
    }
  }
  const auto m = dealii::Utilities::MPI::min_max_avg(best, comm_);
  return dealii::Utilities::MPI::broadcast(comm_, u, m.min_index);
}

void SecondGradientSolid::for_each_point(
    const std::function<void(const dealii::Point<2>&, double, const MaterialState&,
                             const dealii::Tensor<2, 2>&, const dealii::Tensor<2, 2>&,
                             const dealii::Tensor<2, 2>&)>& f) const {
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = total_;
  dealii::FEValues<2> fv(fe_, quadrature_,
                         dealii::update_values | dealii::update_gradients |
                             dealii::update_JxW_values | dealii::update_quadrature_points);
  const unsigned nq = quadrature_.size();
  std::vector<dealii::Tensor<2, 2>> grad(nq), v(nq), lam(nq);
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv[kU].get_function_gradients(ghosted, grad);
    fv[kV].get_function_values(ghosted, v);
    fv[kLambda].get_function_values(ghosted, lam);
    const auto points = history_.get_data(cell);
    for (unsigned q = 0; q < nq; ++q)
      f(fv.quadrature_point(q), fv.JxW(q), points[q]->committed, grad[q], v[q],
        lambda_scale_ * lam[q]);
  }
}

void SecondGradientSolid::save(const std::string& path) const {
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_),
      last(owned_, relevant_, comm_);
  ghosted = total_;
  last = last_step_;
  const bool imbalanced = imbalance_.size() == total_.size();
  dealii::PETScWrappers::MPI::Vector held(owned_, relevant_, comm_);
  if (imbalanced) held = imbalance_;
  save_cells(path, dof_, ghosted, last, imbalanced ? &held : nullptr, history_);
}

void SecondGradientSolid::load(const std::vector<std::string>& paths) {
  SavedCells saved;
  on_every_rank(comm_, [&] { saved = read_cells(paths, quadrature_.size()); });
  const bool imbalanced = holds_imbalance(saved, comm_);
  if (imbalanced) imbalance_.reinit(owned_, comm_);
  restore_cells(saved, dof_, total_, last_step_, imbalanced ? &imbalance_ : nullptr, history_);
}

} // namespace mesogran::fem
