// Parameter sections shared by the DEM scenes (Sample, Contact, Time, Output) and the
// construction of a Simulation from them.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include "apps/parameters.hpp"
#include "dem/packing.hpp"

namespace mesogran::app {

// Fewest grains a DEM scene makes a packing of (a few grains in four walls are no sample).
inline constexpr std::size_t kMinGrains = 20;
// Least solid fraction of a grain file's bounding box (a dense 2D packing fills ~0.85).
inline constexpr double kMinFill = 0.1;

// Defaults of the Sample section, per scene (the small default of each scene).
struct SampleDefaults {
  const char* count = "400";
  const char* mean_radius = "4e-3";
  const char* size_ratio = "2";
  const char* aspect = "1.5";
  const char* density = "24000";
  const char* thickness = "0.04";
};
void declare_sample(dealii::ParameterHandler& ph, const SampleDefaults& d = {});
// wall_friction: the scene's default grain-wall friction angle (deg).
void declare_contact(dealii::ParameterHandler& ph, const char* wall_friction = "0");
void declare_time(dealii::ParameterHandler& ph);
void declare_output(dealii::ParameterHandler& ph);

// Grains from Sample (random cloud or grain file), contact law and time settings; box walls
// around the sample. With expected_porosity > 0 the cloud starts shrunk for radius growth
// (dem::make_growth_cloud). Validates every value; throws InputError naming file, line and key.
dem::Box build_sample(const SceneParameters& prm, dem::Simulation& sim,
                      double expected_porosity = 0);
// The Sample/Mass model entry.
dem::MassModel mass_model(const SceneParameters& prm);
void apply_contact(const SceneParameters& prm, dem::Simulation& sim);
void apply_time(const SceneParameters& prm, dem::Simulation& sim);

// Reads "x,y,r" rows (m; header line optional, '#' comments) into g; errors name file and line.
void read_grain_file(const std::string& path, double density, dem::MassModel model,
                     double thickness, dem::Grains& g, std::vector<int>& line_of_grain);

} // namespace mesogran::app
