#include "fem/constitutive.hpp"

#include "base/error.hpp"
#include <cmath>

namespace mesogran::fem {

namespace {

constexpr double kPi = 3.14159265358979323846;

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

void check_elastic(double young, double poisson) {
  require(young > 0 && std::isfinite(young), "Young's modulus must be positive and finite");
  require(poisson > -1 && poisson < 0.5, "Poisson's ratio must lie in (-1, 0.5)");
}

// tan(angle) / sqrt(9 + 12 tan^2(angle)): the plane-strain match of a Mohr-Coulomb angle.
double plane_strain_match(double angle_deg) {
  const double t = std::tan(angle_deg * kPi / 180.0);
  return t / std::sqrt(9.0 + 12.0 * t * t);
}

} // namespace

Tensor4 elastic_stiffness(double young, double poisson) {
  const double lambda = young * poisson / ((1 + poisson) * (1 - 2 * poisson));
  const double mu = young / (2 * (1 + poisson));
  const Tensor2 I = dealii::unit_symmetric_tensor<3>();
  return lambda * dealii::outer_product(I, I) + 2 * mu * dealii::identity_tensor<3>();
}

LinearElastic::LinearElastic(double young, double poisson) {
  check_elastic(young, poisson);
  stiffness_ = elastic_stiffness(young, poisson);
}

MaterialResponse LinearElastic::update(const MaterialState& committed,
                                       const Tensor2& strain_increment) const {
  MaterialResponse r;
  r.state = committed;
  r.state.stress += stiffness_ * strain_increment;
  r.tangent = stiffness_;
  return r;
}

void check_frictional_parameters(const DruckerPragerParameters& p) {
  check_elastic(p.young, p.poisson);
  require(p.cohesion >= 0 && std::isfinite(p.cohesion), "cohesion must be >= 0");
  require(p.friction_deg >= 0 && p.friction_deg < 90, "friction angle must lie in [0, 90) degrees");
  require(p.dilatancy_deg >= 0 && p.dilatancy_deg <= p.friction_deg,
          "dilatancy angle must lie in [0, friction angle] degrees");
  require(p.cohesion > 0 || p.friction_deg > 0,
          "cohesion and friction angle are both zero: the material has no strength");
  require(p.softening >= 0 && std::isfinite(p.softening), "softening modulus must be >= 0");
  require(p.residual_cohesion >= 0 && p.residual_cohesion <= p.cohesion,
          "residual cohesion must lie in [0, cohesion]");
}

DruckerPrager::DruckerPrager(const DruckerPragerParameters& p) {
  check_frictional_parameters(p);
  stiffness_ = elastic_stiffness(p.young, p.poisson);
  bulk_ = p.young / (3 * (1 - 2 * p.poisson));
  shear_ = p.young / (2 * (1 + p.poisson));
  alpha_ = plane_strain_match(p.friction_deg);
  beta_ = plane_strain_match(p.dilatancy_deg);
  const double t = std::tan(p.friction_deg * kPi / 180.0);
  match_ = 3 / std::sqrt(9.0 + 12.0 * t * t);
  cohesion_ = p.cohesion, softening_ = p.softening, residual_ = p.residual_cohesion;
  require(match_ * softening_ < shear_ + 9 * bulk_ * alpha_ * beta_,
          "softening modulus too large: H m must stay below G + 9 K alpha beta (" +
              std::to_string((shear_ + 9 * bulk_ * alpha_ * beta_) / match_) + " Pa here)");
}

double DruckerPrager::k(double kappa) const {
  return match_ * std::max(residual_, cohesion_ - softening_ * kappa);
}

double DruckerPrager::yield_function(const Tensor2& stress, double kappa) const {
  const Tensor2 s = dealii::deviator(stress);
  return std::sqrt(0.5 * (s * s)) + alpha_ * dealii::trace(stress) - k(kappa);
}

MaterialResponse DruckerPrager::update(const MaterialState& committed,
                                       const Tensor2& strain_increment) const {
  MaterialResponse r;
  r.state = committed;
  const Tensor2 trial = committed.stress + stiffness_ * strain_increment; // elastic predictor
  const double I1 = dealii::trace(trial);
  const Tensor2 s = dealii::deviator(trial);
  const double q = std::sqrt(0.5 * (s * s)); // sqrt(J2)
  const double kappa = committed.plastic_multiplier, k0 = k(kappa);
  double f = q + alpha_ * I1 - k0;
  // Admissible to round-off of the trial stress: elastic.
  if (f <= 1e-12 * (k0 + q + std::fabs(alpha_ * I1))) {
    r.state.stress = trial;
    r.tangent = stiffness_;
    return r;
  }
  r.plastic = true;
  const double G = shear_, K = bulk_;
  const Tensor2 I = dealii::unit_symmetric_tensor<3>();
  // Cone: sqrt(J2) and I1 fall linearly with the multiplier and, while c softens, so does k:
  // f(dl) = f - dl (G + 9 K a b - m H). Past the residual cohesion k is constant again.
  const double slope = k(kappa) > match_ * residual_ ? match_ * softening_ : 0.0;
  double A = G + 9 * K * alpha_ * beta_ - slope;
  double dl = f / A;
  if (slope > 0 && k(kappa + dl) <= match_ * residual_) {
    f = q + alpha_ * I1 - match_ * residual_;
    A = G + 9 * K * alpha_ * beta_;
    dl = f / A;
  }
  if (q - G * dl > 0) {
    const Tensor2 n = s / q;                           // dg/dsigma = n / 2 + beta I
    const Tensor2 flow = G * n + 3 * K * beta_ * I;    // C : dg/dsigma
    const Tensor2 normal = G * n + 3 * K * alpha_ * I; // df/dsigma : C
    r.state.stress = trial - dl * flow;
    r.state.plastic_strain += dl * (0.5 * n + beta_ * I);
    r.state.plastic_multiplier += dl;
    // Consistent tangent: the predictor, less the multiplier's change along the flow, less
    // the rotation of n at fixed multiplier (non-symmetric unless alpha = beta).
    r.tangent =
        stiffness_ - dealii::outer_product(flow, normal) / A -
        (2 * G * G * dl / q) * (dealii::deviator_tensor<3>() - 0.5 * dealii::outer_product(n, n));
    return r;
  }
  // Apex (alpha > 0 here: without friction q - G dl = k > 0): the stress is the apex, fixed,
  // so the tangent vanishes (up to a trace that keeps the stiffness matrix regular); the
  // whole difference to the predictor is plastic.
  r.apex = true;
  r.state.stress = (k(kappa + dl) / (3 * alpha_)) * I;
  const Tensor2 excess = trial - r.state.stress;
  r.state.plastic_strain +=
      dealii::deviator(excess) / (2 * G) + (dealii::trace(excess) / (9 * K)) * I;
  r.state.plastic_multiplier += dl;
  r.tangent = 1e-6 * stiffness_; // see MohrCoulomb: keeps the matrix regular, not the answer
  return r;
}

} // namespace mesogran::fem
