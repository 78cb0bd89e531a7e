// In-situ meso-analysis of a scene (thesis chapters 3-5): every K steps the grain loops and
// their measures (analysis/meso.hpp), the increment to a state Delta later (meso-strain,
// second-order meso-works, residues), burst detection and tracking, and for every finished
// burst its inner/outer statistics. Writes DIR/meso.csv (one row per analysed snapshot),
// DIR/bursts.csv (one row per burst), DIR/bursts_w2.csv, DIR/bursts_sliding_index.csv and
// DIR/bursts_summary.json. Runs only when the scene's "Meso analysis/Enabled" is true.
#pragma once

#include <deque>
#include <memory>
#include <string>

#include "analysis/bursts.hpp"
#include "analysis/evolution.hpp"
#include "analysis/meso.hpp"
#include "apps/parameters.hpp"
#include "dem/io/output.hpp"

namespace mesogran::app {

// The "Meso analysis" section; loading names the loading parameter and its unit.
void declare_meso(dealii::ParameterHandler& ph, const char* loading, const char* increment,
                  const char* enabled);

class MesoRecorder {
public:
  // Reads and validates the section; opens DIR/meso.csv (appended on resume).
  MesoRecorder(const SceneParameters& prm, const std::string& dir, bool append);
  bool enabled() const { return enabled_; }
  // After each step of the loading phase; loading_per_step converts the loading increment
  // of the section into steps (>= 1).
  void after_step(dem::Simulation& sim, double loading, double loading_per_step);
  // Ends the running bursts, writes the burst files and (plots) the meso plots.
  void finish(bool plots);
  long snapshots() const { return rows_; }
  long bursts() const { return static_cast<long>(done_.size()); }

private:
  struct Record; // what a burst's statistics need of one analysed snapshot
  void capture(dem::Simulation& sim, double loading, double loading_per_step);
  void complete(const dem::Simulation& sim);
  void burst_statistics(const analysis::Burst& b);

  bool enabled_ = false;
  std::string dir_;
  long interval_ = 0, fixed_steps_ = 0;
  double increment_ = 0, k_ = 5, ref_from_ = 0, ref_to_ = 0, gap_ = 0, margin_ = 0;
  bool window_ref_ = false;
  int min_grains_ = 3;
  std::size_t history_ = 0;
  std::unique_ptr<io::TimeSeries> csv_;
  std::unique_ptr<analysis::MesoState> pending_;
  long pending_due_ = 0;
  double ek_window_sum_ = 0;
  long ek_window_n_ = 0, rows_ = 0;
  analysis::BurstTracker tracker_{1};
  std::deque<std::shared_ptr<Record>> history_records_;
  std::vector<std::string> burst_rows_, w2_rows_, pdf_rows_;
  std::vector<analysis::Burst> done_;
  std::vector<double> lead_grain_, lead_weber_, por_in_, por_out_, surv_in_, surv_out_;
  double mean_diameter_ = 0;
  std::vector<double> rec_extra_ = std::vector<double>(5, 0.0); // of the pending snapshot
};

} // namespace mesogran::app
