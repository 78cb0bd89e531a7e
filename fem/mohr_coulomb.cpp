#include "fem/mohr_coulomb.hpp"

#include <deal.II/base/tensor.h>

#include <array>
#include <cmath>

#include "base/error.hpp"

namespace mesogran::fem {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kApexStiffness = 1e-6; // fraction of the elastic tangent kept at the apex

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<Vec3, 3>;

double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

} // namespace

MohrCoulomb::MohrCoulomb(const DruckerPragerParameters& p) {
  check_frictional_parameters(p);
  if (p.softening != 0)
    throw InputError("cohesion softening is implemented for the Drucker-Prager law only");
  stiffness_ = elastic_stiffness(p.young, p.poisson);
  bulk_ = p.young / (3 * (1 - 2 * p.poisson));
  shear_ = p.young / (2 * (1 + p.poisson));
  sin_phi_ = std::sin(p.friction_deg * kPi / 180.0);
  cos_phi_ = std::cos(p.friction_deg * kPi / 180.0);
  sin_psi_ = std::sin(p.dilatancy_deg * kPi / 180.0);
  cohesion_ = p.cohesion;
}

double MohrCoulomb::yield_function(const Tensor2& stress) const {
  // Jacobi, as in update(): the closed-form eigenvalues lose about 1e-8 of the stress.
  const auto e = dealii::eigenvectors(stress, dealii::SymmetricTensorEigenvectorMethod::jacobi);
  return (e[0].first - e[2].first) + (e[0].first + e[2].first) * sin_phi_ -
         2 * cohesion_ * cos_phi_;
}

MaterialResponse MohrCoulomb::update(const MaterialState& committed,
                                     const Tensor2& strain_increment) const {
  MaterialResponse r;
  r.state = committed;
  const Tensor2 trial = committed.stress + stiffness_ * strain_increment;
  const double K = bulk_, G = shear_, lambda = K - 2 * G / 3;
  const auto eig = dealii::eigenvectors(trial, dealii::SymmetricTensorEigenvectorMethod::jacobi);
  const Vec3 st{{eig[0].first, eig[1].first, eig[2].first}}; // s1 >= s2 >= s3
  const double cc = 2 * cohesion_ * cos_phi_;
  // Plane (i, j): f = (si - sj) + (si + sj) sin phi - 2 c cos phi; its normal and the elastic
  // image of the potential's normal (the return direction).
  const auto normal = [&](int i, int j) {
    Vec3 n{{0, 0, 0}};
    n[i] = 1 + sin_phi_, n[j] = -1 + sin_phi_;
    return n;
  };
  const auto flow = [&](int i, int j) {
    Vec3 g{{0, 0, 0}};
    g[i] = 1 + sin_psi_, g[j] = -1 + sin_psi_;
    const double tr = g[0] + g[1] + g[2];
    return Vec3{
        {lambda * tr + 2 * G * g[0], lambda * tr + 2 * G * g[1], lambda * tr + 2 * G * g[2]}};
  };
  const double f_main = dot(normal(0, 2), st) - cc;
  if (f_main <= 1e-12 * (std::fabs(st[0]) + std::fabs(st[2]) + cc)) {
    r.state.stress = trial;
    r.tangent = stiffness_;
    return r;
  }
  r.plastic = true;
  // Returns along the active planes; J = d(principal stress) / d(principal trial stress).
  Vec3 s = st;
  Mat3 J{};
  double multiplier = 0;
  const auto ordered = [](const Vec3& v) {
    const double tol = 1e-12 * (std::fabs(v[0]) + std::fabs(v[2]) + 1e-300);
    return v[0] >= v[1] - tol && v[1] >= v[2] - tol;
  };
  bool done = false;
  { // main plane (1, 3)
    const Vec3 n = normal(0, 2), q = flow(0, 2);
    const double a = dot(n, q), dg = f_main / a;
    for (int k = 0; k < 3; ++k)
      s[k] = st[k] - dg * q[k];
    if (ordered(s)) {
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          J[i][j] = (i == j) - q[i] * n[j] / a;
      multiplier = dg;
      r.planes = 1;
      done = true;
    }
  }
  if (!done) { // an edge: planes (1, 3) and (1, 2) when s2 fell below s3, else (1, 3), (2, 3)
    const bool right = s[1] < s[2];
    const Vec3 na = normal(0, 2), qa = flow(0, 2);
    const Vec3 nb = right ? normal(0, 1) : normal(1, 2), qb = right ? flow(0, 1) : flow(1, 2);
    const double A[2][2] = {{dot(na, qa), dot(na, qb)}, {dot(nb, qa), dot(nb, qb)}};
    const double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    const double Ai[2][2] = {{A[1][1] / det, -A[0][1] / det}, {-A[1][0] / det, A[0][0] / det}};
    const double fa = dot(na, st) - cc, fb = dot(nb, st) - cc;
    const double ga = Ai[0][0] * fa + Ai[0][1] * fb, gb = Ai[1][0] * fa + Ai[1][1] * fb;
    for (int k = 0; k < 3; ++k)
      s[k] = st[k] - ga * qa[k] - gb * qb[k];
    if (ga >= 0 && gb >= 0 && ordered(s)) {
      // J = I - [qa qb] A^-1 [na; nb]
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          J[i][j] = (i == j) - (qa[i] * (Ai[0][0] * na[j] + Ai[0][1] * nb[j]) +
                                qb[i] * (Ai[1][0] * na[j] + Ai[1][1] * nb[j]));
      multiplier = ga + gb;
      r.planes = 2;
      done = true;
    }
  }
  if (!done) { // apex, at c cot(phi) in tension (phi > 0 here: without friction the edges hold)
    r.apex = true;
    const double apex = cohesion_ * cos_phi_ / sin_phi_;
    s = Vec3{{apex, apex, apex}};
    // The consistent tangent vanishes at the apex. kApexStiffness x the elastic one (normal
    // and shear parts, below) keeps the stiffness matrix regular where a whole cell sits at
    // the apex (near a free surface in tension); the residual is exact, so converged
    // solutions do not change.
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        J[i][j] = kApexStiffness * (i == j);
    multiplier = 0;
  }

  // Back to the tensor basis of the trial stress's principal directions.
  std::array<Tensor2, 3> E;
  for (int a = 0; a < 3; ++a)
    E[a] = dealii::symmetrize(dealii::outer_product(eig[a].second, eig[a].second));
  Tensor2 stress;
  for (int a = 0; a < 3; ++a)
    stress += s[a] * E[a];
  r.state.stress = stress;
  const Tensor2 excess = trial - stress;
  r.state.plastic_strain += dealii::deviator(excess) / (2 * G) +
                            (dealii::trace(excess) / (9 * K)) * dealii::unit_symmetric_tensor<3>();
  r.state.plastic_multiplier += multiplier;

  // Tangent: d s_a / d eps_b = sum_c J_ac D^e_cb (principal), plus the spin of the frame,
  // 2 (s_a - s_b) / (e_a - e_b) M_ab (x) M_ab with e_a - e_b = (st_a - st_b) / 2G.
  Mat3 Dp{};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c)
        Dp[a][b] += J[a][c] * (lambda + 2 * G * (c == b));
  Tensor4 D;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      D += Dp[a][b] * dealii::outer_product(E[a], E[b]);
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b) {
      const double gap = st[a] - st[b];
      // At the apex s_a = s_b, so the spin term would remove all shear stiffness: the
      // elastic shear modulus times kApexStiffness takes its place (the regular trace above).
      const double coef = r.apex ? kApexStiffness * 2 * G
                          : std::fabs(gap) > 1e-10 * (std::fabs(st[0]) + std::fabs(st[2]) + cc)
                              ? 2 * G * (s[a] - s[b]) / gap
                              : Dp[a][a] - Dp[a][b]; // the limit for coincident trial values
      const Tensor2 M = dealii::symmetrize(dealii::outer_product(eig[a].second, eig[b].second));
      D += 2 * coef * dealii::outer_product(M, M);
    }
  r.tangent = D;
  return r;
}

} // namespace mesogran::fem
