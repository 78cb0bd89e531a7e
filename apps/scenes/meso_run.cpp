#include "apps/scenes/meso_run.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <numeric>
#include <sstream>

#include "analysis/grain_stress.hpp"
#include "apps/plots.hpp"
#include "apps/scenes/meso_detail.hpp"
#include "apps/scenes/scene_run.hpp"
#include "dem/contacts.hpp"
#include "dem/io/checkpoint.hpp"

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
  ph.declare_entry("Interval", "200", Integer(2),
                   "Steps between analysed snapshots (bursts are followed at this rate) [-]");
  ph.declare_entry("Increment", d.increment, Double(0),
                   "Increment of the second-order meso-work (thesis: 1e-6 axial strain), "
                   "converted to steps; " +
                       loading);
  ph.declare_entry("Increment steps", "0", Integer(0),
                   "Increment in steps instead (0: use Increment) [-]");
  ph.declare_entry("Burst threshold", "5", Double(0),
                   "k: a grain is in a burst when its kinetic energy exceeds k x reference [-]");
  ph.declare_entry("Burst reference", "current", Selection("current|window"),
                   "current: mean grain kinetic energy of the snapshot (§5.4.2); window: its "
                   "mean over the snapshots with loading in [Reference from, Reference to] "
                   "(§4.1.4; the current mean is used before the window) [-]");
  ph.declare_entry("Reference from", d.reference_from, Double(), "Start of the window, " + loading);
  ph.declare_entry("Reference to", "1e300", Double(), "End of the window, " + loading);
  ph.declare_entry("Burst min grains", "5", Integer(1), "Smallest cluster counted as a burst [-]");
  ph.declare_entry("Burst gap", "0.1", Double(0),
                   "Burst grains are neighbours when their gap is below this fraction of the "
                   "sum of their radii [-]");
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

namespace {

const std::vector<std::string> kMesoColumns = {"step",
                                               "time",
                                               "loading",
                                               "n_nodes",
                                               "n_edges",
                                               "n_components",
                                               "n_loops",
                                               "n_L3",
                                               "n_L4",
                                               "n_L5",
                                               "n_L6plus",
                                               "n_rattlers",
                                               "porosity_real",
                                               "porosity_effective",
                                               "W2_macro",
                                               "W2_grain_avg",
                                               "W2_weber",
                                               "W2_bagi",
                                               "residue_weber",
                                               "residue_bagi",
                                               "increment_steps",
                                               "kinetic_meso_partition",
                                               "elastic_meso_partition",
                                               "plastic_in_loops",
                                               "plastic_unattributed",
                                               "grain_kinetic_mean",
                                               "burst_threshold",
                                               "burst_grains",
                                               "bursts_running",
                                               "L3_per_grain",
                                               "L4_per_grain",
                                               "L5_per_grain",
                                               "L6plus_per_grain",
                                               "rattlers_per_grain",
                                               "loss_L3",
                                               "gain_L3",
                                               "loss_L4",
                                               "gain_L4",
                                               "loss_L5",
                                               "gain_L5",
                                               "loss_L6plus",
                                               "gain_L6plus",
                                               "loss_rattlers",
                                               "gain_rattlers"};

analysis::Domain box_domain(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, double m) {
  analysis::Domain d;
  d.x0 = lo.x() - m, d.x1 = hi.x() + m, d.y0 = lo.y() - m, d.y1 = hi.y() + m;
  return d;
}

template <class F>
double weighted(const std::vector<double>& v, const std::vector<double>& w, F in) {
  double a = 0, b = 0;
  for (std::size_t l = 0; l < v.size(); ++l)
    if (in(l)) a += w[l] * v[l], b += w[l];
  return b > 0 ? a / b : NAN;
}

std::vector<double> doubles(const std::string& list) {
  std::vector<double> out;
  for (const std::string& v : dealii::Utilities::split_string_list(list))
    out.push_back(dealii::Utilities::string_to_double(v));
  std::sort(out.begin(), out.end());
  return out;
}

} // namespace

MesoRecorder::MesoRecorder(const SceneParameters& prm) {
  enabled_ = prm.get_bool("Meso analysis/Enabled");
  if (!enabled_) return;
  interval_ = prm.get_integer("Meso analysis/Interval");
  increment_ = prm.get_double("Meso analysis/Increment");
  fixed_steps_ = prm.get_integer("Meso analysis/Increment steps");
  if (fixed_steps_ == 0 && increment_ <= 0)
    throw prm.invalid("Meso analysis/Increment", "must be > 0 when Increment steps is 0");
  if (fixed_steps_ >= interval_)
    throw prm.invalid("Meso analysis/Increment steps", "must be below the Interval");
  k_ = prm.positive("Meso analysis/Burst threshold");
  window_ref_ = prm.get("Meso analysis/Burst reference") == "window";
  ref_from_ = prm.get_double("Meso analysis/Reference from");
  ref_to_ = prm.get_double("Meso analysis/Reference to");
  if (ref_to_ <= ref_from_)
    throw prm.invalid("Meso analysis/Reference to", "must be above Reference from");
  min_grains_ = static_cast<int>(prm.get_integer("Meso analysis/Burst min grains"));
  gap_ = prm.get_double("Meso analysis/Burst gap");
  margin_ = prm.get_double("Meso analysis/Burst margin");
  reach_ = prm.get_double("Meso analysis/Burst reach");
  history_ = static_cast<std::size_t>(prm.get_integer("Meso analysis/History"));
  field_interval_ = prm.get_integer("Meso analysis/Field interval");
  map_from_ = prm.get_double("Meso analysis/Map from");
  map_to_ = prm.get_double("Meso analysis/Map to");
  if (map_to_ <= map_from_) throw prm.invalid("Meso analysis/Map to", "must be above Map from");
  w2_maps_ = doubles(prm.get("Meso analysis/W2 maps at"));
  life_ =
      std::make_unique<analysis::LoopLifeTracker>(doubles(prm.get("Meso analysis/Lifespan at")));
  life_bins_ = static_cast<int>(prm.get_integer("Meso analysis/Lifespan bins"));
  plots_ = prm.get_bool("Output/Plots");
  lapses_ = static_cast<std::size_t>(prm.get_integer("Meso analysis/Time lapses"));
  save_states_ = prm.get_integer("Meso analysis/Save states");
}

void MesoRecorder::open(const std::string& dir, bool append, const std::string& checkpoint) {
  dir_ = dir;
  if (!enabled_) return;
  std::size_t fields_kept = static_cast<std::size_t>(-1);
  if (!checkpoint.empty()) {
    restore_state(checkpoint);
    fields_kept = fields_count_;
    // Rows written after the checkpoint are written again by the resumed run (by count: the
    // pending snapshot's row carries a step before the checkpoint's).
    io::keep_csv_rows(dir + "/meso.csv", [&](long row, const std::string&) { return row < rows_; });
  }
  if (save_states_ > 0) std::filesystem::create_directories(dir + "/meso_states");
  csv_ = std::make_unique<io::TimeSeries>(dir + "/meso.csv", kMesoColumns, append);
  if (field_interval_ > 0)
    fields_ = std::make_unique<io::PolygonSeries>(dir, "meso_loops", append, fields_kept);
}

void MesoRecorder::after_step(dem::Simulation& sim, double loading, double loading_per_step) {
  if (!enabled_) return;
  if (pending_ && sim.step >= pending_due_) complete(sim);
  if (!pending_ && sim.step % interval_ == 0) capture(sim, loading, loading_per_step);
}

namespace {
std::string state_path(const std::string& dir, long row, char which) {
  std::ostringstream p;
  p << dir << "/meso_states/state_" << std::setw(6) << std::setfill('0') << row << "_" << which
    << ".h5";
  return p.str();
}
} // namespace

void MesoRecorder::capture(dem::Simulation& sim, double loading, double loading_per_step) {
  saving_ = !offline_ && save_states_ > 0 && rows_ % save_states_ == 0;
  if (saving_) // before anything changes the state (reset_slip below)
    io::save_checkpoint(sim, {{"loading", loading}, {"loading_per_step", loading_per_step}},
                        state_path(dir_, rows_, 'a'));
  const dem::ContactList c = dem::active_contacts(sim);
  pending_ = std::make_unique<analysis::MesoState>(analysis::meso_state(sim, c, loading));
  if (!offline_) pending_sim_ = std::make_unique<dem::Simulation>(sim); // for a checkpoint
  dem::reset_slip(sim); // the next snapshot's loops get the slip of the interval between
  long steps = fixed_steps_;
  if (steps == 0)
    steps = std::max(1L, std::lround(increment_ / std::max(std::fabs(loading_per_step), 1e-300)));
  steps = std::min(steps, interval_ - 1);
  pending_due_ = sim.step + steps;
  loading_per_step_ = loading_per_step;
  mean_diameter_ = mean_diameter(sim.grains);

  // Bursts: the grains above k x reference, clustered and tracked (§4.1.4, §5.4.2).
  const std::vector<double> ek = analysis::grain_kinetic_energies(sim.grains);
  const double mean = std::accumulate(ek.begin(), ek.end(), 0.0) / static_cast<double>(ek.size());
  double ref = mean;
  if (window_ref_ && loading >= ref_from_) {
    if (loading <= ref_to_) ek_window_sum_ += mean, ++ek_window_n_;
    if (ek_window_n_ > 0) ref = ek_window_sum_ / static_cast<double>(ek_window_n_);
  }
  const auto clusters = analysis::burst_clusters(sim, ek, k_ * ref, gap_, min_grains_);
  tracker_.set_reach(reach_ * mean_diameter_);
  tracker_.update(sim.step, sim.time, loading, clusters);
  life_->update(loading, pending_->loops);
  if (std::isnan(first_loading_)) first_loading_ = loading;
  last_loading_ = loading;
  grains_ = static_cast<double>(std::max<std::size_t>(1, sim.grains.size()));
  map_snapshot(sim, ek, loading);

  auto rec = std::make_shared<Record>();
  rec->step = sim.step, rec->time = sim.time, rec->loading = loading;
  const auto& m = pending_->m;
  rec->centroid = m.centroid;
  rec->area = m.area;
  rec->v_struct = m.v_struct;
  rec->porosity_eff = m.porosity_eff;
  for (const auto& loop : pending_->loops.loops) {
    rec->order.push_back(loop.order);
    rec->key.push_back(loop.key);
  }
  analysis::SlidingIndices si = analysis::sliding_indices(sim, c);
  rec->contact_point = std::move(si.point);
  rec->sliding = std::move(si.value);
  for (std::size_t i = 0; i < sim.grains.size(); ++i)
    rec->grain.emplace_back(sim.grains.x[i], sim.grains.y[i]);
  rec->radius = sim.grains.r;
  rec->ek = ek;
  history_records_.push_back(rec);

  // The row waits for the increment; what the snapshot itself gives is kept here.
  std::size_t hot = 0;
  for (const auto& cl : clusters)
    hot += cl.grains.size();
  rec_extra_ = {mean, k_ * ref, static_cast<double>(hot),
                static_cast<double>(tracker_.running().size()), static_cast<double>(steps)};
}

void MesoRecorder::complete(const dem::Simulation& sim) {
  if (saving_) io::save_checkpoint(sim, {}, state_path(dir_, rows_, 'b'));
  const analysis::MesoState& a = *pending_;
  const dem::ContactList cb = dem::active_contacts(sim);
  const analysis::MesoIncrement inc = analysis::meso_increment(a, sim, cb);
  const auto& m = a.m;
  const auto& L = a.loops;
  auto all = analysis::Domain::all();
  double res_w = 0, res_b = 0, ek_part = 0, ee_part = 0;
  for (std::size_t l = 0; l < m.size(); ++l) {
    res_w += std::fabs(inc.residue_weber[l]);
    res_b += std::fabs(inc.residue_bagi[l]);
    ek_part += m.ek_part_eff[l];
    ee_part += m.ee_part[l];
  }
  const double nl = std::max<double>(1.0, static_cast<double>(m.size()));
  // Loss and gain (2.32, 2.33) of each kind since the previous analysed snapshot, over its
  // counts (the first snapshot has none: 0).
  analysis::MesoSet now = analysis::meso_set(L);
  analysis::RelativeEvolution evo;
  if (!prev_set_.keys[0].empty() || !prev_set_.keys[analysis::kRattler].empty())
    evo = analysis::relative_evolution(prev_set_, now, prev_set_);
  prev_set_ = std::move(now);
  std::vector<double> row = {static_cast<double>(a.step),
                             a.time,
                             a.loading,
                             static_cast<double>(L.nodes),
                             static_cast<double>(L.edges),
                             static_cast<double>(L.components),
                             static_cast<double>(L.loops.size()),
                             static_cast<double>(L.count[0]),
                             static_cast<double>(L.count[1]),
                             static_cast<double>(L.count[2]),
                             static_cast<double>(L.count[3]),
                             static_cast<double>(L.rattlers),
                             analysis::weighted_porosity(m, all, false),
                             analysis::weighted_porosity(m, all, true),
                             inc.w2_macro,
                             analysis::weighted_mean(inc.w2_grain, m.area, m, all),
                             analysis::weighted_mean(inc.w2_weber, m.v_struct, m, all),
                             analysis::weighted_mean(inc.w2_bagi, m.v_struct, m, all),
                             res_w / nl,
                             res_b / nl,
                             rec_extra_[4],
                             ek_part,
                             ee_part,
                             a.slip_in_loops,
                             a.slip_released + a.slip_total - a.slip_in_loops,
                             rec_extra_[0],
                             rec_extra_[1],
                             rec_extra_[2],
                             rec_extra_[3],
                             static_cast<double>(L.count[0]) / grains_,
                             static_cast<double>(L.count[1]) / grains_,
                             static_cast<double>(L.count[2]) / grains_,
                             static_cast<double>(L.count[3]) / grains_,
                             static_cast<double>(L.rattlers) / grains_};
  for (std::size_t k = 0; k < analysis::kMesoKinds; ++k)
    row.insert(row.end(), {evo.loss[k], evo.gain[k]});
  csv_->row(row);
  ++rows_;
  Record& rec = *history_records_.back();
  rec.w2_grain = inc.w2_grain;
  rec.w2_weber = inc.w2_weber;
  write_loop_fields(a, inc);
  if (map_start_ && !map_done_) {
    if (map_end_)
      *map_end_ = sim;
    else
      map_end_ = std::make_unique<dem::Simulation>(sim);
    map_end_loading_ = a.loading + rec_extra_[4] * loading_per_step_;
  }
  pending_.reset();
  pending_sim_.reset();
  while (history_records_.size() > history_)
    history_records_.pop_front();
  for (auto& b : tracker_.finished())
    burst_statistics(b);
  for (auto& b : tracker_.finished())
    done_.push_back(std::move(b));
  tracker_.finished().clear();
}

void MesoRecorder::burst_statistics(const analysis::Burst& b) {
  if (history_records_.empty()) return;
  const analysis::Domain in = box_domain(b.lo, b.hi, margin_ * mean_diameter_);
  // The snapshot before the onset and the one after the end (as near as the history has).
  std::size_t before = 0, after = history_records_.size() - 1, onset = 0;
  for (std::size_t k = 0; k < history_records_.size(); ++k) {
    const Record& r = *history_records_[k];
    if (r.step < b.onset_step) before = k;
    if (r.step <= b.onset_step) onset = k;
  }
  for (std::size_t k = 0; k < history_records_.size(); ++k)
    if (history_records_[k]->step > b.end_step) {
      after = k;
      break;
    }
  const Record &rb = *history_records_[before], &ra = *history_records_[after];
  auto inner = [&](const Record& r) {
    return [&r, &in](std::size_t l) { return in.contains(r.centroid[l]); };
  };
  auto outer = [&](const Record& r) {
    return [&r, &in](std::size_t l) { return !in.contains(r.centroid[l]); };
  };
  auto porosity = [&](const Record& r, bool inside) {
    return inside ? weighted(r.porosity_eff, r.area, inner(r))
                  : weighted(r.porosity_eff, r.area, outer(r)); // (4.3)
  };
  auto density = [&](const Record& r, bool inside) {
    double n = 0, area = 0;
    for (std::size_t l = 0; l < r.area.size(); ++l)
      if (in.contains(r.centroid[l]) == inside) n += 1, area += r.area[l];
    return area > 0 ? n / area : NAN;
  };
  // Sliding index (2.31): PDF in 10 bins and the fraction of contacts with I_p >= 0.9.
  auto sliding = [&](const Record& r, bool inside, const char* when) {
    std::vector<double> h(10, 0.0);
    double n = 0, close = 0;
    for (std::size_t k = 0; k < r.sliding.size(); ++k) {
      if (in.contains(r.contact_point[k]) != inside) continue;
      h[static_cast<std::size_t>(std::clamp(static_cast<int>(r.sliding[k] * 10), 0, 9))] += 1;
      n += 1;
      close += r.sliding[k] >= 0.9;
    }
    for (std::size_t q = 0; q < h.size(); ++q)
      pdf_rows_.push_back(std::to_string(b.id) + "," + when + "," + (inside ? "inner" : "outer") +
                          "," + std::to_string(0.1 * static_cast<double>(q)) + "," +
                          std::to_string(n > 0 ? h[q] * 10 / n : 0.0));
    return n > 0 ? close / n : NAN;
  };
  // Surviving rate (2.34) of each loop order from before to after, inside or outside.
  auto survival = [&](bool inside) {
    analysis::MesoSet s0, s1;
    for (std::size_t l = 0; l < rb.key.size(); ++l)
      if (in.contains(rb.centroid[l]) == inside)
        s0.keys[static_cast<std::size_t>(std::clamp(rb.order[l], 3, 6) - 3)].push_back(rb.key[l]);
    for (std::size_t l = 0; l < ra.key.size(); ++l)
      s1.keys[static_cast<std::size_t>(std::clamp(ra.order[l], 3, 6) - 3)].push_back(ra.key[l]);
    for (auto* s : {&s0, &s1})
      for (auto& v : s->keys)
        std::sort(v.begin(), v.end());
    return analysis::surviving_rate(s0, s1);
  };
  // Weighted W2 inside and outside (4.4) over the window, and the lead time of its vanishing.
  double lead[2] = {NAN, NAN}, minimum[2] = {INFINITY, INFINITY};
  std::vector<double> w2in[2];
  for (std::size_t k = 0; k < history_records_.size(); ++k) {
    const Record& r = *history_records_[k];
    if (r.w2_grain.empty()) continue;
    const double gi = weighted(r.w2_grain, r.area, inner(r)),
                 go = weighted(r.w2_grain, r.area, outer(r)),
                 wi = weighted(r.w2_weber, r.v_struct, inner(r)),
                 wo = weighted(r.w2_weber, r.v_struct, outer(r));
    double ek_in = 0, ek_out = 0;
    for (std::size_t i = 0; i < r.grain.size(); ++i)
      (in.contains(r.grain[i]) ? ek_in : ek_out) += r.ek[i];
    if (k <= onset) {
      minimum[0] = std::min(minimum[0], gi);
      minimum[1] = std::min(minimum[1], wi);
    }
    w2in[0].push_back(gi);
    w2in[1].push_back(wi);
    if (k >= before && k <= after + 1)
      w2_rows_.push_back(fmt_row({static_cast<double>(b.id), static_cast<double>(r.step), r.time,
                                  r.loading, gi, go, wi, wo, ek_in, ek_out}));
  }
  // The stretch of non-positive inner W2 that ends nearest before the onset: lead = onset -
  // its start. None when W2 stayed positive over the history before the onset.
  for (int d = 0; d < 2; ++d) {
    long last = -1;
    for (long k = static_cast<long>(std::min(onset, w2in[d].size() - 1)); k >= 0; --k)
      if (w2in[d][static_cast<std::size_t>(k)] <= 0) {
        last = k;
        break;
      }
    if (last < 0) continue;
    long first = last;
    while (first > 0 && w2in[d][static_cast<std::size_t>(first - 1)] <= 0)
      --first;
    lead[d] = b.onset_time - history_records_[static_cast<std::size_t>(first)]->time;
  }
  const auto s_in = survival(true), s_out = survival(false);
  const double p_in = porosity(rb, true), p_out = porosity(rb, false);
  double path = 0;
  for (std::size_t k = 1; k < b.path.size(); ++k)
    path += std::hypot(b.path[k].y() - b.path[k - 1].y(), b.path[k].z() - b.path[k - 1].z());
  std::vector<double> row = {static_cast<double>(b.id),
                             static_cast<double>(b.onset_step),
                             b.onset_time,
                             b.onset_loading,
                             b.peak_time,
                             b.peak_loading,
                             b.end_time,
                             b.end_loading,
                             b.end_time - b.onset_time,
                             b.peak_energy,
                             static_cast<double>(b.max_grains),
                             b.path.front().y(),
                             b.path.front().z(),
                             b.path.back().y(),
                             b.path.back().z(),
                             path,
                             in.x0,
                             in.x1,
                             in.y0,
                             in.y1,
                             p_in,
                             p_out,
                             density(rb, true),
                             density(rb, false)};
  for (const Record* r : {&rb, &ra})
    for (bool inside : {true, false})
      row.push_back(sliding(*r, inside, r == &rb ? "before" : "after"));
  for (int o = 0; o < 4; ++o)
    row.push_back(s_in[static_cast<std::size_t>(o)]);
  for (int o = 0; o < 4; ++o)
    row.push_back(s_out[static_cast<std::size_t>(o)]);
  row.insert(row.end(), {minimum[0], minimum[1], lead[0], lead[1]});
  burst_rows_.push_back(fmt_row(row));
  if (plots_ && lapses_ > 0) time_lapse(b, in, before, after);
  lead_grain_.push_back(lead[0]);
  lead_weber_.push_back(lead[1]);
  por_in_.push_back(p_in);
  por_out_.push_back(p_out);
  surv_in_.push_back(s_in[3]);
  surv_out_.push_back(s_out[3]);
}

void MesoRecorder::finish(const dem::Simulation& sim) {
  if (!enabled_) return;
  if (map_start_ && !map_done_) { // the interval ends with the last analysed state
    if (map_end_)
      write_maps(*map_end_, map_end_loading_);
    else
      write_maps(sim, last_loading_);
  }
  write_lifespans();
  tracker_.close();
  for (auto& b : tracker_.finished())
    burst_statistics(b);
  for (auto& b : tracker_.finished())
    done_.push_back(std::move(b));
  tracker_.finished().clear();
  write_csv(dir_ + "/bursts.csv",
            "id,onset_step,onset_time,onset_loading,peak_time,peak_loading,end_time,end_loading,"
            "duration,peak_energy,max_grains,centroid_x_onset,centroid_y_onset,centroid_x_end,"
            "centroid_y_end,centroid_path_length,inner_x0,inner_x1,inner_y0,inner_y1,"
            "porosity_inner,porosity_outer,loop_density_inner,loop_density_outer,"
            "sliding_ge_0.9_inner_before,sliding_ge_0.9_outer_before,sliding_ge_0.9_inner_after,"
            "sliding_ge_0.9_outer_after,survival_L3_inner,survival_L4_inner,survival_L5_inner,"
            "survival_L6plus_inner,survival_L3_outer,survival_L4_outer,survival_L5_outer,"
            "survival_L6plus_outer,W2_grain_inner_min_before,W2_weber_inner_min_before,"
            "lead_time_grain,lead_time_weber",
            burst_rows_);
  write_csv(dir_ + "/bursts_w2.csv",
            "burst,step,time,loading,W2_grain_inner,W2_grain_outer,W2_weber_inner,"
            "W2_weber_outer,kinetic_inner,kinetic_outer",
            w2_rows_);
  write_csv(dir_ + "/bursts_sliding_index.csv", "burst,when,domain,bin_start,density", pdf_rows_);
  auto count_finite = [](const std::vector<double>& v) {
    return std::count_if(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  std::vector<double> energy, grains, duration;
  for (const auto& b : done_) {
    energy.push_back(b.peak_energy);
    grains.push_back(b.max_grains);
    duration.push_back(b.end_time - b.onset_time);
  }
  nlohmann::json s;
  s["bursts"] = done_.size();
  s["snapshots"] = rows_;
  s["median_peak_energy"] = num(median(energy));
  s["median_max_grains"] = num(median(grains));
  s["median_duration"] = num(median(duration));
  s["with_grain_w2_precursor"] = count_finite(lead_grain_);
  s["with_weber_w2_precursor"] = count_finite(lead_weber_);
  s["median_lead_time_grain"] = num(median(lead_grain_));
  s["median_lead_time_weber"] = num(median(lead_weber_));
  s["median_porosity_inner"] = num(median(por_in_));
  s["median_porosity_outer"] = num(median(por_out_));
  s["median_survival_L6plus_inner"] = num(median(surv_in_));
  s["median_survival_L6plus_outer"] = num(median(surv_out_));
  io::write_atomically(dir_ + "/bursts_summary.json", s.dump(2) + "\n");
  std::fprintf(stderr,
               "meso-analysis: %ld snapshots, %zu bursts (W2 precursor: grain-averaged %ld, "
               "Weber %ld)\n",
               rows_, done_.size(), static_cast<long>(count_finite(lead_grain_)),
               static_cast<long>(count_finite(lead_weber_)));
  if (!plots_ || rows_ == 0) return;
  draw_time_lapses();
  std::vector<PlotSpec> specs = {
      {"meso_loop_orders.png",
       "Grain loops per order (thesis Fig. 4.4)",
       "loading",
       {"n_L3", "n_L4", "n_L5", "n_L6plus", "n_rattlers"},
       "loading",
       "count [-]"},
      {"meso_w2.png",
       "Second-order work: macro and weighted meso (4.4)",
       "loading",
       {"W2_macro", "W2_grain_avg", "W2_weber"},
       "loading",
       "W2 [Pa]"},
      {"meso_porosity.png",
       "Loop porosity, area-weighted (4.3)",
       "loading",
       {"porosity_real", "porosity_effective"},
       "loading",
       "porosity [-]"},
      {"meso_bursts.png", "Grains in bursts", "loading", {"burst_grains"}, "loading", "grains [-]"},
      {"meso_loop_evolution.png",
       "Loss and gain of loops per snapshot (2.32, 2.33)",
       "loading",
       {"loss_L3", "gain_L3", "loss_L6plus", "gain_L6plus", "loss_rattlers", "gain_rattlers"},
       "loading",
       "fraction of the previous count [-]"},
      {"meso_loops_per_grain.png",
       "Grain loops per order and rattlers, per grain",
       "loading",
       {"L3_per_grain", "L4_per_grain", "L5_per_grain", "L6plus_per_grain", "rattlers_per_grain"},
       "loading",
       "per grain [-]"}};
  draw_plots(dir_, dir_ + "/meso.csv", kMesoColumns, specs, "meso_plots.gp");
}

} // namespace mesogran::app
