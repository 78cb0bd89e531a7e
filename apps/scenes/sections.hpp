// Typed parameter sections shared by the DEM scenes and the REV of the multiscale scene
// (step-44 style): each struct declares its entries and parses them side by side, once, at
// the top of a run, and is handed down. One name, one unit and one default per quantity:
// the REV section declares the same grain and contact entries as Sample and Contact.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <cstdint>
#include <string>

#include "apps/parameters.hpp"
#include "dem/grains.hpp"
#include "dem/simulation.hpp"

namespace mesogran::app {

// Fewest grains a DEM scene makes a packing of (a few grains in four walls are no sample).
inline constexpr std::size_t kMinGrains = 20;

// The grains of a random cloud: count, sizes, material, seed (Sample section; REV section).
struct GrainSection {
  struct Defaults {
    const char* count = "400";
    const char* mean_radius = "4e-3";
    const char* size_ratio = "2";
    const char* density = "24000";
    const char* mass_model = "sphere";
    const char* thickness = "0.04";
  };
  long count = 0;
  double mean_radius = 0; // m
  double size_ratio = 1;  // Dmax / Dmin, radii uniform in between
  double density = 0;     // kg/m^3
  dem::MassModel mass_model = dem::MassModel::kSphere;
  double thickness = 0; // out-of-plane, m
  std::uint64_t seed = 1;

  // Declares the entries in the handler's current subsection.
  static void declare(dealii::ParameterHandler& ph, const Defaults& d);
  // Reads and checks the entries of section; cloud: a random cloud is made from them, so
  // Number of grains (>= 20), Mean radius and Size ratio are read and checked too.
  static GrainSection parse(const SceneParameters& prm, const std::string& section,
                            bool cloud = true);
};

// The contact law of Chapter 2: stiffnesses, friction, dashpot, rolling resistance; its
// defaults and which entries it has.
struct ContactDefaults {
  const char* young = "356e6";
  const char* stiffness_ratio = "0.42";
  const char* friction_angle = "35";
  const char* wall_friction_angle = "0"; // nullptr: no walls (the periodic REV)
  bool dashpot = true;                   // false: no Normal damping ratio entry
};
struct ContactSection {
  using Defaults = ContactDefaults;
  double young = 0;               // E of Eq. 2.7 after the Stiffness reading, Pa
  double stiffness_ratio = 0;     // kt/kn (Eq. 2.10)
  double friction_angle = 0;      // grain-grain, deg (Eq. 2.16)
  double wall_friction_angle = 0; // deg
  double normal_damping_ratio = 0;
  double rolling_coefficient = 0;     // mu_r
  double rolling_stiffness_ratio = 1; // beta_r

  static void declare(dealii::ParameterHandler& ph, const Defaults& d);
  static ContactSection parse(const SceneParameters& prm, const std::string& section,
                              const Defaults& d = {});
  // mu = tan(phi).
  double friction() const;
  double wall_friction() const;
  // Sets the DEM contact law and the friction of the walls present.
  void apply(dem::Simulation& sim) const;
};

// The time integration: step fraction, damping, neighbour skin.
struct TimeSection {
  double fraction = 0.5;
  bool allow_unstable = false;
  long update_interval = 100;
  double local_damping = 0.05; // Eq. 2.29
  double skin = 0.2;           // fraction of the smallest radius

  static void declare(dealii::ParameterHandler& ph);
  static TimeSection parse(const SceneParameters& prm);
  // Sets the time-step control, the damping and the skin (needs the grains).
  void apply(dem::Simulation& sim) const;
};

// How a burst is told (Meso analysis of the DEM scenes and of the REV): the threshold k, the
// smallest cluster and the neighbour gap.
struct BurstSection {
  struct Defaults {
    const char* threshold = "5";
    const char* min_grains = "3";
  };
  double threshold = 5; // k x the reference grain kinetic energy
  int min_grains = 3;
  double gap = 0.1; // fraction of r_i + r_j

  // Declares the entries in the handler's current subsection.
  static void declare(dealii::ParameterHandler& ph, const Defaults& d);
  static BurstSection parse(const SceneParameters& prm, const std::string& section);
};

// The Sample section: the grains, the cloud's box or a grain file.
struct SampleSection {
  struct Defaults : GrainSection::Defaults {
    const char* aspect = "1.5";
  };
  GrainSection grains;
  double aspect = 1.5; // height / width of the initial cloud
  std::string grain_file;
  double overlap_tolerance = 0.05; // fraction of the smaller radius

  static void declare(dealii::ParameterHandler& ph, const Defaults& d);
  static SampleSection parse(const SceneParameters& prm);
};

// The sections every DEM scene reads, parsed once at its top.
struct DemSections {
  SampleSection sample;
  ContactSection contact;
  TimeSection time;
  static DemSections parse(const SceneParameters& prm);
};

} // namespace mesogran::app
