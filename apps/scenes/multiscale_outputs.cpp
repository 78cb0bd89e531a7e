#include "apps/scenes/multiscale_outputs.hpp"

#include <deal.II/base/data_out_base.h>

#include <sstream>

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
const std::vector<std::string> kGaussColumns = {
    "sigma_xx",     "sigma_yy", "sigma_xy",      "eps_xx",        "eps_yy",
    "eps_xy",       "W2_macro", "W2_meso_grain", "W2_meso_weber", "W2_meso_weber_struct",
    "kinetic",      "bursts",   "loops_L3",      "loops_L4",      "loops_L5",
    "loops_L6plus", "rattlers", "rev_seconds",   "rank"};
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
    r["W2_meso_grain"] = m.w2_grain;
    r["W2_meso_weber"] = m.w2_weber;
    r["W2_meso_weber_struct"] = m.w2_weber_struct;
    r["kinetic"] = m.kinetic;
    r["bursts"] = static_cast<double>(m.bursts);
    r["loops_L3"] = m.loop_fraction[0];
    r["loops_L4"] = m.loop_fraction[1];
    r["loops_L5"] = m.loop_fraction[2];
    r["loops_L6plus"] = m.loop_fraction[3];
    r["rattlers"] = static_cast<double>(m.rattlers);
    r["rev_seconds"] = law.cost()[k];
    r["rank"] = static_cast<double>(rank);
    const std::vector<double>& v = r.values();
    for (std::size_t c = 0; c < v.size(); ++c)
      out.fields[c].second.push_back(v[c]);
  }
  return out;
}

W2Sums W2Record::add_step(const coupling::RevLaw& law, double level) {
  const auto& keys = law.keys();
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
    sum.kinetic += m.kinetic;
    sum.loops_L3 += m.loop_fraction[0] * jxw, sum.loops_L4 += m.loop_fraction[1] * jxw;
    sum.loops_L5 += m.loop_fraction[2] * jxw, sum.loops_L6plus += m.loop_fraction[3] * jxw;
    sum.bursts += static_cast<double>(m.bursts);
    sum.dem_steps += static_cast<double>(last[k].dem_steps);
    sum.not_steady += last[k].steady ? 0 : 1;
    // (2.2) per unit REV volume: dt^2 Ec'' = 2 (Ec(t+dt) - Ec(t)) - 2 Ec' dt, with Ec' dt from
    // the previous step's change; NaN until two steps are known.
    const double dek = m.kinetic - m.kinetic_start;
    const double term = std::isnan(dek_prev_[k]) ? std::nan("") : 2 * dek - 2 * dek_prev_[k];
    dek_prev_[k] = dek;
    if (std::isfinite(term)) {
      sum.kinetic_term += term / volume_ * jxw;
      if (meso_) {
        gap.push_back(last[k].w2_macro - m.w2_grain);
        kinetic_term.push_back(term / volume_);
      }
    }
    if (meso_) {
      macro.push_back(last[k].w2_macro);
      meso.push_back(m.w2_grain);
    }
    const auto mark = [&](Vanish& v, double value) {
      if (std::isnan(v.level) && value <= 0) v.level = level, v.where = keys[k].position;
    };
    if (last[k].increment.norm() > 0) mark(first_macro, last[k].w2_macro); // (not a still point)
    if (meso_) {
      mark(first_meso_grain, m.w2_grain);
      mark(first_meso_weber, m.w2_weber);
    }
  }
  return sum;
}

} // namespace mesogran::app
