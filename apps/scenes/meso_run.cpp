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
#include <utility>

#include "analysis/grain_stress.hpp"
#include "apps/plots.hpp"
#include "apps/scenes/meso_detail.hpp"
#include "apps/scenes/scene_run.hpp"
#include "dem/contacts.hpp"
#include "dem/io/archive.hpp"
#include "dem/io/checkpoint.hpp"

namespace mesogran::app {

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
    io::RecordLog::keep(dir + "/meso_frames.bin", static_cast<long>(headers_.size()));
  }
  if (save_states_ > 0) std::filesystem::create_directories(dir + "/meso_states");
  csv_ = std::make_unique<io::TimeSeries>(dir + "/meso.csv", kMesoColumns, append);
  frames_ =
      std::make_unique<io::RecordLog>(dir + "/meso_frames.bin", append && !checkpoint.empty());
  if (field_interval_ > 0)
    fields_ = std::make_unique<io::PolygonSeries>(dir, "meso_loops", append, fields_kept);
}

MesoRecorder::~MesoRecorder() {
  if (worker_.joinable()) worker_.join();
}

void MesoRecorder::join() {
  if (worker_.joinable()) worker_.join();
  if (throttled_) throttled_->threads = throttled_from_;
  throttled_ = nullptr;
  if (worker_error_) std::rethrow_exception(std::exchange(worker_error_, nullptr));
}

void MesoRecorder::settle() {
  if (!enabled_) return;
  join();
  if (captured_) { // analysed now, in line, as it would have been at its snapshot
    const std::unique_ptr<dem::Simulation> a = std::move(captured_);
    capture(*a, captured_loading_, captured_per_step_);
    pending_due_ = captured_due_;
  }
}

void MesoRecorder::after_step(dem::Simulation& sim, double loading, double loading_per_step) {
  if (!enabled_) return;
  const bool snapshot_due = interval_ == 0 || sim.step % interval_ == 0;
  if (worker_.joinable()) {
    if (!snapshot_due && !worker_done_.load(std::memory_order_acquire)) return;
    join();
  }
  if (captured_) {
    if (sim.step < captured_due_) return;
    // The increment is complete: a and b go to the worker; sim gives it one of its threads.
    auto a = std::shared_ptr<dem::Simulation>(std::move(captured_));
    auto b = std::make_shared<dem::Simulation>(sim);
    const double la = captured_loading_, lps = captured_per_step_;
    const long due = captured_due_;
    worker_done_.store(false, std::memory_order_release);
    throttled_ = &sim;
    throttled_from_ = sim.threads;
    sim.threads = std::max(1, sim.threads - 1);
    worker_ = std::thread([this, a, b, la, lps, due] {
      try {
        capture(*a, la, lps);
        pending_due_ = due;
        complete(*b);
      } catch (...) {
        worker_error_ = std::current_exception();
      }
      worker_done_.store(true, std::memory_order_release);
    });
    return;
  }
  if (pending_ && sim.step >= pending_due_) complete(sim);
  if (pending_ || !snapshot_due) return;
  // The first snapshot fixes the interval and checks the increment: in line. So do offline
  // analyses, runs that save states (a copy per snapshot is their cost already) and
  // "In line" runs.
  if (interval_ == 0 || offline_ || in_line_ || save_states_ > 0) {
    capture(sim, loading, loading_per_step);
    return;
  }
  const long steps = increment_steps(loading_per_step);
  if (steps >= interval_) // an explicit Interval was checked at input; the time step changed
    throw InputError("Meso analysis/Increment: " + std::to_string(steps) +
                     " steps does not fit the Interval of " + std::to_string(interval_));
  captured_ = std::make_unique<dem::Simulation>(sim);
  captured_loading_ = loading;
  captured_per_step_ = loading_per_step;
  captured_due_ = sim.step + steps;
  dem::reset_slip(sim); // as capture() does: the next loops get the slip from here on
}

namespace {
std::string state_path(const std::string& dir, long row, char which) {
  std::ostringstream p;
  p << dir << "/meso_states/state_" << std::setw(6) << std::setfill('0') << row << "_" << which
    << ".h5";
  return p.str();
}

// Mean stress p = (s_xx + s_yy) / 2 of the state's macro stress (3.1), Pa.
double mean_pressure(const analysis::MesoState& s) {
  return 0.5 * s.macro_stress.trace(); // compression positive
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
  mean_diameter_ = mean_diameter(sim.grains);
  // The rearrangement time d / sqrt(p / rho) (§2.1.3) sets the snapshot rate and the burst
  // durations.
  const double p = mean_pressure(*pending_);
  const double tr = p > 0 ? mean_diameter_ / std::sqrt(p / density_) : NAN;
  const long steps = increment_steps(loading_per_step);
  if (interval_ == 0) { // auto: the first snapshot fixes it
    const double ideal = tr / (snapshots_per_tr_ * sim.dt);
    interval_ = std::isfinite(ideal) ? std::max(2L, static_cast<long>(std::floor(ideal))) : 200;
    if (steps >= interval_) {
      std::fprintf(stderr,
                   "warning: Meso analysis: the increment (%ld steps) does not fit %g snapshots "
                   "per rearrangement time (%ld steps); snapshots every %ld steps\n",
                   steps, snapshots_per_tr_, interval_, steps + 1);
      interval_ = steps + 1;
    }
    std::fprintf(stderr,
                 "meso-analysis: rearrangement time %.3g s (%.0f steps), snapshots every "
                 "%ld steps\n",
                 tr, tr / sim.dt, interval_);
  } else if (!warned_interval_ && std::isfinite(tr) &&
             static_cast<double>(interval_) * sim.dt > tr / snapshots_per_tr_) {
    std::fprintf(stderr,
                 "warning: Meso analysis/Interval: %ld steps is coarser than 1/%g of the "
                 "rearrangement time (%.0f steps): bursts are resolved poorly\n",
                 interval_, snapshots_per_tr_, tr / sim.dt);
  }
  warned_interval_ = true;
  if (steps >= interval_) // an explicit Interval was checked at input; the time step changed
    throw InputError("Meso analysis/Increment: " + std::to_string(steps) +
                     " steps does not fit the Interval of " + std::to_string(interval_));
  pending_due_ = sim.step + steps;
  loading_per_step_ = loading_per_step;

  // Bursts in situ on the provisional reference (the mean so far over the window, or the
  // current mean), from the same frame the final pass reads.
  const std::vector<double> ek = analysis::grain_kinetic_energies(sim.grains);
  const double mean = std::accumulate(ek.begin(), ek.end(), 0.0) / static_cast<double>(ek.size());
  double ref = mean;
  if (rule_.window && loading >= rule_.from) {
    if (loading <= rule_.to) ek_window_sum_ += mean, ++ek_window_n_;
    if (ek_window_n_ > 0) ref = ek_window_sum_ / static_cast<double>(ek_window_n_);
  }
  const double floor = rule_.window ? frame_floor_ * rule_.k * std::min(mean, ref) : rule_.k * mean;
  analysis::HotFrame frame = analysis::hot_frame(sim, ek, floor, tr);
  frame.loading = loading;
  if (frames_) {
    io::Archive ar;
    ar(frame);
    frames_->append(ar.bytes());
  }
  detector_.set_reach(rule_.reach * mean_diameter_);
  detector_.feed(frame, rule_.k * ref);
  const auto hot = static_cast<std::size_t>(
      std::count_if(frame.ek.begin(), frame.ek.end(), [&](double e) { return e > rule_.k * ref; }));
  // The header stays in memory for the final reference and Table 4.4; the grains are on disk.
  frame.id = {}, frame.x = {}, frame.y = {}, frame.r = {}, frame.ek = {};
  headers_.push_back(std::move(frame));
  life_->update(loading, pending_->loops);
  if (std::isnan(first_loading_)) first_loading_ = loading;
  last_loading_ = loading;
  grains_ = static_cast<double>(std::max<std::size_t>(1, sim.grains.size()));
  map_snapshot(sim, ek, loading);

  auto rec = std::make_shared<Record>();
  rec->step = sim.step, rec->time = sim.time, rec->loading = loading, rec->rearrangement = tr;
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
  extras_.grain_kinetic_mean = mean;
  extras_.burst_threshold = rule_.k * ref;
  extras_.burst_grains = static_cast<double>(hot);
  extras_.bursts_running = static_cast<double>(detector_.tracker().running().size());
  extras_.increment_steps = static_cast<double>(steps);
  extras_.rearrangement_time = tr;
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
  std::vector<double> n_grain(m.size()), n_weber(m.size()), n_bagi(m.size());
  using analysis::Tensor2;
  Tensor2 s_grain = Tensor2::Zero(), s_weber = Tensor2::Zero(), s_bagi = Tensor2::Zero();
  Tensor2 s_weber_struct = Tensor2::Zero(), s_bagi_struct = Tensor2::Zero();
  double area = 0, vstruct = 0;
  for (std::size_t l = 0; l < m.size(); ++l) {
    res_w += std::fabs(inc.residue_weber[l]);
    res_b += std::fabs(inc.residue_bagi[l]);
    ek_part += m.ek_part_eff[l];
    ee_part += m.ee_part[l];
    n_grain[l] = analysis::normalised_w2(inc.dsig_grain[l], inc.deps[l]);
    n_weber[l] = analysis::normalised_w2(inc.dsig_weber_part[l], inc.deps[l]);
    n_bagi[l] = analysis::normalised_w2(inc.dsig_bagi_part[l], inc.deps[l]);
    s_grain += m.area[l] * m.sigma_grain[l];
    s_weber += m.area[l] * m.sigma_weber_part[l];
    s_bagi += m.area[l] * m.sigma_bagi_part[l];
    s_weber_struct += m.v_struct[l] * m.sigma_weber[l];
    s_bagi_struct += m.v_struct[l] * m.sigma_bagi[l];
    area += m.area[l];
    vstruct += m.v_struct[l];
  }
  area = std::max(area, 1e-300), vstruct = std::max(vstruct, 1e-300);
  const double nl = std::max<double>(1.0, static_cast<double>(m.size()));
  // Loss and gain (2.32, 2.33) of each kind since the previous analysed snapshot, over its
  // counts (the first snapshot has none: 0).
  analysis::MesoSet now = analysis::meso_set(L);
  analysis::RelativeEvolution evo;
  if (!prev_set_.keys[0].empty() || !prev_set_.keys[analysis::kRattler].empty())
    evo = analysis::relative_evolution(prev_set_, now, prev_set_);
  prev_set_ = std::move(now);
  io::Row row(kMesoColumns);
  row["step"] = static_cast<double>(a.step);
  row["time"] = a.time;
  row["loading"] = a.loading;
  row["n_nodes"] = static_cast<double>(L.nodes);
  row["n_edges"] = static_cast<double>(L.edges);
  row["n_components"] = static_cast<double>(L.components);
  row["n_loops"] = static_cast<double>(L.loops.size());
  row["n_rattlers"] = static_cast<double>(L.rattlers);
  row["porosity_real"] = analysis::weighted_porosity(m, all, false);
  row["porosity_effective"] = analysis::weighted_porosity(m, all, true);
  row["W2_macro"] = inc.w2_macro;
  row["W2_grain_avg"] = analysis::weighted_mean(inc.w2_grain, m.area, m, all);
  row["W2_weber"] = analysis::weighted_mean(inc.w2_weber_part, m.area, m, all);
  row["W2_bagi"] = analysis::weighted_mean(inc.w2_bagi_part, m.area, m, all);
  row["residue_weber"] = res_w / nl;
  row["residue_bagi"] = res_b / nl;
  row["increment_steps"] = extras_.increment_steps;
  row["kinetic_meso_partition"] = ek_part;
  row["elastic_meso_partition"] = ee_part;
  row["plastic_in_loops"] = a.slip_in_loops;
  row["plastic_unattributed"] = a.slip_released + a.slip_total - a.slip_in_loops;
  row["grain_kinetic_mean"] = extras_.grain_kinetic_mean;
  row["burst_threshold"] = extras_.burst_threshold;
  row["burst_grains"] = extras_.burst_grains;
  row["bursts_running"] = extras_.bursts_running;
  row["rattlers_per_grain"] = static_cast<double>(L.rattlers) / grains_;
  const double loops = std::max<double>(1.0, static_cast<double>(L.loops.size()));
  for (std::size_t k = 0; k < analysis::kMesoKinds; ++k) {
    const std::string kind = kKindNames[k];
    if (k < analysis::kRattler) {
      const auto count = static_cast<double>(L.count[k]);
      row["n_" + kind] = count;
      row[kind + "_per_grain"] = count / grains_;
      row[kind + "_percent"] = 100.0 * count / loops; // Fig. 4.4
    }
    row["loss_" + kind] = evo.loss[k];
    row["gain_" + kind] = evo.gain[k];
  }
  row["W2_weber_struct"] = analysis::weighted_mean(inc.w2_weber, m.v_struct, m, all);
  row["W2_bagi_struct"] = analysis::weighted_mean(inc.w2_bagi, m.v_struct, m, all);
  row["W2_macro_normalised"] = analysis::normalised_w2(inc.macro_dsig, inc.macro_deps);
  row["W2_grain_normalised"] = analysis::weighted_mean(n_grain, m.area, m, all);
  row["W2_weber_normalised"] = analysis::weighted_mean(n_weber, m.area, m, all);
  row["W2_bagi_normalised"] = analysis::weighted_mean(n_bagi, m.area, m, all);
  row["rearrangement_time"] = extras_.rearrangement_time;
  row["kinetic_total"] = extras_.grain_kinetic_mean * grains_;
  const std::pair<const char*, Tensor2> stresses[] = {{"macro", a.macro_stress},
                                                      {"grain", s_grain / area},
                                                      {"weber", s_weber / area},
                                                      {"bagi", s_bagi / area},
                                                      {"weber_struct", s_weber_struct / vstruct},
                                                      {"bagi_struct", s_bagi_struct / vstruct}};
  for (const auto& [name, t] : stresses) {
    const std::string base = std::string("sigma_") + name;
    row[base + "_xx"] = t(0, 0);
    row[base + "_yy"] = t(1, 1);
    row[base + "_xy"] = t(0, 1);
  }
  csv_->row(row);
  ++rows_;
  Record& rec = *history_records_.back();
  rec.w2_grain = inc.w2_grain;
  rec.w2_weber = inc.w2_weber_part;
  rec.w2_weber_struct = inc.w2_weber;
  rec.w2_bagi = inc.w2_bagi_part;
  rec.residue_weber = inc.residue_weber;
  rec.residue_bagi = inc.residue_bagi;
  write_loop_fields(a, inc);
  if (map_start_ && !map_done_) {
    if (map_end_)
      *map_end_ = sim;
    else
      map_end_ = std::make_unique<dem::Simulation>(sim);
    map_end_loading_ = a.loading + extras_.increment_steps * loading_per_step_;
  }
  pending_.reset();
  pending_sim_.reset();
  while (history_records_.size() > history_)
    history_records_.pop_front();
  for (const auto& b : detector_.take_finished())
    if (analysis::is_burst(b, rule_, static_cast<long>(grains_))) provisional_burst(b);
}

void MesoRecorder::provisional_burst(const analysis::Burst& b) {
  if (history_records_.empty()) return;
  const analysis::BurstStatistics st = analysis::burst_statistics(
      b, history_records_, margin_ * mean_diameter_, window_, null_draws_, 0x6D65736Full);
  const analysis::Domain& in = st.inner;
  for (const analysis::DomainSample& d : st.series) {
    io::Row r(kBurstDetailColumns);
    r["burst"] = static_cast<double>(b.id);
    r["step"] = static_cast<double>(d.step);
    r["time"] = d.time;
    r["loading"] = d.loading;
    for (int q = 0; q < 2; ++q) {
      const std::string side = q == 0 ? "_inner" : "_outer";
      r["W2_grain" + side] = d.w2_grain[q];
      r["W2_weber" + side] = d.w2_weber[q];
      r["W2_weber_struct" + side] = d.w2_weber_struct[q];
      r["W2_bagi" + side] = d.w2_bagi[q];
      r["residue_weber" + side] = d.residue_weber[q];
      r["residue_bagi" + side] = d.residue_bagi[q];
      r["kinetic_per_grain" + side] = d.ek_per_grain[q];
      r["porosity" + side] = d.porosity[q];
      r["loop_density" + side] = d.loop_density[q];
      r["sliding_ge_0.9" + side] = d.sliding_close[q];
    }
    for (std::size_t o = 0; o < 4; ++o) {
      const std::string order = kKindNames[o];
      r["survival_" + order + "_inner"] = d.survival_inner[o];
      r["survival_" + order + "_outer"] = d.survival_outer[o];
      r["relative_" + order + "_inner"] = d.relative_inner[o];
      r["relative_" + order + "_outer"] = d.relative_outer[o];
    }
    w2_rows_.push_back(fmt_row(r));
  }
  // Sliding-index PDFs (Figs. 4.17, 5.27, 5.31): one row per bin, the four densities.
  for (std::size_t k = 0; k < st.pdf[0].size(); ++k) {
    io::Row r(kBurstPdfColumns);
    r["burst"] = static_cast<double>(b.id);
    r["bin_start"] = 0.1 * static_cast<double>(k);
    r["bin_mid"] = 0.1 * static_cast<double>(k) + 0.05;
    r["inner_before"] = st.pdf[0][k];
    r["outer_before"] = st.pdf[1][k];
    r["inner_after"] = st.pdf[2][k];
    r["outer_after"] = st.pdf[3][k];
    pdf_rows_.push_back(fmt_row(r));
  }
  io::Row v(kBurstStatColumns);
  v["inner_x0"] = in.x0;
  v["inner_x1"] = in.x1;
  v["inner_y0"] = in.y0;
  v["inner_y1"] = in.y1;
  v["porosity_inner"] = st.porosity_inner;
  v["porosity_outer"] = st.porosity_outer;
  v["loop_density_inner"] = st.density_inner;
  v["loop_density_outer"] = st.density_outer;
  v["sliding_ge_0.9_inner_before"] = st.sliding_close[0]; // the order of st.pdf
  v["sliding_ge_0.9_outer_before"] = st.sliding_close[1];
  v["sliding_ge_0.9_inner_after"] = st.sliding_close[2];
  v["sliding_ge_0.9_outer_after"] = st.sliding_close[3];
  for (std::size_t o = 0; o < 4; ++o) {
    const std::string order = kKindNames[o];
    v["survival_" + order + "_inner"] = st.survival_inner[o];
    v["survival_" + order + "_outer"] = st.survival_outer[o];
  }
  v["W2_grain_inner_min_before"] = st.w2_grain_min;
  v["W2_weber_inner_min_before"] = st.w2_weber_min;
  v["precursor_grain"] = static_cast<double>(st.grain.hit);
  v["lead_grain"] = st.grain.lead;
  v["precursor_weber"] = static_cast<double>(st.weber.hit);
  v["lead_weber"] = st.weber.lead;
  v["residue_weber_inner"] = st.residue_weber_mean;
  v["residue_bagi_inner"] = st.residue_bagi_mean;
  Provisional p;
  p.id = b.id;
  p.onset_time = b.onset_time, p.end_time = b.end_time, p.peak_energy = b.peak_energy;
  p.lo = b.lo, p.hi = b.hi;
  p.stats = fmt_row(v);
  p.lead_grain = st.grain.lead, p.lead_weber = st.weber.lead;
  p.hit_grain = st.grain.hit, p.hit_weber = st.weber.hit;
  p.residue_weber = st.residue_weber_mean, p.residue_bagi = st.residue_bagi_mean;
  p.residue_weber_net = st.residue_weber_net_mean, p.residue_bagi_net = st.residue_bagi_net_mean;
  p.null_draws = st.null_draws;
  p.null_hits_grain = st.null_hits_grain, p.null_hits_weber = st.null_hits_weber;
  p.porosity_in = st.porosity_inner, p.porosity_out = st.porosity_outer;
  p.survival_in = st.survival_inner[3], p.survival_out = st.survival_outer[3];
  provisional_.push_back(std::move(p));
  if (plots_ && lapses_ > 0) time_lapse(b, in, st.before, st.after);
}

void MesoRecorder::finish(const dem::Simulation& sim) {
  if (!enabled_) return;
  join();
  if (captured_) { // captured, never completed: its in-line capture, as in an in-line run
    const std::unique_ptr<dem::Simulation> a = std::move(captured_);
    capture(*a, captured_loading_, captured_per_step_);
  }
  if (map_start_ && !map_done_) { // the interval ends with the last analysed state
    if (map_end_)
      write_maps(*map_end_, map_end_loading_);
    else
      write_maps(sim, last_loading_);
  }
  write_lifespans();
  detector_.close();
  for (const auto& b : detector_.take_finished())
    if (analysis::is_burst(b, rule_, static_cast<long>(grains_))) provisional_burst(b);
  frames_.reset(); // every frame is on disk
  final_catalogue();
  if (!plots_ || rows_ == 0) return;
  draw_time_lapses();
  std::vector<PlotSpec> specs = {
      {"fig_4_4_loop_orders.png",
       "Grain loops per order, % of the loops (thesis Fig. 4.4)",
       "loading",
       {"L3_percent", "L4_percent", "L5_percent", "L6plus_percent"},
       "loading",
       "share of the loops [%]"},
      {"meso_loop_orders.png",
       "Grain loops per order",
       "loading",
       {"n_L3", "n_L4", "n_L5", "n_L6plus", "n_rattlers"},
       "loading",
       "count [-]"},
      {"meso_w2.png",
       "Second-order work: macro and weighted meso (4.4), partition forms",
       "loading",
       {"W2_macro", "W2_grain_avg", "W2_weber", "W2_bagi"},
       "loading",
       "W2 [Pa]"},
      {"meso_w2_normalised.png",
       "Normalised second-order work W2 / (|ds| |de|)",
       "loading",
       {"W2_macro_normalised", "W2_grain_normalised", "W2_weber_normalised", "W2_bagi_normalised"},
       "loading",
       "W2 normalised [-]"},
      {"fig_4_24_stress.png",
       "Macro stress and weighted meso-stresses (thesis Fig. 4.24)",
       "loading",
       {"sigma_macro_xx", "sigma_macro_yy", "sigma_grain_xx", "sigma_grain_yy", "sigma_weber_xx",
        "sigma_weber_yy", "sigma_bagi_xx", "sigma_bagi_yy", "sigma_weber_struct_yy",
        "sigma_bagi_struct_yy"},
       "loading",
       "stress [Pa]"},
      {"meso_porosity.png",
       "Loop porosity, area-weighted (4.3)",
       "loading",
       {"porosity_real", "porosity_effective"},
       "loading",
       "porosity [-]"},
      {"meso_bursts.png",
       "Grains above the provisional threshold (in situ)",
       "loading",
       {"burst_grains"},
       "loading",
       "grains [-]"},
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
