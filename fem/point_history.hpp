// Per-quadrature-point history (deal.II step-44 style, stored in a CellDataStorage): the
// state committed at the last converged load step and the trial state of the current one.
// A Newton iteration updates the trial state from the committed one; a converged step
// commits it, a failed step (the load step is cut) reverts it.
#pragma once

#include <deal.II/base/quadrature_point_data.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_values.h>

#include <functional>

#include "fem/constitutive.hpp"

namespace mesogran::fem {

struct PointHistory {
  MaterialState committed;
  MaterialState trial;
  // Trial state, stress and tangent for the total strain increment of the current step.
  MaterialResponse update(const ConstitutiveLaw& law, const Tensor2& strain_increment) {
    MaterialResponse r = law.update(committed, strain_increment);
    trial = r.state;
    return r;
  }
  void commit() { committed = trial; }
  void revert() { trial = committed; }
  // Checkpoints hold the committed state only: a restart begins a load step.
  template <class Archive> void serialize(Archive& ar, const unsigned int /*version*/) {
    ar& committed;
    if (Archive::is_loading::value) trial = committed;
  }
};

using PointStorage =
    dealii::CellDataStorage<typename dealii::Triangulation<2>::cell_iterator, PointHistory>;

// Gives every locally owned cell of tria n points of history; returns how many points that
// makes on this rank.
inline std::size_t initialize_history(const dealii::Triangulation<2>& tria, unsigned n,
                                      PointStorage& history) {
  std::size_t points = 0;
  for (const auto& cell : tria.active_cell_iterators())
    if (cell->is_locally_owned()) {
      history.initialize(cell, n);
      points += n;
    }
  return points;
}

// Sets the committed (and trial) state of every locally owned point of history from its
// position: f(point, state).
inline void
set_point_states(const dealii::DoFHandler<2>& dof, const dealii::FiniteElement<2>& fe,
                 const dealii::Quadrature<2>& quadrature, PointStorage& history,
                 const std::function<void(const dealii::Point<2>&, MaterialState&)>& f) {
  dealii::FEValues<2> fv(fe, quadrature, dealii::update_quadrature_points);
  for (const auto& cell : dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    const auto points = history.get_data(cell);
    for (unsigned q = 0; q < quadrature.size(); ++q) {
      f(fv.quadrature_point(q), points[q]->committed);
      points[q]->trial = points[q]->committed;
    }
  }
}

} // namespace mesogran::fem
