#include "coupling/rev_library.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <sstream>

#include "base/error.hpp"
#include "dem/io/checkpoint.hpp"
#include "dem/packing.hpp"

namespace mesogran::coupling {

RevSampleSpec guo_zhao_spec() {
  return RevSampleSpec{};
}

RevSampleSpec thesis_spec() {
  RevSampleSpec s;
  s.mean_radius = 4e-3;
  s.size_ratio = 2.0;
  s.density = 24000;
  s.mass_model = dem::MassModel::kSphere;
  s.thickness = 0.04;
  s.young = 356e6;
  s.stiffness_ratio = 0.42;
  s.friction = std::tan(35.0 * M_PI / 180.0);
  s.damping = 0.05;
  return s;
}

dem::Simulation prepare_rev_sample(const RevSampleSpec& spec) {
  MESOGRAN_REQUIRE(spec.grains >= 20, "an REV needs at least 20 grains");
  MESOGRAN_REQUIRE(spec.pressure > 0, "REV confining pressure must be positive");
  dem::Simulation sim;
  dem::CloudSpec cloud;
  cloud.count = spec.grains;
  cloud.mean_radius = spec.mean_radius;
  cloud.size_ratio = spec.size_ratio;
  cloud.aspect = 1.0;
  cloud.density = spec.density;
  cloud.mass_model = spec.mass_model;
  cloud.thickness = spec.thickness;
  cloud.seed = spec.seed;
  const dem::Box box = dem::make_cloud(sim, cloud);
  sim.cell.periodic_x = sim.cell.periodic_y = true;
  sim.cell.h << box.x1 - box.x0, 0.0, 0.0, box.y1 - box.y0;
  sim.law.normal.young = spec.young;
  sim.law.tangential.stiffness_ratio = spec.stiffness_ratio;
  sim.law.friction = spec.preparation_friction;
  sim.timestep.fraction = spec.timestep_fraction;
  sim.local_damping = 0.5; // strong damping while compressing: only the end state matters
  sim.initialize();
  // Strain-rate feedback on each stress component (sxx, syy, sxy) towards target (Pa, DEM
  // convention: compression +), relative to scale, slowing down near it: a servo on the mean
  // stress alone leaves the anisotropy and the shear of the random packing (up to 4 % and
  // 5 kPa), which then differ from seed to seed and machine to machine.
  const auto servo = [&](const Eigen::Matrix2d& target, double scale) {
    bool done = false;
    for (long s = 0; s < 2000000 && !done; ++s) {
      const bool check = s % 20 == 0;
      sim.advance(check);
      if (!check) continue;
      // (As sigma / scale - target / scale: for an isotropic target sigma / p - I, the
      // arithmetic of the samples prepared before K0 existed, so they are found again.)
      const Eigen::Matrix2d gap = sim.stress() / scale - target / scale;
      const Eigen::Matrix2d sym = 0.5 * (gap + gap.transpose()); // no spin of the cell
      // > 0 expands (normal) or shears against the shear stress.
      sim.cell.L =
          sym.unaryExpr([](double g) { return std::clamp(g, -1.0, 1.0) * (g < 0 ? 2.0 : 0.5); });
      const double worst = sym.cwiseAbs().maxCoeff();
      done = s > 2000 && worst < spec.pressure_tolerance &&
             sim.unbalanced_force() < spec.unbalanced_tolerance;
    }
    if (!done)
      throw NumericalError("REV preparation did not reach (" + std::to_string(target(0, 0)) +
                           ", " + std::to_string(target(1, 1)) +
                           ") Pa on every stress component within tolerance in 2e6 steps");
  };
  const double K = spec.lateral_ratio;
  MESOGRAN_REQUIRE(K > 0 && K <= 1, "the REV's lateral stress ratio must lie in (0, 1]");
  servo(K * spec.pressure * Eigen::Matrix2d::Identity(), K * spec.pressure);
  if (K != 1) {
    // A K0 state needs friction to hold its deviator: the run's friction on, the cell
    // compressed vertically at the lateral stress held.
    sim.law.friction = spec.friction;
    Eigen::Matrix2d target;
    target << K * spec.pressure, 0, 0, spec.pressure;
    servo(target, spec.pressure);
  }
  sim.cell.L.setZero();
  sim.law.friction = spec.friction;
  sim.law.rolling.coefficient = spec.rolling_coefficient;
  sim.law.rolling.stiffness_ratio = spec.rolling_stiffness_ratio;
  sim.local_damping = spec.damping;
  for (std::size_t i = 0; i < sim.grains.size(); ++i)
    sim.grains.vx[i] = sim.grains.vy[i] = sim.grains.w[i] = 0.0;
  sim.update_timestep();
  sim.advance(true); // current forces and stress at rest
  sim.reset_energy();
  sim.time = 0;
  sim.step = 0;
  return sim;
}

std::string describe(const RevSampleSpec& s) {
  std::ostringstream os;
  os.precision(10);
  os << "grains=" << s.grains << " mean_radius=" << s.mean_radius << " size_ratio=" << s.size_ratio
     << " density=" << s.density
     << " mass=" << (s.mass_model == dem::MassModel::kDisc ? "disc" : "sphere")
     << " thickness=" << s.thickness << " young=" << s.young << " kt/kn=" << s.stiffness_ratio
     << " prep_friction=" << s.preparation_friction << " friction=" << s.friction
     << " pressure=" << s.pressure << " p_tol=" << s.pressure_tolerance
     << " ufb=" << s.unbalanced_tolerance << " damping=" << s.damping
     << " dt_fraction=" << s.timestep_fraction << " seed=" << s.seed << " v=2";
  // Named only when on, so the libraries of samples without them keep their names.
  if (s.lateral_ratio != 1) os << " k0=" << s.lateral_ratio;
  if (s.rolling_coefficient > 0)
    os << " rolling=" << s.rolling_coefficient << " rolling_ratio=" << s.rolling_stiffness_ratio;
  return os.str();
}

std::string default_library_dir() {
  if (const char* env = std::getenv("MESOGRAN_REV_LIBRARY")) return env;
  const char* home = std::getenv("HOME");
  return std::string(home ? home : ".") + "/.cache/mesogran/rev";
}

std::string library_path(const RevSampleSpec& spec, const std::string& dir) {
  char name[40];
  std::snprintf(name, sizeof name, "rev_%016zx.h5", std::hash<std::string>{}(describe(spec)));
  return (std::filesystem::path(dir) / name).string();
}

std::vector<RevSampleSpec> library_specs(const RevSampleSpec& spec, int count) {
  MESOGRAN_REQUIRE(count >= 1, "an REV library needs at least one sample");
  std::vector<RevSampleSpec> out(static_cast<std::size_t>(count), spec);
  for (int k = 0; k < count; ++k)
    out[static_cast<std::size_t>(k)].seed = spec.seed + static_cast<std::uint64_t>(k);
  return out;
}

std::size_t draw_sample(const std::string& cell_id, unsigned q, std::size_t count) {
  MESOGRAN_REQUIRE(count >= 1, "an REV library needs at least one sample");
  std::uint64_t h = 14695981039346656037ull; // FNV-1a, 64 bits, then a finaliser
  const auto mix = [&h](unsigned char c) {
    h ^= c;
    h *= 1099511628211ull;
  };
  for (char c : cell_id)
    mix(static_cast<unsigned char>(c));
  mix('/');
  for (int b = 0; b < 4; ++b)
    mix(static_cast<unsigned char>((q >> (8 * b)) & 0xffu));
  // FNV-1a alone mixes short keys that differ in one byte poorly (a sample of 8 got half its
  // share of 512 points): MurmurHash3's 64-bit finaliser spreads every input bit.
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  return static_cast<std::size_t>(h % count);
}

dem::Simulation load_or_prepare(const RevSampleSpec& spec, const std::string& dir, bool* prepared) {
  const std::string path = library_path(spec, dir);
  dem::Simulation sim;
  io::SceneState scene;
  if (std::filesystem::exists(path)) {
    io::load_checkpoint(path, sim, scene);
    if (prepared) *prepared = false;
    return sim;
  }
  sim = prepare_rev_sample(spec);
  std::filesystem::create_directories(dir);
  io::save_checkpoint(sim, scene, path); // atomic: a concurrent reader never sees half a file
  if (prepared) *prepared = true;
  return sim;
}

} // namespace mesogran::coupling
