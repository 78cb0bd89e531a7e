// The contact model, LAMMPS GRANULAR style: normal, tangential and damping sub-models
// (normal.hpp, tangential.hpp, damping.hpp, rolling.hpp) and one inline evaluation, respond(), that
// the pair kernel, the wall kernel and every reader of contact forces share. A new sub-model is a
// new header with its parameters listed in ContactModel::each_parameter and its term in respond().
#pragma once

#include <algorithm>
#include <type_traits>

#include "dem/contact/damping.hpp"
#include "dem/contact/normal.hpp"
#include "dem/contact/rolling.hpp"
#include "dem/contact/tangential.hpp"

namespace mesogran::dem {

// The thesis's law (§2.2.1): linear normal, incremental Coulomb tangential, optional dashpot.
// Grain-wall friction is a property of each wall (Wall::friction), not of the model.
struct ContactModel {
  LinearNormal normal;
  CoulombTangential tangential;
  NormalViscousDamping damping;
  ElasticPlasticRolling rolling;
  double friction = 0.7002075382097097; // mu = tan(phi) between grains (35 deg)

  // f(key, value) for every parameter: what the checkpoint stores and validate() checks.
  template <class Model, class F> static void each_parameter(Model& m, F&& f) {
    f("young", m.normal.young);
    f("stiffness_ratio", m.tangential.stiffness_ratio);
    f("damping_ratio", m.damping.ratio);
    f("friction", m.friction);
    f("rolling_coefficient", m.rolling.coefficient);
    f("rolling_stiffness_ratio", m.rolling.stiffness_ratio);
  }
  // Throws InputError saying which parameter is out of range.
  void validate() const;
};

// Calls f(damped, rolling), two std::bool_constant, for the optional sub-models the model uses:
// a kernel templated on them is instantiated for each combination and pays only for its own.
template <class F> void with_sub_models(const ContactModel& m, F&& f) {
  const bool damped = m.damping.active(), rolling = m.rolling.active();
  if (damped && rolling)
    f(std::true_type{}, std::true_type{});
  else if (damped)
    f(std::true_type{}, std::false_type{});
  else if (rolling)
    f(std::false_type{}, std::true_type{});
  else
    f(std::false_type{}, std::false_type{});
}

// What the kernel measured of one contact with overlap delta > 0, this step.
struct ContactKinematics {
  double kn = 0;             // N/m, normal stiffness (2.7)
  double delta = 0;          // m, overlap (2.8)
  double vn = 0;             // m/s, normal approach speed (positive when closing); Damped only
  double vt = 0;             // m/s, tangential relative speed v_1/2 . t (2.13)
  double spin = 0;           // rad/s, omega_1 - omega_2 (omega_1 at a wall); Rolling only
  double rolling_radius = 0; // m, R_r = r1 r2 / (r1 + r2) (r1 at a wall); Rolling only
  double reduced_mass = 0;   // kg, m1 m2 / (m1 + m2) (m1 at a wall); Damped only
  double mu = 0;             // friction coefficient of this contact (grain or wall)
  double dt = 0;             // s, the step of the increments (2.14)
};

// What a contact exerts this step: on body 2 along n and t = ez x n, and the moment on body 1.
struct ContactResponse {
  double kt = 0;         // N/m, tangential stiffness (2.10)
  double fn_elastic = 0; // N, spring part k_n delta (2.6): the Coulomb bound and (3.14) use it
  double fn = 0;         // N, total normal force (spring + dashpot, >= 0)
  double ft = 0;         // N, tangential force (2.16)
  double slipped = 0;    // J, slip dissipation of this step (3.17)
  double viscous = 0;    // J, dashpot dissipation of this step
  double kr = 0;         // N m/rad, rolling stiffness (Rolling only)
  double moment = 0;     // N m, rolling moment on body 1 (body 2 gets -moment)
  double rolled = 0;     // J, rolling dissipation of this step
};

// The one evaluation of a contact: updates the stored tangential displacement ut (2.14-2.16)
// and, with Rolling, the rolling rotation roll. Damped and Rolling are compile-time so that
// the thesis's law (neither) pays for neither.
template <bool Damped, bool Rolling>
inline ContactResponse respond(const ContactModel& model, const ContactKinematics& c, double& ut,
                               double& roll) {
  ContactResponse r;
  r.kt = model.tangential.stiffness(c.kn);           // (2.10)
  r.fn_elastic = LinearNormal::force(c.kn, c.delta); // (2.6)
  r.fn = r.fn_elastic;
  if constexpr (Damped) {
    const double fd = model.damping.force(c.kn, c.reduced_mass, c.vn);
    r.viscous = fd * c.vn * c.dt;
    r.fn = std::max(0.0, r.fn_elastic + fd);
  }
  r.ft = CoulombTangential::update(ut, c.vt * c.dt, r.kt, r.fn_elastic, c.mu, r.slipped);
  if constexpr (Rolling) {
    r.kr = model.rolling.stiffness(c.kn, c.rolling_radius);
    r.moment =
        model.rolling.update(roll, c.spin * c.dt, r.kr, c.rolling_radius, r.fn_elastic, r.rolled);
  } else {
    (void)roll;
  }
  return r;
}

// Energy stored in a contact after respond() (3.14; with Rolling, its spring too).
template <bool Rolling>
inline double stored_energy(const ContactResponse& r, double delta, double ut, double roll) {
  const double e = 0.5 * (r.fn_elastic * delta + r.kt * ut * ut);
  if constexpr (Rolling)
    return e + ElasticPlasticRolling::energy(r.kr, roll);
  else
    return (void)roll, e;
}

} // namespace mesogran::dem
