// Prepared REV samples: a fully periodic packing made once per parameter set, kept in a
// library folder as a DEM checkpoint and copied to every Gauss point. Presets give the
// configuration of Guo & Zhao's FEMxDEM example (prepareRVE.py) and the thesis's S2 grains.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dem/grains.hpp"
#include "dem/simulation.hpp"

namespace mesogran::coupling {

struct RevSampleSpec {
  long grains = 400;
  double mean_radius = 5e-3;     // m
  double size_ratio = 7.0 / 3.0; // Dmax / Dmin (radii uniform in [rmin, rmax])
  double density = 2650;         // kg/m^3
  dem::MassModel mass_model = dem::MassModel::kDisc;
  double thickness = 0.1;             // out-of-plane thickness for stresses and disc mass, m
  double young = 6e8;                 // E of (2.7), Pa
  double stiffness_ratio = 0.8;       // kt / kn (2.10)
  double preparation_friction = 0.0;  // mu while compressing (0: densest)
  double friction = 0.5463024898;     // mu = tan(0.5 rad) after preparation
  double pressure = 1e5;              // confining stress of the prepared cell (sigma_yy), Pa
  double lateral_ratio = 1.0;         // sigma_xx / sigma_yy of the prepared cell (K0; 1: isotropic)
  double pressure_tolerance = 2e-3;   // |p - pressure| / pressure at the end
  double unbalanced_tolerance = 1e-3; // unbalanced force (2.30) at the end
  double damping = 0.1;               // Cundall local damping (2.29) of the REV runs
  double rolling_coefficient = 0.0;   // mu_r of the rolling resistance (0: none), after preparation
  double rolling_stiffness_ratio = 1.0; // beta_r in k_r = beta_r k_n R_r^2
  double timestep_fraction = 0.5;       // dt / dt_critical
  std::uint64_t seed = 1;
};

// Guo & Zhao's example REV: 400 discs, r = 5 mm +-40 %, E = 6e8, kt/kn = 0.8, 0.5 rad, 100 kPa.
RevSampleSpec guo_zhao_spec();
// The thesis grains (S2 set: E = 356 MPa, kt/kn = 0.42, 35 deg, 24,000 kg/m^3 spheres), 400 grains.
RevSampleSpec thesis_spec();

// Compresses a random cloud in a fully periodic cell to spec.pressure (frictionless unless
// preparation_friction > 0), then sets the friction and damping of the runs and brings the
// grains to rest. With lateral_ratio K != 1 the frictionless compression goes to K pressure,
// and then, with the run's friction, sigma_yy to pressure at sigma_xx = K pressure (a K0
// state). Throws NumericalError if the tolerances are not met in 2e6 steps.
dem::Simulation prepare_rev_sample(const RevSampleSpec& spec);

// Text naming every parameter of spec; the library file is found by its hash.
std::string describe(const RevSampleSpec& spec);
// The prepared sample of spec from folder dir (created if missing); prepares and stores it if
// absent. prepared tells which happened.
dem::Simulation load_or_prepare(const RevSampleSpec& spec, const std::string& dir,
                                bool* prepared = nullptr);
// The library folder when none is given: $MESOGRAN_REV_LIBRARY, else ~/.cache/mesogran/rev.
std::string default_library_dir();
// File name load_or_prepare uses for spec in dir.
std::string library_path(const RevSampleSpec& spec, const std::string& dir);

// The specs of a library of count samples: spec with seeds spec.seed, ..., spec.seed + count - 1.
std::vector<RevSampleSpec> library_specs(const RevSampleSpec& spec, int count);
// The sample, in [0, count), that Gauss point q of the cell named cell_id draws: FNV-1a of both
// and MurmurHash3's finaliser, so the draw is the same on any partition, rank count, resume,
// machine or compiler.
std::size_t draw_sample(const std::string& cell_id, unsigned q, std::size_t count);

} // namespace mesogran::coupling
