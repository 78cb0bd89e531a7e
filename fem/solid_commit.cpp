// The commit of a converged load step (solid.cpp solves it): each point's second-order work
// and plastic work, the areas where W2 <= 0 and where the material flowed, and the step added
// to the committed displacement.
#include "fem/solid.hpp"

#include "fem/dissipation.hpp"
#include "fem/kinematics.hpp"

#include <deal.II/base/mpi.h>
#include <deal.II/fe/fe_values.h>

namespace mesogran::fem {

SecondOrderWork QuasiStaticSolid::commit() {
  SecondOrderWork w;
  dealii::PETScWrappers::MPI::Vector ghosted(owned_, relevant_, comm_);
  ghosted = step_;
  const bool ul = updated_lagrangian_;
  dealii::PETScWrappers::MPI::Vector at_commit;
  if (ul) at_commit = ghosted_total();
  dealii::FEValues<2> fv(fe_, quadrature_,
                         dealii::update_values | dealii::update_gradients |
                             dealii::update_JxW_values | dealii::update_quadrature_points);
  const dealii::FEValuesExtractors::Vector u(0);
  std::vector<dealii::SymmetricTensor<2, 2>> strain(quadrature_.size());
  std::vector<dealii::Tensor<2, 2>> grad_du(ul ? quadrature_.size() : 0),
      grad_n(ul ? quadrature_.size() : 0);
  std::vector<Vec2> u_n(ul ? quadrature_.size() : 0), du_q(ul ? quadrature_.size() : 0);
  double area = 0, negative = 0, sum = 0, plastic = 0, dissipated = 0;
  // The plastic work needs a constant elastic stiffness: a ConstitutiveLaw's. An REV's
  // "elastic" tangent is its contact tangent, singular out of plane.
  const bool continuum = law_ == &pointwise_;
  const Tensor4 compliance = continuum ? dealii::invert(law_->elastic_tangent()) : Tensor4();
  double min_normalised = 1;
  dealii::Point<2> where;
  cell_w2_ = 0;
  cell_w2_normalised_ = 0;
  std::size_t k = 0; // point index, in the order a point-state law sees them
  for (const auto& cell : dof_.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    if (ul) {
      fv[u].get_function_gradients(ghosted, grad_du);
      fv[u].get_function_gradients(at_commit, grad_n);
      fv[u].get_function_values(ghosted, du_q);
      fv[u].get_function_values(at_commit, u_n);
    } else {
      fv[u].get_function_symmetric_gradients(ghosted, strain);
    }
    const auto points = history_.get_data(cell);
    double cell_area = 0, cell_w2 = 0, cell_norm = 0;
    for (unsigned q = 0; q < quadrature_.size(); ++q) {
      // Under updated Lagrangian: the step on its start's configuration, the committed stress
      // turned with the material (the assembly's copy), areas and places at the step's end.
      const Tensor2& s0 = ul ? committed_[k].stress : points[q]->committed.stress;
      const Tensor2 ds = points[q]->trial.stress - s0;
      const Tensor2 de =
          ul ? embed(dealii::symmetrize(kinematics::spatial_increment(grad_du[q], grad_n[q])))
             : embed(strain[q]);
      const double w2 = ds * de; // (Pa) second-order work of the step at this point (2.4)
      increments_[k] = de;
      w2_[k++] = w2;
      const double d = ds.norm() * de.norm();
      const double normalised = d > 0 ? w2 / d : 1.0;
      const double jxw =
          ul ? fv.JxW(q) *
                   dealii::determinant(kinematics::deformation_gradient(grad_n[q] + grad_du[q]))
             : fv.JxW(q);
      if (continuum)
        dissipated += step_dissipation(s0, points[q]->trial.stress, de, compliance) * jxw;
      cell_area += jxw, cell_w2 += w2 * jxw, cell_norm += normalised * jxw;
      if (d > 0 && w2 <= 0) negative += jxw, ++w.points_negative;
      if (points[q]->trial.plastic_multiplier > points[q]->committed.plastic_multiplier)
        plastic += jxw;
      if (normalised < min_normalised) {
        min_normalised = normalised, where = fv.quadrature_point(q);
        if (ul) where += u_n[q] + du_q[q];
      }
      points[q]->commit();
    }
    area += cell_area, sum += cell_w2;
    cell_w2_[cell->active_cell_index()] = static_cast<float>(cell_w2 / cell_area);
    cell_w2_normalised_[cell->active_cell_index()] = static_cast<float>(cell_norm / cell_area);
  }
  law_->commit_points(increments_, w2_);
  total_.add(1.0, step_);
  last_step_ = step_;
  step_ = 0;
  if (ul) law_->set_configuration(configuration_keys());
  w.dissipation = last_dissipation_ = dealii::Utilities::MPI::sum(dissipated, comm_);
  area = dealii::Utilities::MPI::sum(area, comm_);
  w.mean = dealii::Utilities::MPI::sum(sum, comm_) / area;
  w.area_fraction_negative = dealii::Utilities::MPI::sum(negative, comm_) / area;
  w.plastic_area_fraction = dealii::Utilities::MPI::sum(plastic, comm_) / area;
  w.points_negative = dealii::Utilities::MPI::sum(w.points_negative, comm_);
  // The global minimum and its point: the rank holding it broadcasts.
  const auto m = dealii::Utilities::MPI::min_max_avg(min_normalised, comm_);
  w.min_normalised = m.min;
  const unsigned owner = m.min_index;
  std::vector<double> xy{where[0], where[1]};
  xy = dealii::Utilities::MPI::broadcast(comm_, xy, owner);
  w.where_min = dealii::Point<2>(xy[0], xy[1]);
  return w;
}

} // namespace mesogran::fem
