#include "apps/bench.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "dem/packing.hpp"

namespace mesogran::app {

std::string run_bench(const BenchOptions& opt) {
  using Clock = std::chrono::steady_clock;
  dem::Simulation sim;
  dem::CloudSpec spec; // S2: R 4e-3 m, Dmax/Dmin 2, rho 24000, t 0.04 m, H/L 1.5
  spec.count = opt.grains;
  spec.seed = opt.seed;
  spec.gap = 0.01;
  const dem::Box box = dem::make_cloud(sim, spec);
  dem::add_box_walls(sim, box, 0.0);
  sim.law.friction = 0.0; // frictionless preparation gives the dense state (§4.1.1)
  sim.local_damping = 0.5;
  sim.initialize();
  for (auto& w : sim.walls) w.max_speed = 1.0;
  const auto t_prep = Clock::now();
  const long prep = dem::compress_isotropic(sim, 1e5, 0.02, 1e-2, 400000);
  const double prep_s = std::chrono::duration<double>(Clock::now() - t_prep).count();
  sim.law.friction = std::tan(35.0 * M_PI / 180.0);
  sim.local_damping = 0.05;
  sim.profile = true;
  sim.timers = {};
  const long builds0 = sim.pairs.builds;
  const auto t0 = Clock::now();
  for (long s = 0; s < opt.steps; ++s) sim.advance();
  const double run_s = std::chrono::duration<double>(Clock::now() - t0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double peak = static_cast<double>(ru.ru_maxrss) * 1024.0;
  const double n = static_cast<double>(sim.grains.size());
  std::ostringstream js;
  js.precision(6);
  js << "{\n  \"grains\": " << sim.grains.size() << ",\n  \"steps\": " << opt.steps
     << ",\n  \"threads\": 1"
     << ",\n  \"seconds\": " << run_s
     << ",\n  \"particle_steps_per_second\": " << n * static_cast<double>(opt.steps) / run_s
     << ",\n  \"contacts_per_grain\": " << static_cast<double>(sim.forces.contacts + sim.forces.wall_contacts) / n
     << ",\n  \"pair_list_entries_per_grain\": " << static_cast<double>(sim.pairs.size()) / n
     << ",\n  \"neighbor_rebuilds\": " << sim.pairs.builds - builds0
     << ",\n  \"peak_rss_bytes\": " << static_cast<long long>(peak)
     << ",\n  \"peak_rss_bytes_per_grain\": " << peak / n
     << ",\n  \"porosity\": " << sim.porosity()
     << ",\n  \"mean_wall_stress_pa\": " << 0.25 * (sim.walls[0].stress + sim.walls[1].stress + sim.walls[2].stress + sim.walls[3].stress)
     << ",\n  \"dt_s\": " << sim.dt
     << ",\n  \"preparation_steps\": " << prep << ",\n  \"preparation_seconds\": " << prep_s
     << ",\n  \"profile_seconds\": {\"neighbors\": " << sim.timers.neighbors << ", \"forces\": " << sim.timers.forces
     << ", \"integration\": " << sim.timers.integration << ", \"other\": " << sim.timers.other << "}\n}\n";
  return js.str();
}

} // namespace mesogran::app
