#include "dem/grains.hpp"

#include <cmath>

namespace mesogran::dem {

double grain_mass(double r, double rho, MassModel model, double thickness) {
  if (model == MassModel::kSphere) return 4.0 / 3.0 * M_PI * r * r * r * rho;
  return M_PI * r * r * thickness * rho;
}

double grain_inertia(double r, double mass, MassModel model) {
  return (model == MassModel::kSphere ? 0.4 : 0.5) * mass * r * r; // J = 2/5 m r^2 (§2.2.2)
}

void Grains::add(double x0, double y0, double radius, double rho, MassModel model, double thickness,
                 std::uint8_t blocked_mask) {
  const double mass = grain_mass(radius, rho, model, thickness);
  x.push_back(x0);
  y.push_back(y0);
  vx.push_back(0);
  vy.push_back(0);
  w.push_back(0);
  theta.push_back(0);
  r.push_back(radius);
  m.push_back(mass);
  J.push_back(grain_inertia(radius, mass, model));
  inv_m.push_back(1.0 / m.back());
  inv_J.push_back(1.0 / J.back());
  fx.push_back(0);
  fy.push_back(0);
  tq.push_back(0);
  blocked.push_back(blocked_mask);
  id.push_back(static_cast<std::int64_t>(id.size()));
}

void Grains::update_masses(double rho, MassModel model, double thickness) {
  for (std::size_t i = 0; i < size(); ++i) {
    m[i] = grain_mass(r[i], rho, model, thickness);
    J[i] = grain_inertia(r[i], m[i], model);
  }
  update_inverse_masses();
}

void Grains::update_inverse_masses() {
  inv_m.resize(size());
  inv_J.resize(size());
  for (std::size_t i = 0; i < size(); ++i) {
    inv_m[i] = 1.0 / m[i];
    inv_J[i] = 1.0 / J[i];
  }
}

namespace {
template <class T> void apply(std::vector<T>& v, const std::vector<std::uint32_t>& perm) {
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < perm.size(); ++k)
    out[k] = v[perm[k]];
  v.swap(out);
}
} // namespace

void Grains::permute(const std::vector<std::uint32_t>& perm) {
  for (auto* v : {&x, &y, &vx, &vy, &w, &theta, &r, &m, &J, &inv_m, &inv_J, &fx, &fy, &tq})
    apply(*v, perm);
  apply(blocked, perm);
  apply(id, perm);
}

long Grains::find(std::int64_t gid) const {
  for (std::size_t i = 0; i < id.size(); ++i)
    if (id[i] == gid) return static_cast<long>(i);
  return -1;
}

} // namespace mesogran::dem
