// Updated-Lagrangian kinematics of a plane-strain load step (issue 19 item 2), the scheme of
// Guo & Zhao's FEMxDEM (yade's msFEM2D.solve): the step's displacement increment du is
// differentiated on the configuration of the last commit, x_n = X + u_n, and equilibrium is
// written on the trial configuration x = X + u_n + du. The solver keeps the reference mesh and
// maps through F = I + grad_X u, exact for an isoparametric element: its Eulerian mapping
// x(xi) = X(xi) + u_h(X(xi)) has dx/dX = I + grad_X u_h.
#pragma once

#include <deal.II/base/symmetric_tensor.h>
#include <deal.II/base/tensor.h>

#include "fem/constitutive.hpp"

namespace mesogran::fem::kinematics {

using Grad2 = dealii::Tensor<2, 2>;
using Vec2 = dealii::Tensor<1, 2>;

inline Grad2 identity() {
  Grad2 I;
  I[0][0] = I[1][1] = 1;
  return I;
}

// F = I + grad u.
inline Grad2 deformation_gradient(const Grad2& grad_u) {
  return identity() + grad_u;
}

// d du / d x_n = grad_X du F_n^-1, F_n = I + grad_X u_n: the increment's gradient on the
// configuration of the last commit.
inline Grad2 spatial_increment(const Grad2& grad_du, const Grad2& grad_un) {
  return grad_du * dealii::invert(deformation_gradient(grad_un));
}

// grad_X N F^-1: a shape function's gradient on the configuration of F.
inline Vec2 spatial_gradient(const Vec2& grad_n, const Grad2& F_inverse) {
  return grad_n * F_inverse;
}

// Hughes & Winget (1980): the incremental rotation of the spin W = skew(L),
// R = (I - W/2)^-1 (I + W/2), orthogonal for any W; turns a stress with the material.
inline Grad2 incremental_rotation(const Grad2& L) {
  const Grad2 W = 0.5 * (L - dealii::transpose(L));
  const Grad2 I = identity();
  return dealii::invert(I - 0.5 * W) * (I + 0.5 * W);
}

// The in-plane block of a plane-strain tensor.
inline Grad2 in_plane(const Tensor2& s) {
  Grad2 a;
  for (unsigned i = 0; i < 2; ++i)
    for (unsigned j = 0; j < 2; ++j)
      a[i][j] = s[i][j];
  return a;
}

// R s R^T on the in-plane block of a plane-strain tensor (zz kept; xz, yz zero).
inline Tensor2 rotate_in_plane(const Tensor2& s, const Grad2& R) {
  const Grad2 r = R * in_plane(s) * dealii::transpose(R);
  Tensor2 out = s;
  out[0][0] = r[0][0], out[1][1] = r[1][1], out[0][1] = 0.5 * (r[0][1] + r[1][0]);
  return out;
}

// The change of R s R^T (rotate_in_plane, s symmetric) with the increment's gradient L, set up
// once per point for the derivatives along every shape function.
class RotatedStressDerivative {
public:
  RotatedStressDerivative(const Tensor2& s, const Grad2& L)
      : a_(in_plane(s)), R_(incremental_rotation(L)),
        A_inverse_(dealii::invert(identity() - 0.25 * (L - dealii::transpose(L)))) {}
  // Along dL: dR s R^T + R s dR^T, where dR = A^-1 (dW / 2) (R + I), A = I - W/2,
  // dW = skew(dL) (differentiating R = A^-1 (I + W/2)); zz and the out-of-plane shears zero.
  Tensor2 along(const Grad2& dL) const {
    const Grad2 dR = A_inverse_ * (0.25 * (dL - dealii::transpose(dL))) * (R_ + identity());
    const Grad2 d = dR * a_ * dealii::transpose(R_) + R_ * a_ * dealii::transpose(dR);
    Tensor2 out;
    out[0][0] = d[0][0], out[1][1] = d[1][1], out[0][1] = 0.5 * (d[0][1] + d[1][0]);
    return out;
  }

private:
  Grad2 a_, R_, A_inverse_;
};

// The initial-stress part of the tangent of the internal force int (grad_X N_i F^-1) : s J dX
// between two vector shape functions whose gradients on the configuration x are gi and gj
// (grad_X N F^-1): d(F^-1) = -F^-1 grad_X N_j F^-1 and dJ = J tr(gj) give
// -(gi gj) : s + (gi : s) tr(gj), per unit of J dX (s the in-plane Cauchy stress).
inline double initial_stress_stiffness(const Grad2& gi, const Grad2& gj, const Tensor2& s) {
  double a = 0, b = 0;
  for (unsigned i = 0; i < 2; ++i)
    for (unsigned j = 0; j < 2; ++j) {
      a += (gi[i][0] * gj[0][j] + gi[i][1] * gj[1][j]) * s[i][j];
      b += gi[i][j] * s[i][j];
    }
  return -a + b * (gj[0][0] + gj[1][1]);
}

// Nanson's formula: the area vector n da = det(F) F^-T N dA of a reference face element
// (unit normal N, length dA = 1), m/m.
inline Vec2 nanson(const Grad2& F, const Vec2& N) {
  return dealii::determinant(F) * (dealii::transpose(dealii::invert(F)) * N);
}

} // namespace mesogran::fem::kinematics
