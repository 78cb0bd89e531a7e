#include "apps/verify/rolling_cases.hpp"

#include "apps/verify/case_tools.hpp"

#include <cmath>

namespace mesogran::app {

using namespace mesogran::dem;

namespace {

constexpr double kR = kSphereRadius, kG = kGravity, kMu = 0.9, kMuR = 0.2;

// Low angular frequency of the sphere on a flat floor: x and phi coupled by the tangential
// spring kt (slip u = x + a phi) and the rolling spring kr on phi: det(K - w^2 M) = 0 with
// K = [kt, kt a; kt a, kt a^2 + kr], M = diag(m, J).
double low_frequency(double m, double J, double kt, double kr, double a) {
  const double B = m * (kt * a * a + kr) + J * kt;
  return std::sqrt((B - std::sqrt(B * B - 4 * m * J * kt * kr)) / (2 * m * J));
}

} // namespace

VerifyResult case_rolling() {
  VerifyResult res;
  bool ok = true;
  const double theta_c = std::atan(kMuR); // R_r = r at a wall, lever arm r - delta/2 ~ r
  for (double f : {0.4, 0.2, 0.1}) {
    // Below the threshold: the sphere stays put (only the springs' elastic creep, ~1e-9 m).
    double t0 = now_s(), max_x = 0;
    Simulation still = sphere_on_floor(0.8 * theta_c, kMu, f, kMuR);
    fitted_acceleration(still, max_x);
    res.rows.push_back({"j", "|x| max at 0.8 th_c, rolling resistance holds [m]", frac_label(f),
                        max_x, 0.0, max_x / kR, now_s() - t0});
    ok = ok && max_x < 1e-6;
    // Above: rolling at a = 5/7 g (sin th - mu_r cos th) (moment capped at mu_r r N).
    t0 = now_s();
    const double th = 1.25 * theta_c;
    Simulation rolls = sphere_on_floor(th, kMu, f, kMuR);
    const double a = fitted_acceleration(rolls, max_x);
    const double exact = 5.0 / 7.0 * kG * (std::sin(th) - kMuR * std::cos(th));
    res.rows.push_back({"j", "rolling a at 1.25 th_c [m/s2]", frac_label(f), a, exact,
                        rel(a, exact), now_s() - t0});
    ok = ok && rel(a, exact) < 0.01;
  }
  // Small rolling oscillation on a flat floor, started along the low mode.
  double err_prev = 1e300;
  for (double f : {0.4, 0.2, 0.1}) {
    const double t0 = now_s();
    Simulation sim = sphere_on_floor(0.0, kMu, f, kMuR);
    const double m = sim.grains.m[0], J = sim.grains.J[0];
    const double kn = sim.law.normal.wall_stiffness(kR), delta = kR - sim.grains.y[0];
    const double kt = sim.law.tangential.stiffness(kn), kr = sim.law.rolling.stiffness(kn, kR);
    const double a = kR - 0.5 * delta;
    const double w = low_frequency(m, J, kt, kr, a);
    // Amplitude a fifth of the elastic limit mu_r r F_n / kr: the spring never yields.
    const double phi_max = 0.2 * kMuR * kR * kn * delta / kr;
    sim.grains.w[0] = phi_max * w;
    sim.grains.vx[0] = -kt * a * sim.grains.w[0] / (kt - w * w * m);
    sim.dt_move = 0;
    sim.reset_energy();
    const double period = 2 * M_PI / w;
    double last = sim.grains.w[0], first_cross = -1, last_cross = -1;
    int crossings = 0;
    while (sim.time < 6.2 * period) {
      const double t = sim.time;
      sim.advance();
      const double now = sim.grains.w[0];
      if (last > 0 && now <= 0) { // downward zero of the spin, interpolated
        const double tc = t + sim.dt * last / (last - now);
        if (first_cross < 0) first_cross = tc;
        last_cross = tc;
        ++crossings;
      }
      last = now;
    }
    const double measured = crossings > 1 ? (last_cross - first_cross) / (crossings - 1) : 0.0;
    const double err = rel(measured, period);
    res.rows.push_back({"j", "rolling oscillation period [s]", frac_label(f), measured, period, err,
                        now_s() - t0});
    ok = ok && crossings >= 5 && err < 0.01 && err <= err_prev * 1.05 + 1e-6;
    err_prev = err;
  }
  res.passed = ok;
  res.verdict = "at rest (|x| < 1e-6 m) below tan th = mu_r; rolling a within 1% above; "
                "oscillation period within 1% of the exact 2-DOF value, not growing as dt falls";
  return res;
}

} // namespace mesogran::app
