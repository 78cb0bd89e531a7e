#include "apps/verify/verification.hpp"

#include "apps/verify/case_tools.hpp"
#include "apps/verify/fem_cases.hpp"
#include "apps/verify/rolling_cases.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <random>
#include <stdexcept>

#include "base/error.hpp"
#include "dem/packing.hpp"
#include "dem/timestep.hpp"

namespace mesogran::app {

using namespace mesogran::dem;

namespace {

// Two grains, free, head-on (vt = 0) or oblique; returns the simulation after separation.
struct Collision {
  double duration = 0, dvn2 = 0, dw2 = 0, jn = 0, jt = 0, m = 0, J = 0, r = 0, kn = 0;
};
Collision collide(double fraction, double vn, double vt, double mu) {
  Simulation sim;
  sim.thickness = 0.04;
  const double r = 4e-3;
  sim.grains.add(0.0, 0.0, r, 24000, MassModel::kSphere, 0.04);
  sim.grains.add(2 * r + 1e-5, 0.0, r, 24000, MassModel::kSphere, 0.04);
  sim.grains.vx = {0.5 * vn, -0.5 * vn};
  sim.grains.vy = {0.5 * vt, -0.5 * vt};
  sim.law.friction = mu;
  sim.timestep.fraction = fraction;
  sim.timestep.update_interval = 0;
  sim.neighbor.sort_grains = false;
  sim.initialize();
  Collision c;
  c.m = sim.grains.m[1];
  c.J = sim.grains.J[1];
  c.r = r;
  c.kn = sim.law.normal.stiffness(r, r);
  const double vx0 = sim.grains.vx[1], w0 = sim.grains.w[1];
  // Gap at the force time of each step; crossings interpolated linearly in time.
  double prev_gap = 0, t_prev = 0, t_on = -1, t_off = -1;
  for (int s = 0; s < 1000000 && t_off < 0; ++s) {
    const double t = sim.time;
    const double gap =
        std::hypot(sim.grains.x[1] - sim.grains.x[0], sim.grains.y[1] - sim.grains.y[0]) - 2 * r;
    if (s > 0 && prev_gap > 0 && gap <= 0)
      t_on = t_prev + (t - t_prev) * prev_gap / (prev_gap - gap);
    if (s > 0 && t_on >= 0 && prev_gap <= 0 && gap > 0)
      t_off = t_prev + (t - t_prev) * (-prev_gap) / (gap - prev_gap);
    prev_gap = gap;
    t_prev = t;
    // Impulse on grain 2 in the contact frame of this step's force evaluation.
    const double dx = sim.grains.x[1] - sim.grains.x[0], dy = sim.grains.y[1] - sim.grains.y[0];
    const double d = std::hypot(dx, dy), nx = dx / d, ny = dy / d;
    sim.advance();
    c.jn += (sim.grains.fx[1] * nx + sim.grains.fy[1] * ny) * sim.dt;
    c.jt += (-sim.grains.fx[1] * ny + sim.grains.fy[1] * nx) * sim.dt;
  }
  c.duration = t_off - t_on;
  c.dvn2 = sim.grains.vx[1] - vx0;
  c.dw2 = sim.grains.w[1] - w0;
  return c;
}

VerifyResult case_a() {
  VerifyResult res;
  double first_err = 0, last_err = 0, worst_e = 0;
  for (double f : {0.4, 0.2, 0.1, 0.05}) {
    const double t0 = now_s();
    const Collision c = collide(f, 0.2, 0.0, 0.5);
    const double sec = now_s() - t0;
    const double exact = M_PI * std::sqrt(0.5 * c.m / c.kn); // pi sqrt(m*/kn), m* = m/2
    const double restitution = c.dvn2 / 0.1 - 1.0;           // grain 2: -0.1 m/s -> +e 0.1 m/s
    res.rows.push_back({"a", "contact duration [s]", frac_label(f), c.duration, exact,
                        rel(c.duration, exact), sec});
    res.rows.push_back(
        {"a", "restitution [-]", frac_label(f), restitution, 1.0, rel(restitution, 1.0), sec});
    if (f == 0.4) first_err = rel(c.duration, exact);
    last_err = rel(c.duration, exact);
    worst_e = std::max(worst_e, rel(restitution, 1.0));
  }
  res.passed = last_err < 1e-3 && last_err < first_err && worst_e < 1e-2;
  res.verdict =
      "duration error at dt=0.05 dt_cr < 1e-3 and decreasing with dt; |e-1| < 1e-2 at every dt";
  return res;
}

VerifyResult case_b() {
  VerifyResult res;
  const double mu = 0.3;
  bool ok = true;
  for (double f : {0.4, 0.2, 0.1}) {
    const double t0 = now_s();
    const Collision c = collide(f, 0.2, 1.0, mu); // v_t / v_n = 5: gross sliding throughout
    const double sec = now_s() - t0;
    const double ratio = std::fabs(c.jt) / (mu * c.jn);
    // Spin from the tangential impulse at lever arm ~ r: J dw = -r Jt (torque of ft t at -r n).
    const double spin_exact = -c.r * c.jt / c.J;
    res.rows.push_back({"b", "Jt/(mu Jn) [-]", frac_label(f), ratio, 1.0, rel(ratio, 1.0), sec});
    res.rows.push_back({"b", "spin change [rad/s]", frac_label(f), c.dw2, spin_exact,
                        rel(c.dw2, spin_exact), sec});
    ok = ok && ratio <= 1.0 + 1e-9 && ratio > 0.97 && rel(c.dw2, spin_exact) < 0.01;
  }
  res.passed = ok;
  res.verdict =
      "Jt <= mu Jn (to 1e-9) and > 0.97 mu Jn (sliding throughout); spin = r Jt / J within 1%";
  return res;
}

// Sphere resting on a frictional floor, gravity tilted by theta: fitted acceleration along x.
double incline(double theta_deg, double mu, double fraction, double& slip_ratio) {
  Simulation sim = sphere_on_floor(theta_deg * M_PI / 180.0, mu, fraction);
  double max_x = 0;
  const double a = fitted_acceleration(sim, max_x);
  slip_ratio = (sim.grains.vx[0] + sim.grains.w[0] * kSphereRadius) / sim.grains.vx[0]; // 0: rolls
  return a;
}

VerifyResult case_c() {
  VerifyResult res;
  const double g = 9.81;
  bool ok = true;
  struct Regime {
    const char* name;
    double theta, mu, exact;
  };
  const double th1 = 20 * M_PI / 180, th2 = 60 * M_PI / 180;
  const Regime regimes[] = {
      {"rolling a [m/s2] (tan th < 7/2 mu)", 20, 0.3, 5.0 / 7.0 * g * std::sin(th1)},
      {"slipping a [m/s2] (tan th > 7/2 mu)", 60, 0.3, g * (std::sin(th2) - 0.3 * std::cos(th2))}};
  for (const Regime& rg : regimes)
    for (double f : {0.4, 0.2, 0.1}) {
      const double t0 = now_s();
      double slip;
      const double a = incline(rg.theta, rg.mu, f, slip);
      res.rows.push_back(
          {"c", rg.name, frac_label(f), a, rg.exact, rel(a, rg.exact), now_s() - t0});
      ok = ok && rel(a, rg.exact) < 0.01;
      if (rg.theta == 20) ok = ok && std::fabs(slip) < 0.02;
    }
  res.passed = ok;
  res.verdict =
      "acceleration within 1% in both regimes at every dt; rolling case slips by < 2% (v + w r)";
  return res;
}

// Dense frictionless periodic packing of n grains at pressure p.
void periodic_packing(Simulation& sim, long n, double size_ratio, double p, std::uint64_t seed) {
  CloudSpec spec;
  spec.count = n;
  spec.size_ratio = size_ratio;
  spec.aspect = 1.0;
  spec.seed = seed;
  make_periodic_packing(sim, spec, p);
}

VerifyResult case_d() {
  VerifyResult res;
  Simulation base;
  periodic_packing(base, 300, 2.0, 1e5, 3);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd(0.0, 1.0);
  const double vscale = 2e-3; // m/s: small against the overlap velocity scale, contacts persist
  for (std::size_t i = 0; i < base.grains.size(); ++i) {
    base.grains.vx[i] = vscale * nd(rng);
    base.grains.vy[i] = vscale * nd(rng);
    base.grains.w[i] = vscale / base.grains.r[i] * nd(rng);
  }
  base.local_damping = 0.0;
  base.timestep.update_interval = 0;
  const double dt_cr = base.dt_critical, T = 400 * dt_cr;
  std::vector<double> errs, fracs = {0.4, 0.2, 0.1, 0.05};
  for (double f : fracs) {
    Simulation sim = base;
    sim.timestep.fraction = f;
    sim.dt = f * dt_cr;
    sim.dt_move = 0;
    sim.reset_energy();
    const double t0 = now_s();
    double worst = 0;
    const double e0 = sim.energy.initial;
    while (sim.time - base.time < T) {
      sim.advance(true);
      worst = std::max(worst, std::fabs(sim.energy.kinetic + sim.energy.elastic - e0));
    }
    errs.push_back(worst / e0);
    res.rows.push_back(
        {"d", "max |E - E0| / E0 [-]", frac_label(f), worst / e0, 0.0, worst / e0, now_s() - t0});
  }
  double order_min = 10;
  for (std::size_t k = 1; k < errs.size(); ++k) {
    const double order = std::log2(errs[k - 1] / errs[k]);
    order_min = std::min(order_min, order);
    res.rows.push_back(
        {"d", "convergence order [-]", frac_label(fracs[k]), order, 2.0, rel(order, 2.0), 0.0});
  }
  res.passed = order_min > 1.8 && errs.back() < 1e-3;
  res.verdict =
      "energy error falls as dt^p with p > 1.8 between successive dt, and < 1e-3 at the finest";
  return res;
}

VerifyResult case_e() {
  VerifyResult res;
  bool ok = true;
  for (double f : {0.5, 0.25, 0.125}) {
    const double t0 = now_s();
    Simulation sim;
    CloudSpec spec;
    spec.count = 300;
    make_dense_box(sim, spec, 1e5);
    sim.law.friction = 0.5;
    for (auto& w : sim.walls)
      w.friction = 0.2;
    sim.local_damping = 0.05;
    sim.timestep.fraction = f;
    sim.update_timestep();
    sim.reset_energy();
    start_axial_compression(sim, 1.0);
    const long steps = static_cast<long>(0.03 / sim.dt);
    for (long s = 0; s < steps; ++s)
      sim.advance(s == steps - 1);
    const double r = std::fabs(sim.energy.residual()) / sim.energy.dissipated();
    res.rows.push_back(
        {"e", "|residual| / dissipated [-]", frac_label(f), r, 0.0, r, now_s() - t0});
    ok = ok && r < 0.01 && sim.energy.plastic > 0 && sim.energy.damping > 0;
  }
  res.passed = ok;
  res.verdict = "|Ek + Ee + Dp + Dd - W - E0| < 1% of Dp + Dd at every dt (friction 0.5, walls "
                "0.2, damping 0.05)";
  return res;
}

// Exact stress of a frictionless hexagonal lattice deformed affinely by F = h h0^-1.
Eigen::Matrix2d hex_stress(double r, double a, double E, double thickness,
                           const Eigen::Matrix2d& F) {
  Eigen::Matrix2d s = Eigen::Matrix2d::Zero();
  const double kn = E * r; // (2.7) with r1 = r2 = r
  for (int k = 0; k < 3; ++k) {
    const double ang = k * M_PI / 3.0;
    const Eigen::Vector2d l = F * Eigen::Vector2d(a * std::cos(ang), a * std::sin(ang));
    const double d = l.norm();
    s += kn * (2 * r - d) * (l / d) * l.transpose();
  }
  const double cell = std::fabs(F.determinant()) * a * a * std::sqrt(3.0) / 2.0;
  return s / (cell * thickness);
}

VerifyResult case_f() {
  VerifyResult res;
  bool ok = true;
  const double r = 4e-3, a = 2 * r * (1 - 1e-3);
  Eigen::Matrix2d L;
  L << -0.2, 0.15, 0.05, 0.1; // 1/s: compression, shear and extension together
  for (double f : {0.4, 0.2, 0.1}) {
    const double t0 = now_s();
    Simulation sim;
    sim.thickness = 0.04;
    make_hex_lattice(sim, 12, 12, r, a, 24000, MassModel::kSphere);
    sim.law.friction = 0.0;
    sim.local_damping = 0.0;
    sim.timestep.fraction = f;
    sim.initialize();
    const Eigen::Matrix2d h0 = sim.cell.h;
    sim.cell.L = L;
    while (sim.time < 5e-3)
      sim.advance(); // strain ~ 1e-3
    sim.cell.L.setZero();
    sim.advance(true); // forces of the final configuration
    const Eigen::Matrix2d F = sim.cell.h * h0.inverse();
    const Eigen::Matrix2d exact = hex_stress(r, a, sim.law.normal.young, sim.thickness, F);
    const Eigen::Matrix2d got = sim.stress();
    const double err = (got - exact).norm() / exact.norm();
    res.rows.push_back({"f", "||sigma - sigma_affine|| / ||sigma_affine||", frac_label(f),
                        got.trace() / 2, exact.trace() / 2, err, now_s() - t0});
    ok = ok && err < 1e-6;
  }
  // Small-strain elasticity of the lattice: lambda = mu = sqrt(3)/4 kn / t (per unit thickness).
  res.passed = ok;
  res.verdict =
      "Love-Weber stress equals the affine lattice stress to 1e-6 (columns: mean stress, Pa)";
  return res;
}

VerifyResult case_g() {
  VerifyResult res;
  Simulation base;
  periodic_packing(base, 100, 2.0, 1e5, 5);
  base.law.friction = 0.7; // sticking contacts: the tangential springs take part in w_max
  base.local_damping = 0.0;
  base.timestep.update_interval = 0;
  base.timestep.allow_unstable = true;
  const double exact =
      exact_critical_timestep(base.grains, base.pairs, base.walls, base.law, base.cell);
  bool ok = true;
  for (double ratio : {0.9, 1.1, 1.5, 3.0}) {
    Simulation sim = base;
    sim.dt = ratio * exact;
    const double t0 = now_s();
    long detected = -1;
    std::string message;
    try {
      for (long s = 0; s < 20000; ++s)
        sim.advance();
    } catch (const NumericalError& e) {
      detected = sim.step - base.step;
      message = e.what();
    }
    res.rows.push_back({"g", "steps to blow-up detection (-1: none in 20000)",
                        "dt=" + std::to_string(ratio).substr(0, 4) + " x exact limit",
                        static_cast<double>(detected), ratio < 1 ? -1.0 : 0.0, 0.0, now_s() - t0});
    ok = ok && (ratio < 1 ? detected < 0 : detected > 0);
  }
  res.rows.push_back({"g", "Gershgorin dt_cr / exact limit [-]", "100 grains",
                      base.dt_critical / exact, 1.0, rel(base.dt_critical / exact, 1.0), 0.0});
  ok = ok && base.dt_critical <= exact;
  res.passed = ok;
  res.verdict = "no detection below the exact limit 2/w_max, detection (NumericalError) above it; "
                "dt_cr <= limit";
  return res;
}

// Servo compression of a loose cloud to p; returns p reached / p (or NaN on blow-up).
double servo_to_pressure(double stiffness_factor, double size_ratio, double& dt, double& seconds) {
  const double t0 = now_s();
  Simulation sim;
  CloudSpec spec;
  spec.count = 200;
  spec.size_ratio = size_ratio;
  const Box box = make_cloud(sim, spec);
  add_box_walls(sim, box, 0.0);
  sim.law.normal.young *= stiffness_factor;
  sim.law.friction = 0.5;
  sim.local_damping = 0.3;
  sim.initialize();
  // Wall speed scales with the wave speed sqrt(E/rho) so the inertial regime is the same.
  for (auto& w : sim.walls)
    w.max_speed = 0.2 * std::sqrt(stiffness_factor);
  const double p = 1e5; // same target: 1000x stiffer contacts overlap 1000x less
  double reached = NAN;
  try {
    compress_isotropic(sim, p, 0.005, 1e-4, 2000000);
    double s = 0;
    for (const auto& w : sim.walls)
      s += w.stress;
    reached = s / 4 / p;
  } catch (const NumericalError&) {
  }
  dt = sim.dt;
  seconds = now_s() - t0;
  return reached;
}

VerifyResult case_h() {
  VerifyResult res;
  bool ok = true;
  double dt1 = 0;
  for (double k : {1.0, 10.0, 1000.0}) {
    double dt, sec;
    const double reached = servo_to_pressure(k, 2.0, dt, sec);
    if (k == 1.0) dt1 = dt;
    char lab[64];
    std::snprintf(lab, sizeof lab, "kn x %g", k);
    res.rows.push_back({"h", "p reached / target [-]", lab, reached, 1.0, rel(reached, 1.0), sec});
    // The final packings differ (contacts 1000x stiffer overlap 1000x less), so dt follows
    // sqrt(k) only up to the change of the contact network.
    const double ratio = dt1 / dt;
    res.rows.push_back({"h", "dt(kn) / dt(kn x k), own packing [-]", lab, ratio, std::sqrt(k),
                        rel(ratio, std::sqrt(k)), 0.0});
    ok = ok && std::isfinite(reached) && rel(reached, 1.0) < 0.01 && rel(ratio, std::sqrt(k)) < 0.2;
  }
  { // Same contact network, stiffness x 1000: the critical step must scale exactly.
    Simulation sim;
    CloudSpec spec;
    spec.count = 200;
    add_box_walls(sim, make_cloud(sim, spec), 0.0);
    sim.local_damping = 0.3;
    sim.initialize();
    compress_isotropic(sim, 1e5, 0.01, 1e-2, 200000);
    const double soft = critical_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
    sim.law.normal.young *= 1000;
    const double stiff = critical_timestep(sim.grains, sim.pairs, sim.walls, sim.law, sim.cell);
    res.rows.push_back({"h", "dt(kn) / dt(kn x 1000), same packing [-]", "kn x 1000", soft / stiff,
                        std::sqrt(1000.0), rel(soft / stiff, std::sqrt(1000.0)), 0.0});
    ok = ok && rel(soft / stiff, std::sqrt(1000.0)) < 1e-9;
  }
  for (double ratio : {2.0, 5.0, 10.0}) {
    double dt, sec;
    const double reached = servo_to_pressure(1.0, ratio, dt, sec);
    char lab[64];
    std::snprintf(lab, sizeof lab, "Dmax/Dmin = %g", ratio);
    res.rows.push_back({"h", "p reached / target [-]", lab, reached, 1.0, rel(reached, 1.0), sec});
    ok = ok && std::isfinite(reached) && rel(reached, 1.0) < 0.01;
  }
  res.passed = ok;
  res.verdict =
      "servo compression reaches p within 1% without blow-up for kn x 1..1000 and Dmax/Dmin 2..10; "
      "dt_cr scales as 1/sqrt(kn) exactly on one packing, within 20% across packings";
  return res;
}

} // namespace

std::vector<std::pair<std::string, std::string>> verification_cases() {
  return {
      {"a", "undamped head-on collision: duration pi sqrt(m*/kn), restitution 1"},
      {"b", "oblique collision with sliding: Jt <= mu Jn, spin from Jt"},
      {"c", "sphere on an incline: rolling a = 5/7 g sin th, slipping a = g (sin th - mu cos th)"},
      {"d", "undamped frictionless dense packing: energy error second order in dt"},
      {"e", "energy balance with friction and damping in a compression test"},
      {"f", "frictionless hexagonal lattice in the deforming periodic cell: affine stress"},
      {"g", "time step above the stable limit: blow-up detected"},
      {"h", "stiff contacts (kn x 1000) and wide size ratio (Dmax/Dmin = 10) stay stable"},
      {"i", "continuum: manufactured solution, L2 and energy error rates of Q1 and Q2"},
      {"j", "rolling resistance: a sphere holds below tan th = mu_r, rolls above; oscillation "
            "period"}};
}

VerifyResult run_verification(const std::string& id) {
  static const std::map<std::string, std::function<VerifyResult()>> cases = {
      {"a", case_a},      {"b", case_b}, {"c", case_c},
      {"d", case_d},      {"e", case_e}, {"f", case_f},
      {"g", case_g},      {"h", case_h}, {"i", case_manufactured_solution},
      {"j", case_rolling}};
  const auto it = cases.find(id);
  if (it == cases.end()) throw InputError("unknown verification case '" + id + "'");
  return it->second();
}

} // namespace mesogran::app
