#include "fem/boundary.hpp"
#include "fem/kinematics.hpp"

#include <deal.II/base/function.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/mapping_q1.h>
#include <deal.II/numerics/vector_tools.h>

#include <map>

namespace mesogran::fem {

namespace {

// The BC's displacement on components 0 and 1 of an n-component element, zero elsewhere.
class BCFunction : public dealii::Function<2> {
public:
  BCFunction(const DisplacementBC& bc, unsigned components)
      : dealii::Function<2>(components), bc_(bc) {}
  double value(const dealii::Point<2>& p, const unsigned int c) const override {
    return bc_.value && c < 2 ? bc_.value(p)[c] : 0.0;
  }

private:
  const DisplacementBC& bc_;
};

} // namespace

std::vector<DisplacementBC> unit_motion_bcs(std::vector<DisplacementBC> bcs, unsigned bc,
                                            const Vec2& direction) {
  for (DisplacementBC& b : bcs)
    b.value = nullptr;
  bcs.at(bc).value = [direction](const dealii::Point<2>&) { return direction; };
  return bcs;
}

void add_displacement_constraints(const dealii::DoFHandler<2>& dof,
                                  const std::vector<DisplacementBC>& bcs,
                                  const dealii::IndexSet& relevant,
                                  const dealii::PETScWrappers::MPI::Vector& committed,
                                  bool inhomogeneous, dealii::AffineConstraints<double>& c) {
  const unsigned n = dof.get_fe().n_components();
  std::map<dealii::types::global_dof_index, dealii::Point<2>> support;
  for (const DisplacementBC& bc : bcs)
    if (bc.where && support.empty())
      dealii::DoFTools::map_dofs_to_support_points(dealii::MappingQ1<2>(), dof, support);
  for (const DisplacementBC& bc : bcs) {
    std::vector<bool> components(n, false);
    components[0] = bc.x, components[1] = bc.y;
    const dealii::ComponentMask mask(components);
    // Increment = target - committed value, dof by dof (homogeneous: zero).
    dealii::AffineConstraints<double> target;
    target.reinit(relevant);
    if (inhomogeneous)
      dealii::VectorTools::interpolate_boundary_values(dof, bc.id, BCFunction(bc, n), target, mask);
    else
      dealii::VectorTools::interpolate_boundary_values(
          dof, bc.id, dealii::Functions::ZeroFunction<2>(n), target, mask);
    target.close();
    for (const auto& line : target.get_lines()) {
      if (!relevant.is_element(line.index) || c.is_constrained(line.index)) continue;
      if (bc.where) {
        const auto at = support.find(line.index);
        if (at == support.end() || !bc.where(at->second)) continue;
      }
      c.add_line(line.index);
      if (inhomogeneous)
        c.set_inhomogeneity(line.index, line.inhomogeneity - committed[line.index]);
    }
  }
}

namespace {

// Minus d/du of the force int N_i . t(x, n) |a| dA at face point q (tv = t(x, n) there),
// a = J F^-T N the moved area vector: with l = grad_X N_j F^-1, da = (tr l I - l^T) a,
// d|a| = n . da, dn = (I - n n) da / |a|, dx = N_j (Nanson's formula differentiated).
void add_follower_tangent(dealii::FEFaceValues<2>& ffv, const dealii::FEValuesExtractors::Vector& u,
                          unsigned q, const TractionBC& t, const dealii::Point<2>& x,
                          const Vec2& normal, const Vec2& tv, double length,
                          const dealii::Tensor<2, 2>& F, dealii::FullMatrix<double>& cell_matrix) {
  // The traction's derivatives by its point and its normal: central differences (exact for
  // a pressure -p n, which is linear in n).
  dealii::Tensor<2, 2> dt_dx, dt_dn;
  const double hx = 1e-7 * (1 + x.norm()), hn = 1e-7;
  for (unsigned k = 0; k < 2; ++k) {
    dealii::Point<2> xp = x, xm = x;
    xp[k] += hx, xm[k] -= hx;
    Vec2 np = normal, nm = normal;
    np[k] += hn, nm[k] -= hn;
    const Vec2 cx = (t.value(xp, normal) - t.value(xm, normal)) / (2 * hx);
    const Vec2 cn = (t.value(x, np) - t.value(x, nm)) / (2 * hn);
    for (unsigned r = 0; r < 2; ++r)
      dt_dx[r][k] = cx[r], dt_dn[r][k] = cn[r];
  }
  const Vec2 a = length / ffv.JxW(q) * normal; // |a| per reference length, along n
  const double a_norm = a.norm();
  const dealii::Tensor<2, 2> F_inverse = dealii::invert(F);
  const auto n = static_cast<unsigned>(cell_matrix.m());
  for (unsigned j = 0; j < n; ++j) {
    const dealii::Tensor<2, 2> l = ffv[u].gradient(j, q) * F_inverse;
    const Vec2 da = dealii::trace(l) * a - dealii::transpose(l) * a;
    const Vec2 dn = (da - (normal * da) * normal) / a_norm;
    const Vec2 dforce = (dt_dx * ffv[u].value(j, q) + dt_dn * dn) * a_norm + tv * (normal * da);
    for (unsigned i = 0; i < n; ++i)
      cell_matrix(i, j) -= (ffv[u].value(i, q) * dforce) * ffv.JxW(q);
  }
}

} // namespace

void add_tractions(const typename dealii::DoFHandler<2>::active_cell_iterator& cell,
                   dealii::FEFaceValues<2>& ffv, const dealii::FEValuesExtractors::Vector& u,
                   const std::vector<TractionBC>& tractions, dealii::Vector<double>& cell_rhs,
                   double& f_ext2, const dealii::PETScWrappers::MPI::Vector* configuration,
                   dealii::FullMatrix<double>* cell_matrix) {
  if (tractions.empty() || !cell->at_boundary()) return;
  const unsigned n = cell_rhs.size();
  std::vector<Vec2> uq(configuration ? ffv.n_quadrature_points : 0);
  std::vector<dealii::Tensor<2, 2>> gq(uq.size());
  for (const auto f : cell->face_indices()) {
    if (!cell->face(f)->at_boundary()) continue;
    for (const TractionBC& t : tractions) {
      if (cell->face(f)->boundary_id() != t.id) continue;
      ffv.reinit(cell, f);
      if (configuration) {
        ffv[u].get_function_values(*configuration, uq);
        ffv[u].get_function_gradients(*configuration, gq);
      }
      for (unsigned q = 0; q < ffv.n_quadrature_points; ++q) {
        dealii::Point<2> x = ffv.quadrature_point(q);
        Vec2 normal = ffv.normal_vector(q);
        double length = ffv.JxW(q);
        dealii::Tensor<2, 2> F;
        if (configuration) {
          // The moved face: n da = J F^-T N dA (Nanson).
          F = kinematics::deformation_gradient(gq[q]);
          const Vec2 a = kinematics::nanson(F, normal);
          x += uq[q], length *= a.norm(), normal = a / a.norm();
        }
        const Vec2 tv = t.value(x, normal);
        for (unsigned i = 0; i < n; ++i) {
          const double ti = (ffv[u].value(i, q) * tv) * length;
          cell_rhs(i) += ti;
          f_ext2 += ti * ti;
        }
        if (cell_matrix && configuration)
          add_follower_tangent(ffv, u, q, t, x, normal, tv, length, F, *cell_matrix);
      }
    }
  }
}

} // namespace mesogran::fem
