// The contact model, LAMMPS GRANULAR style: normal, tangential and damping sub-models
// (normal.hpp, tangential.hpp, damping.hpp) and one inline evaluation, respond(), that the pair
// kernel, the wall kernel and every reader of contact forces share. A new sub-model is a new
// header with its parameters listed in ContactModel::each_parameter and its term in respond().
#pragma once

#include <algorithm>

#include "dem/contact/damping.hpp"
#include "dem/contact/normal.hpp"
#include "dem/contact/tangential.hpp"

namespace mesogran::dem {

// The thesis's law (§2.2.1): linear normal, incremental Coulomb tangential, optional dashpot.
// Grain-wall friction is a property of each wall (Wall::friction), not of the model.
struct ContactModel {
  LinearNormal normal;
  CoulombTangential tangential;
  NormalViscousDamping damping;
  double friction = 0.7002075382097097; // mu = tan(phi) between grains (35 deg)

  // f(key, value) for every parameter: what the checkpoint stores and validate() checks.
  template <class Model, class F> static void each_parameter(Model& m, F&& f) {
    f("young", m.normal.young);
    f("stiffness_ratio", m.tangential.stiffness_ratio);
    f("damping_ratio", m.damping.ratio);
    f("friction", m.friction);
  }
  // Throws InputError naming the first parameter out of range (contact_model.cpp).
  void validate() const;
};

// What a contact exerts this step, on the second body along n and t = ez x n.
struct ContactResponse {
  double kt = 0;         // N/m, tangential stiffness (2.10)
  double fn_elastic = 0; // N, spring part k_n delta (2.6): the Coulomb bound and (3.14) use it
  double fn = 0;         // N, total normal force (spring + dashpot, >= 0)
  double ft = 0;         // N, tangential force (2.16)
  double slipped = 0;    // J, slip dissipation of this step (3.17)
  double viscous = 0;    // J, dashpot dissipation of this step
};

// The one evaluation of a contact with overlap delta > 0 and normal stiffness kn: vn is the
// normal approach speed (positive when closing), vt the tangential relative speed v_1/2 . t
// (2.13), ut the stored tangential displacement (updated, 2.14-2.16), dt the step, mu the
// friction of this contact. reduced_mass is read only when Damped.
template <bool Damped>
inline ContactResponse respond(const ContactModel& model, double kn, double delta, double vn,
                               double vt, double reduced_mass, double mu, double dt, double& ut) {
  ContactResponse r;
  r.kt = model.tangential.stiffness(kn);         // (2.10)
  r.fn_elastic = LinearNormal::force(kn, delta); // (2.6)
  r.fn = r.fn_elastic;
  if constexpr (Damped) {
    const double fd = model.damping.force(kn, reduced_mass, vn);
    r.viscous = fd * vn * dt;
    r.fn = std::max(0.0, r.fn_elastic + fd);
  } else {
    (void)vn;
    (void)reduced_mass;
  }
  r.ft = CoulombTangential::update(ut, vt * dt, r.kt, r.fn_elastic, mu, r.slipped); // (2.14-16)
  return r;
}

// Energy stored in a contact after respond() (3.14).
inline double stored_energy(const ContactResponse& r, double delta, double ut) {
  return 0.5 * (r.fn_elastic * delta + r.kt * ut * ut);
}

} // namespace mesogran::dem
