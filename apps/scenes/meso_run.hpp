// In-situ meso-analysis of a scene (thesis chapters 3-5): every K steps the grain loops and
// their measures (analysis/meso.hpp), the increment to a state Delta later (meso-strain,
// second-order meso-works, residues), burst detection and tracking, and for every finished
// burst its inner/outer statistics. Writes DIR/meso.csv (one row per analysed snapshot),
// DIR/bursts.csv (one row per burst), DIR/bursts_w2.csv, DIR/bursts_sliding_index.csv and
// DIR/bursts_summary.json; loop polygons with their fields (DIR/meso_loops.xdmf), the maps of
// mean deviatoric meso-strain (4.1) and mean kinetic meso-energy (4.2) over an interval
// (DIR/meso_map.xdmf), per-loop W2 maps and lifespan tables (DIR/meso_lifespans.csv), with
// their PNG plots. Runs only when the scene's "Meso analysis/Enabled" is true.
#pragma once

#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <deque>
#include <exception>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include "analysis/burst_catalogue.hpp"
#include "analysis/burst_statistics.hpp"
#include "analysis/bursts.hpp"
#include "analysis/domain_stats.hpp"
#include "analysis/evolution.hpp"
#include "analysis/lifespan.hpp"
#include "analysis/meso.hpp"
#include "apps/parameters.hpp"
#include "dem/io/hdf5_file.hpp"
#include "dem/io/output.hpp"
#include "dem/io/polygons.hpp"

namespace mesogran::app {

// Scene-specific defaults of the "Meso analysis" section.
struct MesoDefaults {
  const char* loading;        // the loading parameter and its unit, for the documentation
  const char* increment;      // Increment, in that unit
  const char* enabled;        // Enabled
  const char* reference_from; // start of the stationary window (bursts, maps)
  const char* w2_maps;        // loadings of the per-loop W2 maps
  const char* lifespans;      // reference loadings of the lifespan tables
  const char* threshold;      // Burst threshold (thesis: 5 biaxial, 1 tilt)
  const char* reference;      // Burst reference: window (biaxial) or current (tilt)
};
// Declares the "Meso analysis" section.
void declare_meso(dealii::ParameterHandler& ph, const MesoDefaults& d);

// What a snapshot gives its meso.csv row, kept until its increment completes.
struct SnapshotExtras {
  double grain_kinetic_mean = 0; // J
  double burst_threshold = 0;    // k x the reference grain kinetic energy, J
  double burst_grains = 0;       // grains above it
  double bursts_running = 0;
  double increment_steps = 0;
  double rearrangement_time = 0; // s
  // In the checkpoint as the six values in this order (the layout of the former array).
  template <class Ar> void serialize(Ar& a) {
    std::uint64_t n = 6;
    a(n);
    if (n != 6) throw std::runtime_error("meso state: snapshot extras of another layout");
    a(grain_kinetic_mean, burst_threshold, burst_grains, bursts_running, increment_steps,
      rearrangement_time);
  }
};

class MesoRecorder {
public:
  // Reads and validates the section; writes nothing.
  explicit MesoRecorder(const SceneParameters& prm);
  // Waits for a snapshot still being analysed (its error, if any, is lost: the run failed).
  ~MesoRecorder();
  MesoRecorder(const MesoRecorder&) = delete;
  MesoRecorder& operator=(const MesoRecorder&) = delete;
  // Refuses (InputError naming the key) an increment that does not fit the snapshot interval;
  // loading_per_step: the loading increment of one step at the scene's time step.
  void check_increment(const SceneParameters& prm, double loading_per_step) const;
  // Opens DIR/meso.csv, DIR/meso_frames.bin and the loop fields; with checkpoint (a resume),
  // first restores the recorder's state from that file and cuts those files back to it.
  void open(const std::string& dir, bool append, const std::string& checkpoint = "");
  // Writes the recorder's whole state (trackers, histories, the pending increment) under
  // /meso of a checkpoint, so that a resumed run writes every output as if uninterrupted.
  void save_state(io::H5File& f);
  bool enabled() const { return enabled_; }
  // After each step of the loading phase; loading_per_step converts the loading increment
  // of the section into steps (>= 1). From the second snapshot on, a snapshot's analysis runs
  // on a worker thread once its increment is complete, while sim goes on with one OpenMP
  // thread fewer (the same trajectory: the engine's sums do not depend on the count); the
  // next snapshot waits for it. Outputs are the same as with the analysis in line.
  void after_step(dem::Simulation& sim, double loading, double loading_per_step);
  // Before a checkpoint: waits for the worker, gives sim its threads back and analyses a
  // captured state, so that save_state holds what an in-line analysis would.
  void settle();
  // Offline (mesogran analyze): one saved pair, state a at loading and state b an increment
  // later, analysed exactly as the run did in situ.
  void analyze_pair(dem::Simulation& a, double loading, double loading_per_step,
                    const dem::Simulation& b);
  // Ends the running bursts; the final burst catalogue on the reference known now (two-pass,
  // from DIR/meso_frames.bin); writes the burst files, events.csv (Table 4.4), the maps (4.1,
  // 4.2) of the interval up to sim, the lifespan tables and (Output/Plots) the meso plots.
  void finish(const dem::Simulation& sim);
  long snapshots() const { return rows_; }
  long bursts() const { return final_bursts_; }
  // The summary's numbers of the meso-analysis (bursts, events, precursor against the null
  // model, residues), after finish().
  const nlohmann::json& summary() const { return summary_; }

private:
  using Record = analysis::SnapshotRecord;
  // What the final catalogue keeps of an in-situ (provisional) burst: where and when, and its
  // statistics, formatted.
  struct Provisional {
    long id = 0;
    double onset_time = 0, end_time = 0, peak_energy = 0;
    Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
    std::string stats; // the statistics columns of bursts.csv
    double lead_grain = NAN, lead_weber = NAN, residue_weber = NAN, residue_bagi = NAN;
    bool hit_grain = false, hit_weber = false;
    long null_draws = 0, null_hits_grain = 0, null_hits_weber = 0;
    double porosity_in = NAN, porosity_out = NAN, survival_in = NAN, survival_out = NAN;
    double residue_weber_net = NAN, residue_bagi_net = NAN; // |mean| reading of Fig. 4.30
    template <class Ar> void serialize(Ar& a) {
      a(id, onset_time, end_time, peak_energy, lo, hi, stats, lead_grain, lead_weber);
      a(residue_weber, residue_bagi, hit_grain, hit_weber, null_draws, null_hits_grain);
      a(null_hits_weber, porosity_in, porosity_out, survival_in, survival_out);
      a(residue_weber_net, residue_bagi_net);
    }
  };
  void restore_state(const std::string& checkpoint);
  void join(); // waits for the worker, restores the throttled threads, rethrows its error
  template <class Ar> void visit_state(Ar& ar);
  void capture(dem::Simulation& sim, double loading, double loading_per_step);
  void complete(const dem::Simulation& sim);
  void provisional_burst(const analysis::Burst& b);
  void final_catalogue();
  void draw_detailed_bursts(const std::vector<long>& detail) const;
  std::vector<analysis::Burst>
  redetect(const std::function<double(const analysis::HotFrame&)>& threshold, long& frames) const;
  void write_loop_fields(const analysis::MesoState& a, const analysis::MesoIncrement& inc);
  void map_snapshot(const dem::Simulation& sim, const std::vector<double>& ek, double loading);
  void write_maps(const dem::Simulation& sim, double loading);
  void write_lifespans();
  void time_lapse(const analysis::Burst& b, const analysis::Domain& in, std::size_t before,
                  std::size_t after);
  void draw_time_lapses() const;
  long increment_steps(double loading_per_step) const;

  bool enabled_ = false;
  std::string dir_;
  long interval_ = 0, fixed_steps_ = 0; // interval_ 0: auto, set at the first snapshot
  double snapshots_per_tr_ = 4, density_ = 0;
  double increment_ = 0, margin_ = 0;
  analysis::BurstRule rule_;
  double frame_floor_ = 0.4, window_ = 2;
  int null_draws_ = 8;
  std::size_t details_ = 3;
  std::size_t history_ = 0;
  std::unique_ptr<io::TimeSeries> csv_;
  std::unique_ptr<io::RecordLog> frames_;
  std::unique_ptr<analysis::MesoState> pending_;
  std::unique_ptr<dem::Simulation> pending_sim_; // its state a, for checkpoints
  long pending_due_ = 0;
  double ek_window_sum_ = 0;
  long ek_window_n_ = 0, rows_ = 0;
  analysis::BurstDetector detector_;        // in situ, on the provisional reference
  std::vector<analysis::HotFrame> headers_; // every frame without its grains
  analysis::SnapshotHistory history_records_;
  std::vector<std::string> w2_rows_, pdf_rows_;
  std::vector<Provisional> provisional_;
  long provisional_tracks_ = 0, final_bursts_ = 0;
  double mean_diameter_ = 0;
  SnapshotExtras extras_; // of the pending snapshot
  bool plots_ = true;
  bool tilt_figures_ = false; // the detailed-burst figures take chapter 5's numbers
  bool warned_interval_ = false;
  analysis::MesoSet prev_set_; // identities of the previous analysed snapshot (2.32, 2.33)
  std::size_t lapses_ = 3;     // time lapses kept (largest peak energy)
  std::vector<std::pair<double, long>> lapse_ids_; // (peak energy, burst id) drawn so far
  long save_states_ = 0; // every K-th snapshot's pair of states in DIR/meso_states (0: none)
  bool saving_ = false;  // the pending snapshot's state a was saved
  bool offline_ = false;
  double grains_ = 1; // grain count of the scene, for the per-grain loop counts
  nlohmann::json summary_;

  // Loop polygons and per-loop fields for ParaView, every field_interval_ snapshots.
  long field_interval_ = 0;
  std::size_t fields_count_ = 0; // files in the loop-field series (checkpoints)
  std::unique_ptr<io::PolygonSeries> fields_;
  // Per-loop W2 maps (thesis Figs. 4.25, 4.27, 4.28) at these loadings.
  std::vector<double> w2_maps_;
  std::size_t next_w2_map_ = 0;
  // Maps over [map_from_, map_to_] (4.1, 4.2): the loops at the start, the share weights of
  // their members |V_p n Omega_l| / |Omega_l|, and the sum of each grain's kinetic energy.
  double map_from_ = 0, map_to_ = 0;
  std::unique_ptr<analysis::MesoState> map_start_;
  std::unique_ptr<dem::Simulation> map_start_sim_; // its state, for checkpoints
  std::vector<double> map_weight_;
  std::vector<double> map_ek_sum_; // by grain id
  long map_n_ = 0;
  bool map_done_ = false;
  std::unique_ptr<dem::Simulation> map_end_; // the last state b, the end of an open interval
  double map_end_loading_ = 0, loading_per_step_ = 0;
  // Lifespans and life expectancies (thesis Fig. 5.9).
  std::unique_ptr<analysis::LoopLifeTracker> life_;
  int life_bins_ = 40;
  double first_loading_ = NAN, last_loading_ = NAN;
  // The worker (after_step): state a copied at its snapshot (its slip reset in the live run)
  // waits for the increment, then a and b go to the worker. The main thread reads nothing
  // the worker writes until join().
  bool in_line_ = false; // Meso analysis/In line: no worker
  std::thread worker_;
  std::atomic<bool> worker_done_{true};
  std::exception_ptr worker_error_;
  std::unique_ptr<dem::Simulation> captured_; // state a, not analysed yet
  double captured_loading_ = 0, captured_per_step_ = 0;
  long captured_due_ = 0;
  dem::Simulation* throttled_ = nullptr; // the live run while it has a thread fewer
  int throttled_from_ = 1;
};

// mesogran analyze: the meso-analysis of the pairs of states a run saved in DIR/meso_states,
// with the run's parameters (and overrides) in prm, written to out. Returns the exit status.
int analyze_saved_states(const SceneParameters& prm, const std::string& dir,
                         const std::string& out);

} // namespace mesogran::app
