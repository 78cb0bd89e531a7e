// What both solvers (QuasiStaticSolid, SecondGradientSolid) do with a PointLaw: name its
// points, hand it their first states, and run all of them in one call per assembly.
#include "fem/point_law.hpp"

#include <deal.II/base/mpi.h>
#include <deal.II/fe/fe_values.h>

#include "base/error.hpp"

namespace mesogran::fem {

std::vector<QuadraturePointKey> point_keys_of(const dealii::DoFHandler<2>& dof,
                                              const dealii::FiniteElement<2>& fe,
                                              const dealii::Quadrature<2>& quadrature) {
  std::vector<QuadraturePointKey> keys;
  dealii::FEValues<2> fv(fe, quadrature,
                         dealii::update_quadrature_points | dealii::update_JxW_values);
  for (const auto& cell : dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    for (unsigned q = 0; q < quadrature.size(); ++q)
      keys.push_back({cell->id(), q, fv.quadrature_point(q), fv.JxW(q)});
  }
  return keys;
}

void attach_point_law(PointLaw& law, const std::vector<QuadraturePointKey>& keys,
                      const dealii::DoFHandler<2>& dof, PointStorage& history) {
  const std::vector<MaterialState> initial = law.attach(keys);
  std::size_t k = 0;
  for (const auto& cell : dof.active_cell_iterators())
    if (cell->is_locally_owned())
      for (const auto& p : history.get_data(cell))
        p->committed = p->trial = initial.at(k++);
}

void update_all_points(PointLaw& law, const std::vector<MaterialState>& committed,
                       const std::vector<Tensor2>& increments,
                       const std::vector<dealii::Tensor<2, 2>>& gradients,
                       std::vector<MaterialResponse>& responses, MPI_Comm comm) {
  if (law.wants_gradients()) law.set_gradients(gradients);
  // A failed point (a blown-up REV, a failed return mapping) must fail every rank, or the
  // others wait forever in the next collective call.
  std::string error;
  try {
    law.update_points(committed, increments, responses);
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (dealii::Utilities::MPI::max(error.empty() ? 0 : 1, comm) > 0)
    throw NumericalError(error.empty() ? "a material point failed on another rank" : error);
}

} // namespace mesogran::fem
