// Internal to the meso recorder's two files (meso_run.cpp: sampling, bursts and meso.csv;
// meso_outputs.cpp: loop fields, maps, lifespans, time lapses): the snapshot record a burst's
// statistics and time lapses read, and small formatting helpers.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/evolution.hpp"
#include "apps/scenes/meso_run.hpp"

namespace mesogran::app {

// One CSV row of values, 10 significant digits.
inline std::string fmt_row(const std::vector<double>& v) {
  std::ostringstream s;
  s.precision(10);
  for (std::size_t k = 0; k < v.size(); ++k)
    s << (k ? "," : "") << v[k];
  return s.str();
}

// One CSV row of a named row's values (throws for a column left unset).
inline std::string fmt_row(const io::Row& r) {
  return fmt_row(r.values());
}

// Writes header and rows to path atomically.
inline void write_csv(const std::string& path, const std::string& header,
                      const std::vector<std::string>& rows) {
  std::ostringstream s;
  s << header << "\n";
  for (const auto& r : rows)
    s << r << "\n";
  io::write_atomically(path, s.str());
}

// meso.csv: one row per analysed snapshot (docs/meso.md lists what each column is).
inline const std::vector<std::string> kMesoColumns = {"step",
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
                                                      "gain_rattlers",
                                                      "W2_weber_struct",
                                                      "W2_bagi_struct",
                                                      "W2_macro_normalised",
                                                      "W2_grain_normalised",
                                                      "W2_weber_normalised",
                                                      "W2_bagi_normalised",
                                                      "rearrangement_time",
                                                      "kinetic_total",
                                                      "L3_percent",
                                                      "L4_percent",
                                                      "L5_percent",
                                                      "L6plus_percent",
                                                      "sigma_macro_xx",
                                                      "sigma_macro_yy",
                                                      "sigma_macro_xy",
                                                      "sigma_grain_xx",
                                                      "sigma_grain_yy",
                                                      "sigma_grain_xy",
                                                      "sigma_weber_xx",
                                                      "sigma_weber_yy",
                                                      "sigma_weber_xy",
                                                      "sigma_bagi_xx",
                                                      "sigma_bagi_yy",
                                                      "sigma_bagi_xy",
                                                      "sigma_weber_struct_xx",
                                                      "sigma_weber_struct_yy",
                                                      "sigma_weber_struct_xy",
                                                      "sigma_bagi_struct_xx",
                                                      "sigma_bagi_struct_yy",
                                                      "sigma_bagi_struct_xy"};

// The names of analysis::MesoKind in column names (L3, L4, L5, L6+ first, then rattlers).
inline const char* const kKindNames[analysis::kMesoKinds] = {"L3", "L4", "L5", "L6plus",
                                                             "rattlers"};

// bursts.csv: a burst of the final catalogue, then "provisional_id" and the statistics of the
// in-situ burst it matched (kBurstStatColumns; empty fields when none).
inline const std::vector<std::string> kBurstColumns = {"id",
                                                       "onset_step",
                                                       "onset_time",
                                                       "onset_loading",
                                                       "peak_time",
                                                       "peak_loading",
                                                       "end_time",
                                                       "end_loading",
                                                       "duration",
                                                       "duration_rearrangement",
                                                       "peak_energy",
                                                       "max_grains",
                                                       "grain_fraction",
                                                       "centroid_x_onset",
                                                       "centroid_y_onset",
                                                       "centroid_x_end",
                                                       "centroid_y_end",
                                                       "centroid_path_length",
                                                       "in_window"};
inline const std::vector<std::string> kBurstStatColumns = {"inner_x0",
                                                           "inner_x1",
                                                           "inner_y0",
                                                           "inner_y1",
                                                           "porosity_inner",
                                                           "porosity_outer",
                                                           "loop_density_inner",
                                                           "loop_density_outer",
                                                           "sliding_ge_0.9_inner_before",
                                                           "sliding_ge_0.9_outer_before",
                                                           "sliding_ge_0.9_inner_after",
                                                           "sliding_ge_0.9_outer_after",
                                                           "survival_L3_inner",
                                                           "survival_L4_inner",
                                                           "survival_L5_inner",
                                                           "survival_L6plus_inner",
                                                           "survival_L3_outer",
                                                           "survival_L4_outer",
                                                           "survival_L5_outer",
                                                           "survival_L6plus_outer",
                                                           "W2_grain_inner_min_before",
                                                           "W2_weber_inner_min_before",
                                                           "precursor_grain",
                                                           "lead_grain",
                                                           "precursor_weber",
                                                           "lead_weber",
                                                           "residue_weber_inner",
                                                           "residue_bagi_inner"};
// bursts_w2.csv: one row per snapshot of a detailed burst, the inner and outer domains.
inline const std::vector<std::string> kBurstDetailColumns = {"burst",
                                                             "step",
                                                             "time",
                                                             "loading",
                                                             "W2_grain_inner",
                                                             "W2_weber_inner",
                                                             "W2_weber_struct_inner",
                                                             "W2_bagi_inner",
                                                             "residue_weber_inner",
                                                             "residue_bagi_inner",
                                                             "kinetic_per_grain_inner",
                                                             "porosity_inner",
                                                             "loop_density_inner",
                                                             "sliding_ge_0.9_inner",
                                                             "W2_grain_outer",
                                                             "W2_weber_outer",
                                                             "W2_weber_struct_outer",
                                                             "W2_bagi_outer",
                                                             "residue_weber_outer",
                                                             "residue_bagi_outer",
                                                             "kinetic_per_grain_outer",
                                                             "porosity_outer",
                                                             "loop_density_outer",
                                                             "sliding_ge_0.9_outer",
                                                             "survival_L3_inner",
                                                             "survival_L4_inner",
                                                             "survival_L5_inner",
                                                             "survival_L6plus_inner",
                                                             "survival_L3_outer",
                                                             "survival_L4_outer",
                                                             "survival_L5_outer",
                                                             "survival_L6plus_outer",
                                                             "relative_L3_inner",
                                                             "relative_L4_inner",
                                                             "relative_L5_inner",
                                                             "relative_L6plus_inner",
                                                             "relative_L3_outer",
                                                             "relative_L4_outer",
                                                             "relative_L5_outer",
                                                             "relative_L6plus_outer"};
// bursts_sliding_index.csv: the sliding-index densities of a burst's domains, one bin a row.
inline const std::vector<std::string> kBurstPdfColumns = {
    "burst", "bin_start", "bin_mid", "inner_before", "outer_before", "inner_after", "outer_after"};

// Median of the finite values (NaN if none).
inline double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

using analysis::deviator;

// A JSON number, or null when not finite.
inline nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

} // namespace mesogran::app
