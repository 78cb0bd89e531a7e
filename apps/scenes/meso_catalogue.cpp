// The final burst catalogue of a run (the second pass): the reference known at the end (the
// mean grain kinetic energy over the window, Table 4.3), the bursts detected again from the
// frames the run kept (DIR/meso_frames.bin), each matched to the in-situ burst whose
// statistics it takes; the whole-sample events of Table 4.4; the precursor statistic against
// its null model; the residues of Fig. 4.30; and the figures of the detailed bursts.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "apps/plots.hpp"
#include "apps/scenes/meso_detail.hpp"
#include "apps/scenes/meso_run.hpp"
#include "dem/io/archive.hpp"

namespace mesogran::app {

namespace {

// Weber's residue against Bagi's over the bursts (one reading of Fig. 4.30's residue).
struct ResidueComparison {
  long weber_smaller = 0;
  std::vector<double> weber, bagi, ratio;
  void add(double w, double b) { // bursts without a finite, positive Weber residue are left out
    if (!std::isfinite(w) || !std::isfinite(b) || !(w > 0)) return;
    weber_smaller += w < b;
    ratio.push_back(b / w);
    weber.push_back(w), bagi.push_back(b);
  }
  nlohmann::json json() const {
    return {{"bursts", ratio.size()},
            {"weber_smaller", weber_smaller},
            {"median_weber", num(median(weber))},
            {"median_bagi", num(median(bagi))},
            {"median_bagi_over_weber", num(median(ratio))}};
  }
};

// A rate k / n with its binomial standard error.
nlohmann::json rate(double k, double n) {
  nlohmann::json j;
  j["count"] = k;
  j["of"] = n;
  const double p = n > 0 ? k / n : NAN;
  j["rate"] = num(p);
  j["standard_error"] = num(n > 0 ? std::sqrt(p * (1 - p) / n) : NAN);
  return j;
}

const std::vector<std::string> kEventColumns = {"start_step",  "end_step",     "start_loading",
                                                "end_loading", "peak_loading", "peak_energy",
                                                "in_window"};

// The reference of the final catalogue (Table 4.3): the mean grain kinetic energy of the
// frames in the rule's window, J; the whole run's (with a warning) when the window holds none.
double reference_grain_energy(const std::vector<analysis::HotFrame>& headers,
                              const analysis::BurstRule& rule) {
  double sum = 0;
  long n = 0;
  for (const auto& h : headers)
    if (h.loading >= rule.from && h.loading <= rule.to) sum += h.mean_ek, ++n;
  const bool have_window = n > 0;
  if (!have_window)
    for (const auto& h : headers)
      sum += h.mean_ek, ++n;
  if (rule.window && !have_window && !headers.empty())
    std::fprintf(stderr,
                 "warning: Meso analysis: no snapshot in the reference window [%g, %g]; "
                 "the final reference is the mean over the whole run\n",
                 rule.from, rule.to);
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

// One row of bursts.csv (its kBurstColumns part) for a final burst of a sample of grains.
io::Row burst_row(const analysis::Burst& b, bool in_window, double grains) {
  double path = 0;
  for (std::size_t k = 1; k < b.path.size(); ++k)
    path += std::hypot(b.path[k].y() - b.path[k - 1].y(), b.path[k].z() - b.path[k - 1].z());
  const double dur = b.end_time - b.onset_time;
  io::Row r(kBurstColumns);
  r["id"] = static_cast<double>(b.id);
  r["onset_step"] = static_cast<double>(b.onset_step);
  r["onset_time"] = b.onset_time;
  r["onset_loading"] = b.onset_loading;
  r["peak_time"] = b.peak_time;
  r["peak_loading"] = b.peak_loading;
  r["end_time"] = b.end_time;
  r["end_loading"] = b.end_loading;
  r["duration"] = dur;
  r["duration_rearrangement"] = b.scale > 0 ? dur / b.scale : NAN;
  r["peak_energy"] = b.peak_energy;
  r["max_grains"] = static_cast<double>(b.max_grains);
  r["grain_fraction"] = b.max_grains / grains;
  r["centroid_x_onset"] = b.path.front().y();
  r["centroid_y_onset"] = b.path.front().z();
  r["centroid_x_end"] = b.path.back().y();
  r["centroid_y_end"] = b.path.back().z();
  r["centroid_path_length"] = path;
  r["in_window"] = static_cast<double>(in_window);
  return r;
}

// The statistics of the final bursts, taken from the provisional bursts they matched.
struct MatchTally {
  long matched = 0, hits_g = 0, hits_w = 0, nd = 0, nhg = 0, nhw = 0;
  std::vector<double> lead_g, lead_w, por_in, por_out, surv_in, surv_out;
  ResidueComparison mean_abs, abs_mean; // the two readings of Fig. 4.30
  template <class Provisional> void add(const Provisional& p) {
    ++matched;
    hits_g += p.hit_grain, hits_w += p.hit_weber;
    nd += p.null_draws, nhg += p.null_hits_grain, nhw += p.null_hits_weber;
    lead_g.push_back(p.lead_grain), lead_w.push_back(p.lead_weber);
    por_in.push_back(p.porosity_in), por_out.push_back(p.porosity_out);
    surv_in.push_back(p.survival_in), surv_out.push_back(p.survival_out);
    mean_abs.add(p.residue_weber, p.residue_bagi);
    abs_mean.add(p.residue_weber_net, p.residue_bagi_net);
  }
  double null_rate(long hits) const {
    return nd > 0 ? static_cast<double>(hits) / static_cast<double>(nd) : NAN;
  }
  // The precursor (against its null model, window in rearrangement times), residue, porosity
  // and survival entries of the summary.
  void put(nlohmann::json& s, double window) const {
    nlohmann::json pre;
    pre["window_rearrangement"] = window;
    pre["bursts"] = matched;
    pre["grain_averaged"] = rate(static_cast<double>(hits_g), static_cast<double>(matched));
    pre["weber"] = rate(static_cast<double>(hits_w), static_cast<double>(matched));
    pre["null_grain_averaged"] = rate(static_cast<double>(nhg), static_cast<double>(nd));
    pre["null_weber"] = rate(static_cast<double>(nhw), static_cast<double>(nd));
    pre["median_lead_grain_rearrangement"] = num(median(lead_g));
    pre["median_lead_weber_rearrangement"] = num(median(lead_w));
    s["precursor"] = pre;
    nlohmann::json res = mean_abs.json();
    // Fig. 4.30's "absolute mean residue" read as |mean over the inner loops| (signs cancel).
    res["abs_of_mean"] = abs_mean.json();
    s["residue"] = res;
    s["median_porosity_inner"] = num(median(por_in));
    s["median_porosity_outer"] = num(median(por_out));
    s["median_survival_L6plus_inner"] = num(median(surv_in));
    s["median_survival_L6plus_outer"] = num(median(surv_out));
  }
};

// Writes events.csv (Table 4.4's events); returns how many start in the rule's window.
long write_events(const std::string& path, const std::vector<analysis::KineticEvent>& events,
                  const analysis::BurstRule& rule) {
  std::vector<std::string> rows;
  long in_window = 0;
  for (const auto& e : events) {
    const bool w = e.start_loading >= rule.from && e.start_loading <= rule.to;
    in_window += w;
    io::Row r(kEventColumns);
    r["start_step"] = static_cast<double>(e.start_step);
    r["end_step"] = static_cast<double>(e.end_step);
    r["start_loading"] = e.start_loading;
    r["end_loading"] = e.end_loading;
    r["peak_loading"] = e.peak_loading;
    r["peak_energy"] = e.peak_energy;
    r["in_window"] = static_cast<double>(w);
    rows.push_back(fmt_row(r));
  }
  write_csv(path, io::csv_header(kEventColumns), rows);
  return in_window;
}

} // namespace

// The bursts detected again from DIR/meso_frames.bin on threshold(frame); frames: how many
// the file held (an IoError if not every analysed snapshot's).
std::vector<analysis::Burst>
MesoRecorder::redetect(const std::function<double(const analysis::HotFrame&)>& threshold,
                       long& frames) const {
  analysis::BurstDetector det(rule_, 0.0);
  std::vector<analysis::Burst> tracks;
  frames = 0;
  if (!headers_.empty())
    frames = io::RecordLog::read(dir_ + "/meso_frames.bin", [&](std::string&& bytes) {
      io::Archive ar(std::move(bytes));
      analysis::HotFrame f;
      ar(f);
      det.set_reach(rule_.reach * mean_diameter_);
      det.feed(f, threshold(f));
      for (auto& b : det.take_finished())
        tracks.push_back(std::move(b));
    });
  det.close();
  for (auto& b : det.take_finished())
    tracks.push_back(std::move(b));
  if (frames != static_cast<long>(headers_.size()))
    throw IoError("holds " + std::to_string(frames) + " frames where the run analysed " +
                      std::to_string(headers_.size()),
                  dir_ + "/meso_frames.bin");
  return tracks;
}

void MesoRecorder::final_catalogue() {
  const double ref = reference_grain_energy(headers_, rule_);
  auto threshold = [&](const analysis::HotFrame& f) {
    return rule_.k * (rule_.window ? ref : f.mean_ek);
  };
  long incomplete = 0;
  for (const auto& h : headers_)
    incomplete += h.floor > threshold(h) * (1 + 1e-12);
  if (incomplete > 0)
    std::fprintf(stderr,
                 "warning: Meso analysis: %ld frames kept only grains above the final "
                 "threshold, which the final catalogue may miss there (lower Frame floor)\n",
                 incomplete);

  // The second pass over the frames, by the same detector, on the final threshold.
  long frames = 0;
  const std::vector<analysis::Burst> tracks = redetect(threshold, frames);

  // Bursts, each with the in-situ burst it overlaps most in time (boxes overlapping).
  std::vector<std::string> rows;
  std::vector<double> grains, durations, energy;
  struct Kept {
    double energy;
    long id, prov;
    bool in_window;
  };
  std::vector<Kept> kept;
  long in_window = 0;
  MatchTally tally;
  const std::string empty_stats = std::string(kBurstStatColumns.size() - 1, ',');
  for (const auto& b : tracks) {
    if (!analysis::is_burst(b, rule_, static_cast<long>(grains_))) continue;
    const Provisional* best = nullptr;
    double overlap = 0;
    for (const auto& p : provisional_) {
      const double o = std::min(b.end_time, p.end_time) - std::max(b.onset_time, p.onset_time);
      const bool boxes =
          (b.lo.array() <= p.hi.array()).all() && (p.lo.array() <= b.hi.array()).all();
      if (boxes && o >= 0 && (!best || o > overlap)) best = &p, overlap = o;
    }
    const bool win = b.onset_loading >= rule_.from && b.onset_loading <= rule_.to;
    in_window += win;
    io::Row r = burst_row(b, win, grains_);
    std::string row = fmt_row(r);
    row += "," + (best ? std::to_string(best->id) : std::string()) + "," +
           (best ? best->stats : empty_stats);
    rows.push_back(row);
    grains.push_back(b.max_grains);
    durations.push_back(r["duration_rearrangement"]);
    energy.push_back(b.peak_energy);
    kept.push_back({b.peak_energy, b.id, best ? best->id : -1, win});
    if (best) tally.add(*best); // the statistics come from the matched provisional burst
  }
  write_csv(dir_ + "/bursts.csv",
            io::csv_header(kBurstColumns) + ",provisional_id," + io::csv_header(kBurstStatColumns),
            rows);
  write_csv(dir_ + "/bursts_w2.csv", io::csv_header(kBurstDetailColumns), w2_rows_);
  write_csv(dir_ + "/bursts_sliding_index.csv", io::csv_header(kBurstPdfColumns), pdf_rows_);

  // Table 4.4: runs of snapshots whose total kinetic energy exceeds k x its window mean.
  const double ev_threshold = rule_.k * ref * grains_;
  const auto events = analysis::kinetic_events(headers_, ev_threshold);
  const long ev_window = write_events(dir_ + "/events.csv", events, rule_);

  nlohmann::json& s = summary_;
  s = nlohmann::json::object();
  s["snapshots"] = rows_;
  s["frames"] = frames;
  s["reference"] = rule_.window ? "window" : "current";
  s["reference_window"] = {rule_.from, rule_.to};
  s["reference_grain_kinetic_energy"] = num(ref);           // Table 4.3, per grain
  s["reference_total_kinetic_energy"] = num(ref * grains_); // Table 4.3, total
  s["threshold_factor"] = rule_.k;
  s["frames_incomplete"] = incomplete;
  s["tracks"] = static_cast<long>(tracks.size());
  s["bursts"] = static_cast<long>(rows.size());
  s["bursts_in_window"] = in_window;
  s["min_grains"] = std::max(1.0, std::ceil(rule_.min_fraction * grains_));
  s["min_duration_rearrangement"] = rule_.min_duration;
  s["provisional_bursts"] = static_cast<long>(provisional_.size());
  s["matched_to_provisional"] = tally.matched;
  s["events"] = static_cast<long>(events.size()); // Table 4.4
  s["events_in_window"] = ev_window;
  s["event_threshold_total_kinetic_energy"] = num(ev_threshold);
  s["median_max_grains"] = num(median(grains));
  s["median_duration_rearrangement"] = num(median(durations));
  s["median_peak_energy"] = num(median(energy));
  tally.put(s, window_);

  // The detailed bursts: the largest in the window (the critical-state plateau), as the
  // thesis picks 3-4 there (§4.1.4).
  std::sort(kept.begin(), kept.end(),
            [](const Kept& a, const Kept& b) { return a.energy > b.energy; });
  std::vector<long> detail;
  for (const auto& k : kept)
    if (detail.size() < details_ && k.prov >= 0 && (k.in_window || !rule_.window))
      detail.push_back(k.prov);
  s["detailed_bursts"] = detail;
  io::write_atomically(dir_ + "/bursts_summary.json", s.dump(2) + "\n");
  std::fprintf(stderr,
               "meso-analysis: %ld snapshots; reference %.3g J per grain; %zu bursts (of %zu "
               "tracks) and %zu events (Table 4.4); W2 precursor in %ld (grain-averaged) and %ld "
               "(Weber) of %ld against null rates %.2f and %.2f\n",
               rows_, ref, rows.size(), tracks.size(), events.size(), tally.hits_g, tally.hits_w,
               tally.matched, tally.null_rate(tally.nhg), tally.null_rate(tally.nhw));
  if (plots_ && !detail.empty()) draw_detailed_bursts(detail);
}

// The figures of the detailed bursts, from bursts_w2.csv and bursts_sliding_index.csv.
void MesoRecorder::draw_detailed_bursts(const std::vector<long>& detail) const {
  // The tilt's bursts take the numbers of chapter 5 where the thesis shows the same plot there
  // (deep burst; the shallow one's number in the title).
  auto fig = [&](const char* ch4, const char* ch5) { return tilt_figures_ && ch5 ? ch5 : ch4; };
  auto cite = [&](const char* ch4, const char* ch5) {
    return std::string(" (thesis Fig. ") + (tilt_figures_ && ch5 ? ch5 : ch4) + ")";
  };
  std::vector<PlotSpec> specs;
  for (long id : detail) {
    const std::string b = "_burst_" + std::to_string(id) + ".png",
                      t = " (burst " + std::to_string(id) + ")";
    const double v = static_cast<double>(id);
    specs.push_back({"fig_4_26" + b,
                     "Weighted grain-averaged W2, inner and outer" + t + cite("4.26", nullptr),
                     "time",
                     {"W2_grain_inner", "W2_grain_outer"},
                     "time [s]",
                     "W2 [Pa]",
                     "burst",
                     v});
    specs.push_back({std::string(fig("fig_4_29", "fig_5_30")) + b,
                     "Weighted Bagi and Weber W2, inner" + t + cite("4.29", "5.30, 5.33"),
                     "time",
                     {"W2_bagi_inner", "W2_weber_inner", "W2_weber_struct_inner"},
                     "time [s]",
                     "W2 [Pa]",
                     "burst",
                     v});
    specs.push_back({"fig_4_30" + b,
                     "Mean |residue| (3.23), inner" + t + cite("4.30", nullptr),
                     "time",
                     {"residue_weber_inner", "residue_bagi_inner"},
                     "time [s]",
                     "residue [J]",
                     "burst",
                     v});
    specs.push_back({"fig_4_18" + b,
                     "Porosity (4.3), inner and outer" + t + cite("4.18", nullptr),
                     "time",
                     {"porosity_inner", "porosity_outer"},
                     "time [s]",
                     "porosity [-]",
                     "burst",
                     v});
    specs.push_back({"fig_4_19" + b,
                     "Loop density, inner and outer" + t + cite("4.19", nullptr),
                     "time",
                     {"loop_density_inner", "loop_density_outer"},
                     "time [s]",
                     "loops per m^2",
                     "burst",
                     v});
    specs.push_back({std::string(fig("fig_4_23", "fig_5_29")) + b,
                     "Surviving rates (2.34), inner and outer" + t + cite("4.23", "5.29, 5.32c-d"),
                     "time",
                     {"survival_L3_inner", "survival_L6plus_inner", "survival_L3_outer",
                      "survival_L6plus_outer"},
                     "time [s]",
                     "surviving rate [-]",
                     "burst",
                     v});
    specs.push_back(
        {std::string(fig("fig_4_21", "fig_5_28a")) + b,
         "Relative variation of the loops per order, inner" + t + cite("4.21", "5.28a, 5.32a"),
         "time",
         {"relative_L3_inner", "relative_L4_inner", "relative_L5_inner", "relative_L6plus_inner"},
         "time [s]",
         "(N - N0) / N0 [-]",
         "burst",
         v});
    specs.push_back(
        {std::string(fig("fig_4_22", "fig_5_28b")) + b,
         "Relative variation of the loops per order, outer" + t + cite("4.22", "5.28b, 5.32b"),
         "time",
         {"relative_L3_outer", "relative_L4_outer", "relative_L5_outer", "relative_L6plus_outer"},
         "time [s]",
         "(N - N0) / N0 [-]",
         "burst",
         v});
    specs.push_back({"fig_5_26" + b,
                     "Kinetic energy per grain, inner and outer" + t + cite("5.26", nullptr),
                     "time",
                     {"kinetic_per_grain_inner", "kinetic_per_grain_outer"},
                     "time [s]",
                     "kinetic energy [J]",
                     "burst",
                     v});
  }
  draw_plots(dir_, dir_ + "/bursts_w2.csv", kBurstDetailColumns, specs, "bursts_plots.gp");
  std::vector<PlotSpec> pdfs;
  for (long id : detail) {
    const std::string b = "_burst_" + std::to_string(id) + ".png",
                      t = " (burst " + std::to_string(id) + ")";
    pdfs.push_back(
        {std::string(fig("fig_4_17", "fig_5_27")) + b,
         "Sliding index PDF before and after, inner and outer" + t + cite("4.17", "5.27, 5.31"),
         "bin_mid",
         {"inner_before", "outer_before", "inner_after", "outer_after"},
         "sliding index I_p [-]",
         "probability density [-]",
         "burst",
         static_cast<double>(id)});
  }
  draw_plots(dir_, dir_ + "/bursts_sliding_index.csv", kBurstPdfColumns, pdfs,
             "bursts_pdf_plots.gp");
}

} // namespace mesogran::app
