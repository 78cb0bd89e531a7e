#include "apps/scenes/multiscale_outputs.hpp"

#include <deal.II/base/data_out_base.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <map>
#include <sstream>

#include "coupling/rev.hpp"
#include "coupling/rev_library.hpp"

#include "dem/io/output.hpp"

namespace mesogran::app {

// Pearson correlation of two samples (NaN when either is constant).
double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  if (a.size() < 2) return std::nan("");
  double ma = 0, mb = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    ma += a[k] / n, mb += b[k] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    sab += (a[k] - ma) * (b[k] - mb), saa += (a[k] - ma) * (a[k] - ma),
        sbb += (b[k] - mb) * (b[k] - mb);
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : std::nan("");
}

IndependentCorrelation within_step_correlation(const std::vector<double>& a,
                                               const std::vector<double>& b,
                                               const std::vector<double>& step,
                                               const std::vector<double>& sample) {
  // (step, sample) -> sums of a, b and the count
  std::map<std::pair<double, double>, std::array<double, 3>> cells;
  for (std::size_t k = 0; k < a.size(); ++k) {
    auto& c = cells[{step[k], sample[k]}];
    c[0] += a[k], c[1] += b[k], c[2] += 1;
  }
  std::map<double, std::vector<std::pair<double, double>>> by_step;
  for (const auto& [key, c] : cells)
    by_step[key.first].emplace_back(c[0] / c[2], c[1] / c[2]);
  std::vector<double> da, db;
  for (const auto& [s, v] : by_step) {
    if (v.size() < 2) continue;
    double ma = 0, mb = 0;
    for (const auto& [x, y] : v)
      ma += x / static_cast<double>(v.size()), mb += y / static_cast<double>(v.size());
    for (const auto& [x, y] : v)
      da.push_back(x - ma), db.push_back(y - mb);
  }
  IndependentCorrelation out;
  out.values = da.size();
  if (da.size() >= 3) out.r = correlation(da, db);
  return out;
}

// One piece of the Gauss-point fields: deal.II's VTU writer on 0-dimensional patches, one
// vertex per point (as Particles::DataOut does).
void write_gauss_piece(const std::string& path, const std::vector<dealii::Point<2>>& x,
                       const std::vector<std::pair<std::string, std::vector<double>>>& fields) {
  std::vector<dealii::DataOutBase::Patch<0, 2>> patches(x.size());
  std::vector<std::string> names;
  for (const auto& f : fields)
    names.push_back(f.first);
  for (std::size_t k = 0; k < x.size(); ++k) {
    patches[k].vertices[0] = x[k];
    patches[k].patch_index = static_cast<unsigned>(k);
    patches[k].data.reinit(fields.size(), 1);
    for (std::size_t c = 0; c < fields.size(); ++c)
      patches[k].data(c, 0) = static_cast<float>(fields[c].second[k]);
  }
  std::ostringstream o;
  dealii::DataOutBase::write_vtu(patches, names, {}, dealii::DataOutBase::VtkFlags(), o);
  io::write_atomically(path, o.str());
}

// The parallel record naming every rank's piece.
void write_gauss_record(const std::string& path, const std::vector<std::string>& pieces,
                        const std::vector<std::string>& names) {
  std::ostringstream o;
  dealii::DataOutBase::write_pvtu_record(o, pieces, names, {}, dealii::DataOutBase::VtkFlags());
  io::write_atomically(path, o.str());
}

namespace {
const std::vector<std::string> kGaussColumns = {"sigma_xx",
                                                "sigma_yy",
                                                "sigma_xy",
                                                "eps_xx",
                                                "eps_yy",
                                                "eps_xy",
                                                "W2_macro",
                                                "W2_macro_normalised",
                                                "W2_meso_grain",
                                                "W2_meso_weber",
                                                "W2_meso_weber_struct",
                                                "kinetic",
                                                "bursts",
                                                "loops_L3",
                                                "loops_L4",
                                                "loops_L5",
                                                "loops_L6plus",
                                                "rattlers",
                                                "rev_seconds",
                                                "rank",
                                                "rev_sample",
                                                "W2_meso_weber_normalised"};
} // namespace

GaussFields gauss_fields(const coupling::RevLaw& law, bool kinetic, unsigned rank) {
  const auto& keys = law.keys();
  const auto& last = law.last_step();
  GaussFields out;
  // Every rank names the same fields, points or not (the parallel record lists them once).
  for (const std::string& n : kGaussColumns)
    out.fields.emplace_back(n, std::vector<double>());
  for (std::size_t k = 0; k < keys.size(); ++k) {
    out.x.push_back(keys[k].position);
    const coupling::Matrix2 s = law.committed()[k].stress(kinetic);
    const fem::Tensor2& e = law.strain()[k];
    const coupling::RevMeso& m = last[k].meso;
    io::Row r(kGaussColumns);
    r["sigma_xx"] = s(0, 0);
    r["sigma_yy"] = s(1, 1);
    r["sigma_xy"] = s(0, 1);
    r["eps_xx"] = e[0][0];
    r["eps_yy"] = e[1][1];
    r["eps_xy"] = e[0][1];
    r["W2_macro"] = last[k].w2_macro;
    r["W2_macro_normalised"] = last[k].w2_normalised;
    r["W2_meso_grain"] = m.w2_grain;
    r["W2_meso_weber"] = m.w2_weber;
    r["W2_meso_weber_struct"] = m.w2_weber_struct;
    r["W2_meso_weber_normalised"] = m.w2_weber / last[k].w2_scale; // NaN for a zero increment
    r["kinetic"] = m.kinetic;
    r["bursts"] = static_cast<double>(m.bursts);
    r["loops_L3"] = m.loop_fraction[0];
    r["loops_L4"] = m.loop_fraction[1];
    r["loops_L5"] = m.loop_fraction[2];
    r["loops_L6plus"] = m.loop_fraction[3];
    r["rattlers"] = static_cast<double>(m.rattlers);
    r["rev_seconds"] = law.cost()[k];
    r["rank"] = static_cast<double>(rank);
    r["rev_sample"] = static_cast<double>(law.sample_index()[k]);
    const std::vector<double>& v = r.values();
    for (std::size_t c = 0; c < v.size(); ++c)
      out.fields[c].second.push_back(v[c]);
  }
  return out;
}

void W2Sums::sum_over_ranks(MPI_Comm comm) {
  std::vector<double> packed;
  each([&](double& v) { packed.push_back(v); });
  dealii::Utilities::MPI::sum(dealii::ArrayView<const double>(packed.data(), packed.size()), comm,
                              dealii::ArrayView<double>(packed.data(), packed.size()));
  std::size_t i = 0;
  each([&](double& v) { v = packed[i++]; });
  pressure_ratio_min = dealii::Utilities::MPI::min(pressure_ratio_min, comm);
  pressure_ratio_max = dealii::Utilities::MPI::max(pressure_ratio_max, comm);
  w2_normalised_min = dealii::Utilities::MPI::min(w2_normalised_min, comm);
  w2_weber_normalised_min = dealii::Utilities::MPI::min(w2_weber_normalised_min, comm);
}

// Warns each time more REVs than at the last warning have left their pressure range.
void warn_pressure(const W2Sums& sums, long steps, std::size_t points, double range,
                   double& warned) {
  if (sums.pressure_outside > warned)
    std::fprintf(stderr,
                 "warning: step %ld: %.0f of %zu REVs at a mean pressure outside [p0 / %g, %g p0] "
                 "of their preparation (p / p0 from %.3g to %.3g); they answer far from the "
                 "state they were prepared in (REV/Pressure range)\n",
                 steps, sums.pressure_outside, points, range, range, sums.pressure_ratio_min,
                 sums.pressure_ratio_max);
  warned = std::max(warned, sums.pressure_outside);
}

W2Sums W2Record::add_step(const coupling::RevLaw& law, double level, long step, bool loading) {
  const auto& keys = law.current_keys(); // Cauchy stress: the moved areas (updated Lagrangian)
  const auto& last = law.last_step();
  W2Sums sum;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    const double jxw = keys[k].jxw;
    const coupling::Matrix2 s = law.committed()[k].stress(kinetic_);
    const coupling::RevMeso& m = last[k].meso;
    sum.area += jxw;
    sum.sigma_xx += s(0, 0) * jxw, sum.sigma_yy += s(1, 1) * jxw, sum.sigma_xy += s(0, 1) * jxw;
    sum.eps_xx += law.strain()[k][0][0] * jxw, sum.eps_yy += law.strain()[k][1][1] * jxw;
    sum.w2_macro += last[k].w2_macro * jxw;
    if (last[k].w2_macro <= 0 && last[k].increment.norm() > 0) sum.w2_macro_negative_area += jxw;
    sum.w2_grain += m.w2_grain * jxw, sum.w2_weber += m.w2_weber * jxw;
    if (m.w2_grain <= 0) sum.w2_grain_negative_area += jxw;
    if (meso_ && m.w2_weber <= 0) sum.w2_weber_negative_area += jxw;
    if (meso_ && std::isfinite(last[k].w2_scale)) {
      const double w = m.w2_weber / last[k].w2_scale;
      sum.w2_weber_normalised += w * jxw, sum.w2_weber_normalised_area += jxw;
      sum.w2_weber_normalised_min = std::min(sum.w2_weber_normalised_min, w);
    }
    sum.kinetic += m.kinetic;
    sum.loops_L3 += m.loop_fraction[0] * jxw, sum.loops_L4 += m.loop_fraction[1] * jxw;
    sum.loops_L5 += m.loop_fraction[2] * jxw, sum.loops_L6plus += m.loop_fraction[3] * jxw;
    sum.bursts += static_cast<double>(m.bursts);
    sum.dem_steps += static_cast<double>(last[k].dem_steps);
    sum.not_steady += last[k].steady ? 0 : 1;
    // Against the point's own sample at rest (tension positive: p = -(sxx + syy) / 2).
    const double ratio = coupling::pressure_p(s) / law.preparation_pressure(k);
    sum.pressure_ratio_min = std::min(sum.pressure_ratio_min, ratio);
    sum.pressure_ratio_max = std::max(sum.pressure_ratio_max, ratio);
    if (!(ratio >= 1 / range_ && ratio <= range_)) sum.pressure_outside += 1;
    if (std::isfinite(last[k].w2_normalised)) {
      sum.w2_normalised += last[k].w2_normalised * jxw, sum.w2_normalised_area += jxw;
      sum.w2_normalised_min = std::min(sum.w2_normalised_min, last[k].w2_normalised);
    }
    // (2.2) per unit REV volume: dt^2 Ec'' = 2 (Ec(t+dt) - Ec(t)) - 2 Ec' dt, with Ec' dt from
    // the previous step's change; NaN until two steps are known.
    const double dek = m.kinetic - m.kinetic_start;
    const double term = std::isnan(dek_prev_[k]) ? std::nan("") : 2 * dek - 2 * dek_prev_[k];
    dek_prev_[k] = dek;
    if (std::isfinite(term)) {
      sum.kinetic_term += term / law.initial_volume(k) * jxw;
      if (meso_) {
        gap.push_back(last[k].w2_macro - m.w2_grain);
        kinetic_term.push_back(term / law.initial_volume(k));
      }
    }
    if (meso_) {
      macro.push_back(last[k].w2_macro);
      meso.push_back(m.w2_grain);
      step_of.push_back(level);
      sample_of.push_back(static_cast<double>(law.sample_index()[k]));
    }
    const auto mark = [&](Vanish& v, double value) {
      if (loading && v.step == 0 && value <= 0)
        v.level = level, v.step = step, v.where = keys[k].position;
    };
    if (last[k].increment.norm() > 0) mark(first_macro, last[k].w2_macro); // (not a still point)
    if (meso_) {
      mark(first_meso_grain, m.w2_grain);
      mark(first_meso_weber, m.w2_weber);
    }
  }
  return sum;
}

const std::vector<std::string> kMultiscaleColumns{"step",
                                                  "load",
                                                  "iterations",
                                                  "residual",
                                                  "sigma_xx",
                                                  "sigma_yy",
                                                  "sigma_xy",
                                                  "eps_xx",
                                                  "eps_yy",
                                                  "W2_macro",
                                                  "W2_macro_negative_fraction",
                                                  "W2_macro_normalised",
                                                  "W2_macro_normalised_min",
                                                  "W2_meso_grain",
                                                  "W2_meso_weber",
                                                  "W2_meso_negative_fraction",
                                                  "kinetic",
                                                  "kinetic_term",
                                                  "bursts",
                                                  "loops_L3",
                                                  "loops_L4",
                                                  "loops_L5",
                                                  "loops_L6plus",
                                                  "rev_calls",
                                                  "rev_dem_steps",
                                                  "rev_seconds",
                                                  "ms_per_rev_call",
                                                  "step_seconds",
                                                  "not_steady",
                                                  "cuts",
                                                  "ux_control",
                                                  "uy_control",
                                                  "rev_pressure_outside",
                                                  "rev_pressure_ratio_min",
                                                  "rev_pressure_ratio_max",
                                                  "W2_meso_weber_normalised",
                                                  "W2_meso_weber_normalised_min",
                                                  "W2_meso_weber_negative_fraction",
                                                  "newton_noise",
                                                  "at_noise_floor",
                                                  "q",
                                                  "envelope_sigma_xx",
                                                  "envelope_sigma_yy",
                                                  "envelope_sigma_xy",
                                                  "envelope_q",
                                                  "envelope_q_sd",
                                                  "envelope_q_min",
                                                  "envelope_q_max",
                                                  "envelope_p",
                                                  "envelope_p_sd",
                                                  "envelope_calls",
                                                  "envelope_unmet"};

// The timeseries row of committed step steps at loading level: means over the area of the
// rank-summed sums, the REV cost (calls, secs) and the control point's displacement.
io::Row step_row(long steps, double level, const fem::StepReport& r, const W2Sums& sums, long calls,
                 double secs, double step_seconds, long cuts, const fem::Vec2& u_control) {
  const double area = sums.area;
  io::Row row(kMultiscaleColumns);
  row["step"] = double(steps);
  row["load"] = level;
  row["iterations"] = double(r.iterations);
  row["residual"] = r.residual;
  row["sigma_xx"] = sums.sigma_xx / area;
  row["sigma_yy"] = sums.sigma_yy / area;
  row["sigma_xy"] = sums.sigma_xy / area;
  row["eps_xx"] = sums.eps_xx / area;
  row["eps_yy"] = sums.eps_yy / area;
  row["W2_macro"] = sums.w2_macro / area;
  row["W2_macro_negative_fraction"] = sums.w2_macro_negative_area / area;
  row["W2_macro_normalised"] =
      sums.w2_normalised_area > 0 ? sums.w2_normalised / sums.w2_normalised_area : std::nan("");
  row["W2_macro_normalised_min"] =
      sums.w2_normalised_area > 0 ? sums.w2_normalised_min : std::nan("");
  row["W2_meso_grain"] = sums.w2_grain / area;
  row["W2_meso_weber"] = sums.w2_weber / area;
  row["W2_meso_negative_fraction"] = sums.w2_grain_negative_area / area;
  row["W2_meso_weber_normalised"] = sums.w2_weber_normalised_area > 0
                                        ? sums.w2_weber_normalised / sums.w2_weber_normalised_area
                                        : std::nan("");
  row["W2_meso_weber_normalised_min"] =
      sums.w2_weber_normalised_area > 0 ? sums.w2_weber_normalised_min : std::nan("");
  row["W2_meso_weber_negative_fraction"] = sums.w2_weber_negative_area / area;
  row["newton_noise"] = r.noise;
  row["at_noise_floor"] = r.at_noise_floor ? 1.0 : 0.0;
  row["kinetic"] = sums.kinetic;
  row["kinetic_term"] = sums.kinetic_term / area;
  row["bursts"] = sums.bursts;
  row["loops_L3"] = sums.loops_L3 / area;
  row["loops_L4"] = sums.loops_L4 / area;
  row["loops_L5"] = sums.loops_L5 / area;
  row["loops_L6plus"] = sums.loops_L6plus / area;
  row["rev_calls"] = double(calls);
  row["rev_dem_steps"] = sums.dem_steps;
  row["rev_seconds"] = secs;
  row["ms_per_rev_call"] = calls > 0 ? 1e3 * secs / double(calls) : 0.0;
  row["step_seconds"] = step_seconds;
  row["not_steady"] = sums.not_steady;
  row["cuts"] = double(cuts);
  row["ux_control"] = u_control[0];
  row["uy_control"] = u_control[1];
  row["rev_pressure_outside"] = sums.pressure_outside;
  row["rev_pressure_ratio_min"] = sums.pressure_ratio_min;
  row["rev_pressure_ratio_max"] = sums.pressure_ratio_max;
  coupling::Matrix2 mean;
  mean << sums.sigma_xx / area, sums.sigma_xy / area, sums.sigma_xy / area, sums.sigma_yy / area;
  row["q"] = coupling::deviator_q(mean);
  return row;
}

nlohmann::json W2Record::first_vanish(MPI_Comm comm) const {
  const auto one = [&](const Vanish& v) {
    // The earliest step over ranks (not the lowest load: past a peak the load falls).
    const double at = v.step > 0 ? static_cast<double>(v.step) : 1e300;
    const auto m = dealii::Utilities::MPI::min_max_avg(at, comm);
    std::vector<double> x{v.level, v.where[0], v.where[1]};
    x = dealii::Utilities::MPI::broadcast(comm, x, m.min_index);
    nlohmann::json j;
    const bool found = m.min < 1e299;
    j["load"] = found ? nlohmann::json(x[0]) : nlohmann::json();
    j["step"] = found ? nlohmann::json(std::lround(m.min)) : nlohmann::json();
    j["point"] = found ? nlohmann::json({x[1], x[2]}) : nlohmann::json();
    return j;
  };
  nlohmann::json j;
  j["macro"] = one(first_macro);
  j["meso_grain"] = one(first_meso_grain);
  j["meso_weber"] = one(first_meso_weber);
  return j;
}

void W2Record::restore(const nlohmann::json& first) {
  const auto one = [&](Vanish& v, const nlohmann::json& j) {
    if (!j.contains("step") || !j["step"].is_number()) return;
    v.level = j["load"].get<double>(), v.step = j["step"].get<long>();
    v.where = dealii::Point<2>(j["point"].at(0).get<double>(), j["point"].at(1).get<double>());
  };
  one(first_macro, first.at("macro"));
  one(first_meso_grain, first.at("meso_grain"));
  one(first_meso_weber, first.at("meso_weber"));
}

} // namespace mesogran::app
