// The tilt's outputs at chosen slope angles: depth profiles of speed and inertial number
// (thesis Fig. 5.4) and maps of the contacts' sliding index (Fig. 5.22). One file per angle,
// rewritten whole, so a resumed run that passes an angle again leaves the same file.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "analysis/slope.hpp"
#include "apps/parameters.hpp"
#include "dem/io/checkpoint.hpp"

namespace mesogran::app {

// Declares Tilt/Profile angles, Profile layers and Sliding index maps at (in the open section).
void declare_tilt_outputs(dealii::ParameterHandler& ph);

class TiltOutputs {
public:
  // Reads the angles; the next one due is kept in the scene state (checkpointed).
  TiltOutputs(const SceneParameters& prm, io::SceneState& scene);
  // True when angle_deg has reached an angle not yet written.
  bool due(double angle_deg) const;
  // Writes the profiles and maps whose angle angle_deg has reached. Layer: the free surface
  // and the x range; rho, g, d: grain density, gravity and mean diameter for (5.1), (2.5).
  void write(const std::string& dir, const dem::Simulation& sim, double angle_deg,
             const analysis::FreeSurface& s, double x0, double x1, double rho, double g, double d);
  // Plots (when asked) and the summary of every file written: "depth_profiles" and
  // "sliding_index_maps".
  nlohmann::json finish(const std::string& dir, bool plots) const;

private:
  std::size_t next(const char* key, const std::vector<double>& at, double a) const;
  std::vector<double> profile_at_, map_at_;
  int layers_ = 10;
  io::SceneState& scene_;
};

} // namespace mesogran::app
