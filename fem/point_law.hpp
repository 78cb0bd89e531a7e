// How the solver sees its material: the locally owned quadrature points as one batch, updated in
// one call per Newton iteration, told when a load step commits (with the macro W2 of each point,
// computed once by the solver) or reverts. A ConstitutiveLaw whose state fits in MaterialState
// runs point by point behind PointwiseLaw; a law that keeps far larger states itself (a DEM
// sample per Gauss point, coupling/) implements the batch directly, spreading the points over
// threads. fem knows nothing of what such a law holds. One interface, so the assembly and the
// commit have one path.
#pragma once

#include <deal.II/base/tensor.h>

#include <deal.II/base/point.h>
#include <deal.II/grid/cell_id.h>

#include <string>
#include <vector>

#include <deal.II/base/quadrature.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe.h>

#include <mpi.h>

#include "fem/constitutive.hpp"
#include "fem/point_history.hpp"

namespace mesogran::fem {

// Identity of a locally owned quadrature point: cell, index in the cell, where, and weight.
struct QuadraturePointKey {
  dealii::CellId cell;
  unsigned q = 0;
  dealii::Point<2> position;
  double jxw = 0; // m^2 (per unit thickness)
};

class PointLaw {
public:
  virtual ~PointLaw() = default;
  // Registers the points, in the order every later call uses; returns their initial states.
  virtual std::vector<MaterialState> attach(const std::vector<QuadraturePointKey>& points) = 0;
  // Trial responses for the strain increments of the step from the committed states (the
  // solver's copies; a law with its own states may ignore them).
  virtual void update_points(const std::vector<MaterialState>& committed,
                             const std::vector<Tensor2>& increments,
                             std::vector<MaterialResponse>& responses) = 0;
  // True when the law takes the full displacement-gradient increment, its skew part (the
  // spin) included: the solver then calls set_gradients() before each update_points().
  virtual bool wants_gradients() const { return false; }
  // The displacement-gradient increments du_i/dx_j of the points, in attach order.
  virtual void set_gradients(const std::vector<dealii::Tensor<2, 2>>& /*gradients*/) {}
  // Updated Lagrangian: the points' positions and weights (jxw) on the committed
  // configuration, in attach order, after each commit and when the option is set.
  virtual void set_configuration(const std::vector<QuadraturePointKey>& /*current*/) {}
  // The load step converged with these increments; w2[k] = dsigma : deps of point k (2.4).
  virtual void commit_points(const std::vector<Tensor2>& increments,
                             const std::vector<double>& w2) = 0;
  // The load step failed: the trial states are the committed ones again.
  virtual void revert_points() = 0;
  // Elastic stiffness, for error estimates, Pa.
  virtual Tensor4 elastic_tangent() const = 0;
  virtual std::string name() const = 0;
  // The committed states the law keeps itself (beyond the solver's MaterialState), this rank's
  // into one file (a checkpoint, beside the solver's), and back from every rank's files,
  // matched by point key (any partition). Throws IoError / InputError.
  virtual void save(const std::string& path) const = 0;
  virtual void load(const std::vector<std::string>& paths) = 0;
  // The law's own second-order work of each point's last committed step over that point's
  // |dsigma| |deps| (attach order; NaN: no increment or not known), e.g. an REV's meso W2
  // from its grains (3.20); false when the law has none.
  virtual bool internal_w2(std::vector<double>& /*normalised*/) const { return false; }
  // Each point's internal motion at the end of its last committed step (attach order): its
  // kinetic energy (J) and the share of its internal degrees of freedom moving in bursts (an
  // REV: grains in clusters above k x the mean grain kinetic energy, thesis §4.2); false
  // when the law has none.
  virtual bool internal_kinetics(std::vector<double>& /*kinetic*/,
                                 std::vector<double>& /*burst_share*/) const {
    return false;
  }
};

// The locally owned quadrature points of dof (fe, quadrature) in cell order: the order every
// PointLaw call uses.
std::vector<QuadraturePointKey> point_keys_of(const dealii::DoFHandler<2>& dof,
                                              const dealii::FiniteElement<2>& fe,
                                              const dealii::Quadrature<2>& quadrature);
// Attaches law to keys and makes its initial states the committed and trial ones of history.
void attach_point_law(PointLaw& law, const std::vector<QuadraturePointKey>& keys,
                      const dealii::DoFHandler<2>& dof, PointStorage& history);
// One update of every point (the gradients first, when the law wants them); a point failing
// on any rank throws NumericalError on every rank (collective over comm).
void update_all_points(PointLaw& law, const std::vector<MaterialState>& committed,
                       const std::vector<Tensor2>& increments,
                       const std::vector<dealii::Tensor<2, 2>>& gradients,
                       std::vector<MaterialResponse>& responses, MPI_Comm comm);

// A ConstitutiveLaw applied point by point; its state is the solver's MaterialState.
class PointwiseLaw final : public PointLaw {
public:
  // law must outlive its use; set() replaces it between load steps (strength reduction).
  PointwiseLaw() = default;
  explicit PointwiseLaw(const ConstitutiveLaw& law) : law_(&law) {}
  void set(const ConstitutiveLaw& law) { law_ = &law; }

  std::vector<MaterialState> attach(const std::vector<QuadraturePointKey>& points) override {
    return std::vector<MaterialState>(points.size());
  }
  void update_points(const std::vector<MaterialState>& committed,
                     const std::vector<Tensor2>& increments,
                     std::vector<MaterialResponse>& responses) override {
    for (std::size_t k = 0; k < increments.size(); ++k)
      responses[k] = law_->update(committed[k], increments[k]);
  }
  void commit_points(const std::vector<Tensor2>&, const std::vector<double>&) override {}
  void revert_points() override {}
  Tensor4 elastic_tangent() const override { return law_->elastic_tangent(); }
  std::string name() const override { return law_->name(); }
  // Its states are the solver's, which the solver's checkpoint holds: nothing of its own.
  void save(const std::string&) const override {}
  void load(const std::vector<std::string>&) override {}

private:
  const ConstitutiveLaw* law_ = nullptr;
};

} // namespace mesogran::fem
