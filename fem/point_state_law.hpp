// A law that keeps the state of every quadrature point itself: a DEM sample per Gauss point
// (coupling/), whose state is far larger than MaterialState and whose update is expensive.
// The solver registers its locally owned points once, asks for all points of a Newton
// iteration in one call (so the law can spread them over threads and time them), and says
// when a load step commits or reverts. fem knows nothing of what the law holds.
#pragma once

#include <deal.II/base/point.h>
#include <deal.II/grid/cell_id.h>

#include <stdexcept>
#include <vector>

#include "fem/constitutive.hpp"

namespace mesogran::fem {

// Identity of a locally owned quadrature point: cell, index in the cell, where, and weight.
struct QuadraturePointKey {
  dealii::CellId cell;
  unsigned q = 0;
  dealii::Point<2> position;
  double jxw = 0; // m^2 (per unit thickness)
};

class PointStateLaw : public ConstitutiveLaw {
public:
  // Registers the points, in the order every later call uses; returns their initial states.
  virtual std::vector<MaterialState> attach(const std::vector<QuadraturePointKey>& points) = 0;
  // Trial responses for the strain increments (from the committed states) of every point.
  virtual void update_points(const std::vector<Tensor2>& increments,
                             std::vector<MaterialResponse>& responses) = 0;
  // The load step converged with these increments: the trial states become the committed ones.
  virtual void commit_points(const std::vector<Tensor2>& increments) = 0;
  // The load step failed: the trial states are the committed ones again.
  virtual void revert_points() = 0;

  MaterialResponse update(const MaterialState&, const Tensor2&) const override {
    throw std::logic_error(name() + ": a point-state law is updated through update_points");
  }
};

} // namespace mesogran::fem
