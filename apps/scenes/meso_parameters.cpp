#include "apps/scenes/meso_run.hpp"

#include <deal.II/base/utilities.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "analysis/lifespan.hpp"
#include "apps/scenes/sections.hpp"

// The recorder's parameters: declared with their units and defaults, read and validated
// before anything is written.
namespace mesogran::app {

using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare_meso(dealii::ParameterHandler& ph, const MesoDefaults& d) {
  const std::string loading = d.loading;
  ph.enter_subsection("Meso analysis");
  ph.declare_entry("Enabled", d.enabled, Bool(),
                   "Grain loops, meso quantities and bursts during the loading phase [-]");
  ph.declare_entry("Interval", "auto", dealii::Patterns::Anything(),
                   "Steps between analysed snapshots (bursts are followed at this rate); auto: "
                   "Snapshots per rearrangement snapshots per d/sqrt(p/rho) [-]");
  ph.declare_entry("Snapshots per rearrangement", "4", Double(1),
                   "With Interval = auto: snapshots per rearrangement time d/sqrt(p/rho) "
                   "(§2.1.3); a coarser explicit Interval gets a warning [-]");
  ph.declare_entry("Increment", d.increment, Double(0),
                   "Increment of the second-order meso-work (thesis §4.3: 1e-6 axial strain), "
                   "converted to steps; it must fit the Interval (refused otherwise); " +
                       loading);
  ph.declare_entry("Increment steps", "0", Integer(0),
                   "Increment in steps instead (0: use Increment) [-]");
  BurstSection::declare(ph, {d.threshold, "3"}); // threshold, min grains, gap: shared with the REV
  ph.declare_entry("Burst reference", d.reference, Selection("current|window"),
                   "current: mean grain kinetic energy of the snapshot (§5.4.2); window: its "
                   "mean over the snapshots with loading in [Reference from, Reference to], the "
                   "critical state (Table 4.3), known at the end: the final catalogue is made "
                   "then from DIR/meso_frames.bin, the in-situ one on the mean so far [-]");
  ph.declare_entry("Reference from", d.reference_from, Double(), "Start of the window, " + loading);
  ph.declare_entry("Reference to", "1e300", Double(), "End of the window, " + loading);
  ph.declare_entry("Burst min fraction", "0.01", Double(0, 1),
                   "A burst reaches at least this fraction of the grains [-]");
  ph.declare_entry("Burst min duration", "1", Double(0),
                   "A burst lasts at least this many rearrangement times d/sqrt(p/rho) [-]");
  ph.declare_entry("Frame floor", "0.4", Double(0, 1),
                   "With Burst reference = window: grains kept in DIR/meso_frames.bin for the "
                   "final catalogue, above this fraction of the provisional threshold; frames "
                   "whose floor lies above the final threshold are counted and warned of [-]");
  ph.declare_entry("Precursor window", "2", Double(0),
                   "The precursor: the inner weighted W2 (4.4) vanishes within this many "
                   "rearrangement times before the onset [-]");
  ph.declare_entry("Null draws", "8", Integer(0),
                   "Per burst, random (snapshot, place) draws of a box of its inner domain's size "
                   "for the same statistic: the null model of the precursor [-]");
  ph.declare_entry("Detailed bursts", "3", Integer(0),
                   "Largest bursts on the reference window (the critical state) whose time "
                   "series are plotted (thesis Figs. 4.17-4.23, 4.26, 4.29, 4.30) [-]");
  ph.declare_entry("Burst reach", "1", Double(0),
                   "A cluster with no grain in common with a running burst continues it when "
                   "their boxes, grown by this many mean diameters, overlap (0: grains only) [-]");
  ph.declare_entry("Burst margin", "2", Double(0),
                   "Inner domain of a burst: the box of its grains grown by this many mean "
                   "diameters [-]");
  ph.declare_entry("History", "200", Integer(2),
                   "Analysed snapshots kept in memory for the statistics of each burst [-]");
  ph.declare_entry("Field interval", "50", Integer(0),
                   "Analysed snapshots between files of loop polygons and per-loop fields for "
                   "ParaView (DIR/meso_loops.xdmf); 0: none [-]");
  ph.declare_entry("Map from", d.reference_from, Double(),
                   "Start of the interval of the mean deviatoric meso-strain (4.1) and mean "
                   "kinetic meso-energy (4.2) maps, " +
                       loading);
  ph.declare_entry("Map to", "1e300", Double(),
                   "End of that interval (past the end of the run: the end), " + loading);
  ph.declare_entry("W2 maps at", d.w2_maps, dealii::Patterns::List(Double()),
                   "Loadings of the per-loop W2 maps (the first snapshot at or after each), " +
                       loading);
  ph.declare_entry("Lifespan at", d.lifespans, dealii::Patterns::List(Double()),
                   "Reference loadings of the lifespan and life-expectancy tables (thesis "
                   "Fig. 5.9), " +
                       loading);
  ph.declare_entry("In line", "false", Bool(),
                   "Analyse each snapshot on the main thread, the DEM waiting for it; false: on a "
                   "worker thread while the DEM goes on with one thread fewer (same outputs) [-]");
  ph.declare_entry("Save states", "0", Integer(0),
                   "Save the full states (a and a + increment) of every K-th analysed snapshot in "
                   "DIR/meso_states for `mesogran analyze DIR` (0: none; about 0.2 MB per 1,000 "
                   "grains per state) [-]");
  ph.declare_entry("Time lapses", "3", Integer(0),
                   "Bursts of largest peak energy drawn as time lapses (thesis Figs. 4.9, 4.15), "
                   "grains coloured by kinetic energy [-]");
  ph.declare_entry("Lifespan bins", "40", Integer(2),
                   "Bins of the lifespan tables over the loading range of the run [-]");
  ph.leave_subsection();
}

MesoRecorder::MesoRecorder(const SceneParameters& prm) {
  enabled_ = prm.get_bool("Meso analysis/Enabled");
  if (!enabled_) return;
  const std::string interval = prm.get("Meso analysis/Interval");
  if (interval != "auto") {
    char* end = nullptr;
    const long v = std::strtol(interval.c_str(), &end, 10);
    if (end == interval.c_str() || *end != '\0' || v < 2)
      throw prm.invalid("Meso analysis/Interval", "must be auto or an integer >= 2");
    interval_ = v;
  }
  snapshots_per_tr_ = prm.get_double("Meso analysis/Snapshots per rearrangement");
  density_ = prm.positive("Sample/Density");
  increment_ = prm.get_double("Meso analysis/Increment");
  fixed_steps_ = prm.get_integer("Meso analysis/Increment steps");
  if (fixed_steps_ == 0 && increment_ <= 0)
    throw prm.invalid("Meso analysis/Increment", "must be > 0 when Increment steps is 0");
  if (interval_ > 0 && fixed_steps_ >= interval_)
    throw prm.invalid("Meso analysis/Increment steps", "must be below the Interval");
  const BurstSection burst = BurstSection::parse(prm, "Meso analysis");
  rule_.k = burst.threshold;
  rule_.window = prm.get("Meso analysis/Burst reference") == "window";
  rule_.from = prm.get_double("Meso analysis/Reference from");
  rule_.to = prm.get_double("Meso analysis/Reference to");
  if (rule_.to <= rule_.from)
    throw prm.invalid("Meso analysis/Reference to", "must be above Reference from");
  rule_.cluster_min = burst.min_grains;
  rule_.min_fraction = prm.get_double("Meso analysis/Burst min fraction");
  rule_.min_duration = prm.get_double("Meso analysis/Burst min duration");
  rule_.gap = burst.gap;
  rule_.reach = prm.get_double("Meso analysis/Burst reach");
  detector_ = analysis::BurstDetector(rule_, 0.0);
  frame_floor_ = prm.get_double("Meso analysis/Frame floor");
  window_ = prm.get_double("Meso analysis/Precursor window");
  null_draws_ = static_cast<int>(prm.get_integer("Meso analysis/Null draws"));
  details_ = static_cast<std::size_t>(prm.get_integer("Meso analysis/Detailed bursts"));
  margin_ = prm.get_double("Meso analysis/Burst margin");
  history_ = static_cast<std::size_t>(prm.get_integer("Meso analysis/History"));
  field_interval_ = prm.get_integer("Meso analysis/Field interval");
  map_from_ = prm.get_double("Meso analysis/Map from");
  map_to_ = prm.get_double("Meso analysis/Map to");
  if (map_to_ <= map_from_) throw prm.invalid("Meso analysis/Map to", "must be above Map from");
  w2_maps_ = prm.get_sorted_doubles("Meso analysis/W2 maps at");
  life_ = std::make_unique<analysis::LoopLifeTracker>(
      prm.get_sorted_doubles("Meso analysis/Lifespan at"));
  life_bins_ = static_cast<int>(prm.get_integer("Meso analysis/Lifespan bins"));
  plots_ = prm.get_bool("Output/Plots");
  tilt_figures_ = prm.get("Scene") == "tilt";
  lapses_ = static_cast<std::size_t>(prm.get_integer("Meso analysis/Time lapses"));
  save_states_ = prm.get_integer("Meso analysis/Save states");
  in_line_ = prm.get_bool("Meso analysis/In line");
}

long MesoRecorder::increment_steps(double loading_per_step) const {
  if (fixed_steps_ > 0) return fixed_steps_;
  return std::max(1L, std::lround(increment_ / std::max(std::fabs(loading_per_step), 1e-300)));
}

void MesoRecorder::check_increment(const SceneParameters& prm, double loading_per_step) const {
  if (!enabled_ || interval_ == 0) return;
  const long steps = increment_steps(loading_per_step);
  if (steps >= interval_)
    throw prm.invalid("Meso analysis/Increment",
                      "is " + std::to_string(steps) +
                          " steps at this time step and loading "
                          "rate, which does not fit the Interval of " +
                          std::to_string(interval_) +
                          " steps: raise the Interval above it (or set it to auto)");
}

} // namespace mesogran::app
