#include "apps/bench.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "analysis/loops.hpp"
#include "analysis/meso.hpp"
#include "base/error.hpp"
#include "dem/contacts.hpp"
#include "dem/io/checkpoint.hpp"
#include "dem/packing.hpp"

namespace mesogran::app {

namespace {

// Resident set size now, from /proc/self/statm (bytes).
double current_rss() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}

template <class T> double bytes(const std::vector<T>& v) {
  return static_cast<double>(v.capacity() * sizeof(T));
}

// Bytes held by the engine's arrays: grains, pair list with contact state, wall lists.
double state_bytes(const dem::Simulation& sim) {
  const auto& g = sim.grains;
  double b = 0;
  for (const auto* v : {&g.x, &g.y, &g.vx, &g.vy, &g.w, &g.theta, &g.r, &g.m, &g.J, &g.inv_m,
                        &g.inv_J, &g.fx, &g.fy, &g.tq, &sim.pairs.ut, &sim.pairs.slip,
                        &sim.pairs.harmonic, &sim.pairs.x_ref, &sim.pairs.y_ref})
    b += bytes(*v);
  b += bytes(g.blocked) + bytes(g.id) + bytes(sim.pairs.start) + bytes(sim.pairs.i) +
       bytes(sim.pairs.j) + bytes(sim.pairs.kx) + bytes(sim.pairs.ky);
  for (const auto& w : sim.walls)
    b += bytes(w.candidates) + bytes(w.ut) + bytes(w.slip);
  return b;
}

// The same packing, contact law, walls, time step and step count for LAMMPS 2D (peer speed
// check). LAMMPS's Hooke law has one k_n for all pairs: the mean of ours. No Cundall damping
// there: the damping and rotational inertia differ, the cost per step does not.
void write_lammps(const dem::Simulation& sim, long steps, const std::string& dir) {
  std::filesystem::create_directories(dir);
  const auto& g = sim.grains;
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY}, rsum = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    lo[0] = std::min(lo[0], g.x[i] - g.r[i]);
    hi[0] = std::max(hi[0], g.x[i] + g.r[i]);
    lo[1] = std::min(lo[1], g.y[i] - g.r[i]);
    hi[1] = std::max(hi[1], g.y[i] + g.r[i]);
    rsum += g.r[i];
  }
  for (const auto& w : sim.walls)
    (w.side > 0 ? lo : hi)[w.axis] = w.position;
  const double pad = 0.05 * (hi[0] - lo[0]);
  const auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f || std::fwrite(text.data(), 1, text.size(), f) != text.size() || std::fclose(f) != 0)
      throw IoError("cannot write the LAMMPS file", path);
  };
  std::ostringstream d;
  d.precision(17);
  d << "mesogran bench packing, " << g.size() << " grains\n\n"
    << g.size() << " atoms\n1 atom types\n\n"
    << lo[0] - pad << " " << hi[0] + pad << " xlo xhi\n"
    << lo[1] - pad << " " << hi[1] + pad << " ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < g.size(); ++i) // id type diameter density x y z; read_data
    d << i + 1 << " 1 " << 2 * g.r[i] << " " // gives mass 4/3 pi r^3 density: ours
      << g.m[i] / (4.0 / 3.0 * M_PI * g.r[i] * g.r[i] * g.r[i]) << " " << g.x[i] << " " << g.y[i]
      << " 0\n";
  d << "\nVelocities\n\n";
  for (std::size_t i = 0; i < g.size(); ++i)
    d << i + 1 << " " << g.vx[i] << " " << g.vy[i] << " 0 0 0 " << g.w[i] << "\n";
  write("packing.data", d.str());
  const double kn = sim.law.normal.young * rsum / static_cast<double>(g.size()); // (2.7), mean r
  double mass = 0;
  for (double m : g.m)
    mass += m;
  std::ostringstream in;
  in.precision(12);
  in << "# LAMMPS gran/hooke/history in 2D on the mesogran bench packing: " << steps
     << " steps\nunits si\ndimension 2\nboundary f f p\natom_style sphere\n"
     << "comm_modify vel yes\nread_data packing.data\n"
     << "variable mass equal mass(all)\nprint \"total mass ${mass} kg (mesogran " << mass << ")\"\n"
     << "neighbor " << sim.pairs.skin << " bin\nneigh_modify delay 0 every 1 check yes\n"
     << "pair_style gran/hooke/history " << kn << " " << sim.law.tangential.stiffness_ratio * kn
     << " 0 NULL " << sim.law.friction << " 1\npair_coeff * *\n"
     << "fix walls all wall/gran hooke/history " << kn << " "
     << sim.law.tangential.stiffness_ratio * kn << " 0 NULL 0 1 xplane " << lo[0] << " " << hi[0]
     << "\nfix wally all wall/gran hooke/history " << kn << " "
     << sim.law.tangential.stiffness_ratio * kn << " 0 NULL 0 1 yplane " << lo[1] << " " << hi[1]
     << "\nfix move all nve/sphere disc\nfix plane all enforce2d\n"
     << "timestep " << sim.dt << "\nthermo " << std::max(1L, steps / 4) << "\nrun 100\nrun "
     << steps << "\n";
  write("in.bench", in.str());
}

// The bench's packing in sim: loaded from --sample, or prepared (S2 grains, dense, servo walls
// at 100 kPa) and saved there; prep and prep_s: its preparation steps and seconds. Returns
// whether it was loaded.
bool bench_sample(const BenchOptions& opt, dem::Simulation& sim, long& prep, double& prep_s) {
  using Clock = std::chrono::steady_clock;
  dem::CloudSpec spec; // S2: R 4e-3 m, Dmax/Dmin 2, rho 24000, t 0.04 m, H/L 1.5
  spec.count = opt.grains;
  spec.seed = opt.seed;
  spec.gap = 0.01;
  const bool cached = !opt.sample.empty() && std::filesystem::exists(opt.sample);
  if (cached) {
    io::SceneState scene;
    io::load_checkpoint(opt.sample, sim, scene);
    if (scene["grains"] != static_cast<double>(opt.grains) ||
        scene["seed"] != static_cast<double>(opt.seed))
      throw InputError("the sample holds " + std::to_string(static_cast<long>(scene["grains"])) +
                           " grains (seed " + std::to_string(static_cast<long>(scene["seed"])) +
                           "), not the requested ones",
                       opt.sample, 0, "--sample");
    prep = static_cast<long>(scene["preparation_steps"]);
  } else {
    const dem::Box box = dem::make_cloud(sim, spec);
    dem::add_box_walls(sim, box, 0.0);
    sim.law.friction = 0.0; // frictionless preparation gives the dense state (§4.1.1)
    sim.local_damping = 0.5;
    sim.initialize();
    const auto t_prep = Clock::now();
    prep = dem::grow_radii(sim, spec.density, spec.mass_model, 1e5, 0.02, 1e-3, 400000);
    for (auto& w : sim.walls) { // confined by servo walls during the timed steps
      w.control = dem::WallControl::kStress;
      w.target_stress = 1e5;
    }
    prep_s = std::chrono::duration<double>(Clock::now() - t_prep).count();
    if (!opt.sample.empty())
      io::save_checkpoint(sim,
                          {{"grains", static_cast<double>(opt.grains)},
                           {"seed", static_cast<double>(opt.seed)},
                           {"preparation_steps", static_cast<double>(prep)}},
                          opt.sample);
  }
  return cached;
}

// Times of the analyses of one snapshot, ms (best of 5 tries).
struct AnalysisTimes {
  double contacts_ms = 0, loops_ms = 0, state_ms = 0, increment_ms = 0;
  long n_loops = 0;
  std::vector<double> snapshot_ms; // whole snapshots (contacts, increment, state), each try
};
AnalysisTimes time_analyses(const dem::Simulation& sim) {
  using Clock = std::chrono::steady_clock;
  AnalysisTimes t;
  t.contacts_ms = t.loops_ms = t.state_ms = t.increment_ms = INFINITY;
  // A snapshot of the in-situ analysis: contacts, loops and their measures (meso_state),
  // and the increment from the previous snapshot (10 steps earlier here).
  for (int k = 0; k < 5; ++k) {
    const analysis::MesoState a = analysis::meso_state(sim, dem::active_contacts(sim), 0.0);
    dem::Simulation b = sim;
    for (int s = 0; s < 10; ++s)
      b.advance();
    const auto t1 = Clock::now();
    const dem::ContactList cb = dem::active_contacts(b);
    const auto t2 = Clock::now();
    const analysis::MesoIncrement inc = analysis::meso_increment(a, b, cb);
    const auto t3 = Clock::now();
    const analysis::MesoState sb = analysis::meso_state(b, cb, 0.0);
    const auto t4 = Clock::now();
    t.increment_ms =
        std::min(t.increment_ms, std::chrono::duration<double, std::milli>(t3 - t2).count());
    t.state_ms = std::min(t.state_ms, std::chrono::duration<double, std::milli>(t4 - t3).count());
    t.snapshot_ms.push_back(std::chrono::duration<double, std::milli>(t4 - t1).count());
    (void)inc;
    (void)sb;
  }
  for (int k = 0; k < 5; ++k) {
    const auto a = Clock::now();
    const dem::ContactList c = dem::active_contacts(sim);
    const auto b = Clock::now();
    const analysis::LoopSet L = analysis::find_loops(sim, c);
    const auto e = Clock::now();
    t.contacts_ms =
        std::min(t.contacts_ms, std::chrono::duration<double, std::milli>(b - a).count());
    t.loops_ms = std::min(t.loops_ms, std::chrono::duration<double, std::milli>(e - b).count());
    t.n_loops = static_cast<long>(L.loops.size());
  }
  return t;
}

} // namespace

std::string run_bench(const BenchOptions& opt) {
  using Clock = std::chrono::steady_clock;
  const double rss0 = current_rss();
  namespace fs = std::filesystem;
  if (!opt.lammps.empty() && fs::exists(opt.lammps) && !fs::is_empty(opt.lammps))
    throw InputError("the folder is not empty (nothing is overwritten)", opt.lammps, 0, "--lammps");
  dem::Simulation sim;
  long prep = 0;
  double prep_s = 0;
  const bool cached = bench_sample(opt, sim, prep, prep_s);
  double rmin = sim.grains.r[0];
  for (double r : sim.grains.r)
    rmin = std::min(rmin, r);
  if (std::fabs(sim.neighbor.skin - opt.skin * rmin) > 1e-12 * rmin) {
    sim.neighbor.skin = opt.skin * rmin;
    dem::build_neighbors(sim.grains, sim.walls, sim.cell, sim.pairs, sim.neighbor);
  }
  sim.law.friction = std::tan(35.0 * M_PI / 180.0);
  sim.local_damping = 0.05;
  sim.profile = true;
  sim.timers = {};
  // Each timed run starts from the same state. With N > 1 threads, runs of one and of N
  // threads alternate (a shared machine drifts; alternation exposes both to the same drift)
  // and the best of each is kept: the efficiency compares like with like in one process.
  const dem::Simulation start = sim;
  const long builds0 = sim.pairs.builds;
  const auto timed = [&](int threads, dem::Simulation& out) {
    out = start;
    out.threads = threads;
    const auto t0 = Clock::now();
    for (long s = 0; s < opt.steps; ++s)
      out.advance();
    return std::chrono::duration<double>(Clock::now() - t0).count();
  };
  double run_s = INFINITY, one_s = INFINITY;
  const int rounds = opt.threads > 1 ? std::max(1, opt.rounds) : 1;
  dem::Simulation probe;
  for (int r = 0; r < rounds; ++r) {
    if (opt.threads > 1) one_s = std::min(one_s, timed(1, probe));
    dem::Simulation run;
    const double s = timed(opt.threads, run);
    if (s < run_s) {
      run_s = s;
      sim = std::move(run); // the reported profile is the best N-thread run's
    }
  }
  const double rss_engine = current_rss(); // before the analyses, whose heap stays mapped
  // Analyses of the final state, as a scene would run them every K steps (best of 5).
  const AnalysisTimes at = opt.analysis ? time_analyses(sim) : AnalysisTimes{};
  if (!opt.lammps.empty()) write_lammps(start, opt.steps, opt.lammps);
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double peak = static_cast<double>(ru.ru_maxrss) * 1024.0;
  const double n = static_cast<double>(sim.grains.size());
  std::ostringstream js;
  js.precision(6);
  js << "{\n  \"grains\": " << sim.grains.size() << ",\n  \"steps\": " << opt.steps
     << ",\n  \"threads\": " << opt.threads << ",\n  \"seconds\": " << run_s
     << ",\n  \"particle_steps_per_second\": " << n * static_cast<double>(opt.steps) / run_s;
  if (opt.threads > 1)
    js << ",\n  \"rounds\": " << rounds << ",\n  \"one_thread_seconds\": " << one_s
       << ",\n  \"one_thread_particle_steps_per_second\": "
       << n * static_cast<double>(opt.steps) / one_s
       << ",\n  \"speedup_over_one_thread\": " << one_s / run_s
       << ",\n  \"parallel_efficiency\": " << one_s / run_s / opt.threads;
  js << ",\n  \"contacts_per_grain\": "
     << static_cast<double>(sim.forces.contacts + sim.forces.wall_contacts) / n
     << ",\n  \"pair_list_entries_per_grain\": " << static_cast<double>(sim.pairs.size()) / n
     << ",\n  \"skin_over_rmin\": " << opt.skin
     << ",\n  \"neighbor_rebuilds\": " << sim.pairs.builds - builds0
     << ",\n  \"peak_rss_bytes\": " << static_cast<long long>(peak)
     << ",\n  \"rss_before_sample_bytes\": " << static_cast<long long>(rss0)
     << ",\n  \"rss_growth_bytes_per_grain\": " << (rss_engine - rss0) / n
     << ",\n  \"engine_state_bytes_per_grain\": " << state_bytes(sim) / n
     << ",\n  \"porosity\": " << sim.porosity() << ",\n  \"mean_wall_stress_pa\": "
     << 0.25 *
            (sim.walls[0].stress + sim.walls[1].stress + sim.walls[2].stress + sim.walls[3].stress)
     << ",\n  \"dt_s\": " << sim.dt << ",\n  \"preparation_steps\": " << prep
     << ",\n  \"preparation_seconds\": " << prep_s
     << ",\n  \"sample_loaded\": " << (cached ? "true" : "false")
     << ",\n  \"profile_seconds\": {\"neighbors\": " << sim.timers.neighbors
     << ", \"forces\": " << sim.timers.forces << ", \"integration\": " << sim.timers.integration
     << ", \"other\": " << sim.timers.other << "}";
  if (opt.analysis) {
    js << ",\n  \"contact_list_ms\": " << at.contacts_ms
       << ",\n  \"loops_ms_per_snapshot\": " << at.loops_ms << ",\n  \"loops\": " << at.n_loops
       << ",\n  \"meso_state_ms\": " << at.state_ms
       << ",\n  \"meso_increment_ms\": " << at.increment_ms
       << ",\n  \"analysis_ms_per_snapshot\": " << at.contacts_ms + at.state_ms + at.increment_ms;
    // The sum of bests hides the variation between tries: the median whole snapshot too.
    std::vector<double> snapshot_ms = at.snapshot_ms;
    std::sort(snapshot_ms.begin(), snapshot_ms.end());
    js << ",\n  \"analysis_ms_per_snapshot_median\": " << snapshot_ms[snapshot_ms.size() / 2];
  }
  js << "\n}\n";
  return js.str();
}

} // namespace mesogran::app
