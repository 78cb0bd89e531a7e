// What the solver reports and keeps, beside its load steps (solid.cpp): the displacement at a
// control point, error norms against an exact field, the point states, VTU fields, the
// checkpoint of the committed state, and the linearisation for checks of the tangent.
#include "fem/solid.hpp"

#include "base/error.hpp"
#include "fem/cell_checkpoint.hpp"
#include "fem/collective.hpp"
#include "fem/kinematics.hpp"

#include <deal.II/base/mpi.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/vector_tools.h>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace mesogran::fem {

std::vector<QuadraturePointKey> QuasiStaticSolid::configuration_keys() const {
  if (!updated_lagrangian_) return point_keys();
  const dealii::PETScWrappers::MPI::Vector at_commit = ghosted_total();
  std::vector<QuadraturePointKey> keys;
  dealii::FEValues<2> fv(fe_, quadrature_,
                         dealii::update_values | dealii::update_gradients |
                             dealii::update_quadrature_points | dealii::update_JxW_values);
  const dealii::FEValuesExtractors::Vector u(0);
  std::vector<Vec2> un(quadrature_.size());
  std::vector<dealii::Tensor<2, 2>> gn(quadrature_.size());
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv[u].get_function_values(at_commit, un);
    fv[u].get_function_gradients(at_commit, gn);
    for (unsigned q = 0; q < quadrature_.size(); ++q)
      keys.push_back({cell->id(), q, fv.quadrature_point(q) + un[q],
                      fv.JxW(q) * dealii::determinant(kinematics::deformation_gradient(gn[q]))});
  }
  return keys;
}

dealii::PETScWrappers::MPI::Vector QuasiStaticSolid::ghosted_total() const {
  dealii::PETScWrappers::MPI::Vector g(owned_, relevant_, comm_);
  g = total_;
  return g;
}

void QuasiStaticSolid::set_updated_lagrangian(bool on) {
  updated_lagrangian_ = on;
  if (on) law_->set_configuration(configuration_keys());
}

void QuasiStaticSolid::linearise(const dealii::Vector<double>& du, const Vec2& gravity,
                                 dealii::Vector<double>& residual,
                                 dealii::FullMatrix<double>& tangent) {
  if (dealii::Utilities::MPI::n_mpi_processes(comm_) != 1 || du.size() != dof_.n_dofs())
    throw NumericalError("linearise: one rank and one value per dof only");
  dealii::PETScWrappers::MPI::Vector v(owned_, comm_);
  for (unsigned i = 0; i < du.size(); ++i)
    v[i] = du[i];
  v.compress(dealii::VectorOperation::insert);
  homogeneous_.set_zero(v);
  assemble(true, v, gravity, homogeneous_);
  residual.reinit(du.size());
  tangent.reinit(du.size(), du.size());
  for (unsigned i = 0; i < du.size(); ++i) {
    residual[i] = rhs_[i];
    if (homogeneous_.is_constrained(i)) continue; // its diagonal only: left zero
    for (auto e = tangent_.begin(i); e != tangent_.end(i); ++e)
      tangent(i, e->column()) = e->value();
  }
}

Vec2 QuasiStaticSolid::displacement_near(const dealii::Point<2>& p) const {
  const auto dofs = nearest_vertex_dofs(p);
  Vec2 out;
  for (unsigned c = 0; c < 2; ++c)
    out[c] = dof_value(total_, dofs[c]);
  return out;
}

std::pair<double, double> QuasiStaticSolid::errors(
    const std::function<Vec2(const dealii::Point<2>&)>& exact,
    const std::function<dealii::SymmetricTensor<2, 2>(const dealii::Point<2>&)>& strain) const {
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = total_;
  const dealii::QGauss<2> q(fe_.degree + 3); // beyond the solution's degree
  dealii::FEValues<2> fv(fe_, q,
                         dealii::update_values | dealii::update_gradients |
                             dealii::update_quadrature_points | dealii::update_JxW_values);
  const dealii::FEValuesExtractors::Vector u(0);
  std::vector<Vec2> uh(q.size());
  std::vector<dealii::SymmetricTensor<2, 2>> eh(q.size());
  const Tensor4 C = law_->elastic_tangent();
  double l2 = 0, energy = 0;
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv[u].get_function_values(ghosted, uh);
    fv[u].get_function_symmetric_gradients(ghosted, eh);
    for (unsigned k = 0; k < q.size(); ++k) {
      const dealii::Point<2>& x = fv.quadrature_point(k);
      const Tensor2 de = embed(eh[k] - strain(x));
      l2 += (uh[k] - exact(x)).norm_square() * fv.JxW(k);
      energy += de * (C * de) * fv.JxW(k);
    }
  }
  return {std::sqrt(dealii::Utilities::MPI::sum(l2, comm_)),
          std::sqrt(dealii::Utilities::MPI::sum(energy, comm_))};
}

void QuasiStaticSolid::for_each_point(
    const std::function<void(const dealii::Point<2>&, double, const MaterialState&)>& f) const {
  const std::vector<QuadraturePointKey> keys = configuration_keys();
  std::size_t k = 0;
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    for (const auto& p : history_.get_data(cell)) {
      f(keys[k].position, keys[k].jxw, p->committed);
      ++k;
    }
  }
}

void QuasiStaticSolid::for_each_point_with_gradient(
    const std::function<void(const dealii::Point<2>&, double, const MaterialState&,
                             const dealii::Tensor<2, 2>&)>& f) const {
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = total_;
  const std::vector<QuadraturePointKey> keys = configuration_keys();
  dealii::FEValues<2> fv(fe_, quadrature_, dealii::update_gradients);
  const dealii::FEValuesExtractors::Vector u(0);
  std::vector<dealii::Tensor<2, 2>> grad(quadrature_.size());
  std::size_t k = 0;
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv[u].get_function_gradients(ghosted, grad);
    const auto points = history_.get_data(cell);
    for (unsigned q = 0; q < points.size(); ++q, ++k)
      f(keys[k].position, keys[k].jxw, points[q]->committed, grad[q]);
  }
}

void QuasiStaticSolid::set_initial_states(
    const std::function<void(const dealii::Point<2>&, MaterialState&)>& f) {
  set_point_states(dof_, fe_, quadrature_, history_, f);
}

std::string QuasiStaticSolid::write_vtu(const std::string& dir, const std::string& name,
                                        unsigned index) const {
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = total_;
  const unsigned nc = tria_.n_active_cells();
  std::vector<dealii::Vector<float>> fields(7, dealii::Vector<float>(nc));
  const char* names[] = {"sigma_xx", "sigma_yy",           "sigma_xy", "sigma_zz",
                         "mises",    "plastic_multiplier", "subdomain"};
  dealii::FEValues<2> fv(fe_, quadrature_, dealii::update_JxW_values);
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    const auto points = history_.get_data(cell);
    double a = 0, m[6] = {0, 0, 0, 0, 0, 0};
    for (unsigned q = 0; q < quadrature_.size(); ++q) {
      const MaterialState& s = points[q]->committed;
      const double jxw = fv.JxW(q);
      const Tensor2 dev = dealii::deviator(s.stress);
      const double v[6] = {s.stress[0][0],
                           s.stress[1][1],
                           s.stress[0][1],
                           s.stress[2][2],
                           std::sqrt(1.5 * (dev * dev)),
                           s.plastic_multiplier};
      for (int k = 0; k < 6; ++k)
        m[k] += v[k] * jxw;
      a += jxw;
    }
    const auto c = cell->active_cell_index();
    for (int k = 0; k < 6; ++k)
      fields[k][c] = static_cast<float>(m[k] / a);
    fields[6][c] = static_cast<float>(tria_.locally_owned_subdomain());
  }
  dealii::DataOut<2> out;
  out.attach_dof_handler(dof_);
  const std::vector<std::string> u_names{"displacement", "displacement"};
  const std::vector<dealii::DataComponentInterpretation::DataComponentInterpretation> kind(
      2, dealii::DataComponentInterpretation::component_is_part_of_vector);
  out.add_data_vector(ghosted, u_names, dealii::DataOut<2>::type_dof_data, kind);
  for (int k = 0; k < 7; ++k)
    out.add_data_vector(fields[static_cast<std::size_t>(k)], names[k],
                        dealii::DataOut<2>::type_cell_data);
  out.add_data_vector(cell_w2_, "W2", dealii::DataOut<2>::type_cell_data);
  out.add_data_vector(cell_w2_normalised_, "W2_normalised", dealii::DataOut<2>::type_cell_data);
  out.build_patches(fe_.degree);
  return out.write_vtu_with_pvtu_record(dir + "/", name, index, comm_, 4);
}

// Per locally owned cell: its id, the committed displacement of its dofs and its point
// states. Keyed by cell, so that a restart may use another partition or rank count.
void QuasiStaticSolid::save(const std::string& path) const {
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = total_;
  dealii::PETScWrappers::MPI::Vector last(owned_, relevant_, comm_);
  last = last_step_;
  const bool imbalanced = imbalance_.size() == total_.size();
  dealii::PETScWrappers::MPI::Vector held(owned_, relevant_, comm_);
  if (imbalanced) held = imbalance_;
  save_cells(path, dof_, ghosted, last, imbalanced ? &held : nullptr, history_, last_dissipation_);
}

void QuasiStaticSolid::load(const std::vector<std::string>& paths) {
  SavedCells saved;
  on_every_rank(comm_, [&] { saved = read_cells(paths, quadrature_.size()); });
  const bool imbalanced = holds_imbalance(saved, comm_);
  if (imbalanced) imbalance_.reinit(owned_, comm_);
  restore_cells(saved, dof_, total_, last_step_, imbalanced ? &imbalance_ : nullptr, history_);
  last_dissipation_ = saved.last_dissipation; // dissipation control predicts from it
  if (updated_lagrangian_) law_->set_configuration(configuration_keys());
}

} // namespace mesogran::fem
