// The DEM scenes' sections (sections.hpp) declared together, the Output section, and the
// construction of a sample from them.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include "apps/parameters.hpp"
#include "apps/scenes/sections.hpp"
#include "dem/io/output.hpp"
#include "dem/packing.hpp"

namespace mesogran::app {

// Least solid fraction of a grain file's bounding box (a dense 2D packing fills ~0.85).
inline constexpr double kMinFill = 0.1;

// Declares the Sample, Contact and Time sections of a DEM scene (wall_friction: the scene's
// default grain-wall friction angle, deg).
void declare_dem_sections(dealii::ParameterHandler& ph, const SampleSection::Defaults& sample,
                          const char* wall_friction = "0");
void declare_output(dealii::ParameterHandler& ph);

// Grains from the Sample section (random cloud or grain file); box walls around the sample.
// With expected_porosity > 0 the cloud starts shrunk for radius growth
// (dem::make_growth_cloud). Throws InputError naming the grain file and line.
dem::Box build_sample(const SampleSection& sample, dem::Simulation& sim,
                      double expected_porosity = 0);

// The columns every DEM scene's timeseries.csv has: step, time, the energy ledger,
// unbalanced force (2.30), contacts and coordination.
void put_state_columns(io::Row& r, const dem::Simulation& sim);

// Reads "x,y,r" rows (m; header line optional, '#' comments) into g; errors name file and line.
void read_grain_file(const std::string& path, double density, dem::MassModel model,
                     double thickness, dem::Grains& g, std::vector<int>& line_of_grain);

} // namespace mesogran::app
