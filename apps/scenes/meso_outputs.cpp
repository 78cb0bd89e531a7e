#include "apps/scenes/meso_run.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "analysis/grain_stress.hpp"
#include "analysis/meso_map.hpp"
#include "apps/plots.hpp"
#include "apps/scenes/meso_detail.hpp"

// The recorder's spatial outputs: loop polygons with their fields, the maps (4.1, 4.2), the
// per-loop W2 maps, the lifespan tables and the burst time lapses.
namespace mesogran::app {

void MesoRecorder::write_loop_fields(const analysis::MesoState& a,
                                     const analysis::MesoIncrement& inc) {
  const bool field = fields_ && (rows_ - 1) % field_interval_ == 0;
  const bool w2_map =
      plots_ && next_w2_map_ < w2_maps_.size() && a.loading >= w2_maps_[next_w2_map_];
  if (!field && !w2_map) return;
  const auto& m = a.m;
  const auto& L = a.loops;
  const std::size_t nl = m.size();
  std::vector<io::NamedField> f;
  auto add = [&](const char* name, auto value) {
    std::vector<double> v(nl);
    for (std::size_t l = 0; l < nl; ++l)
      v[l] = value(l);
    f.emplace_back(name, std::move(v));
  };
  add("order", [&](std::size_t l) { return static_cast<double>(L.loops[l].order); });
  add("area", [&](std::size_t l) { return m.area[l]; });
  add("porosity_real", [&](std::size_t l) { return m.porosity_real[l]; });
  add("porosity_effective", [&](std::size_t l) { return m.porosity_eff[l]; });
  add("kinetic_partition", [&](std::size_t l) { return m.ek_part_eff[l]; });
  add("elastic_partition", [&](std::size_t l) { return m.ee_part[l]; });
  add("plastic_partition", [&](std::size_t l) { return m.dp_part[l]; });
  add("p_grain_avg", [&](std::size_t l) { return analysis::invariants(m.sigma_grain[l]).p; });
  add("q_grain_avg", [&](std::size_t l) { return analysis::invariants(m.sigma_grain[l]).q; });
  add("W2_grain_avg", [&](std::size_t l) { return inc.w2_grain[l]; });
  add("W2_weber", [&](std::size_t l) { return inc.w2_weber[l]; });
  add("W2_bagi", [&](std::size_t l) { return inc.w2_bagi[l]; });
  add("W2_grain_avg_normalised", [&](std::size_t l) { // W2 / (|dsigma| |deps|)
    const double d = inc.dsig_grain[l].norm() * inc.deps[l].norm();
    return d > 0 ? inc.w2_grain[l] / d : 0.0;
  });
  add("residue_weber", [&](std::size_t l) { return inc.residue_weber[l]; });
  add("deviatoric_strain_increment", [&](std::size_t l) { return deviator(inc.deps[l]); });
  add("age", [&](std::size_t l) { return a.loading - life_->birth(L.loops[l].key); });
  const io::PolygonMesh mesh{L.vertex_first, L.vx.data(), L.vy.data()};
  if (field) fields_->write(a.time, a.loading, mesh, f);
  if (w2_map) {
    for (const char* which : {"W2_grain_avg", "W2_weber"}) {
      const auto it =
          std::find_if(f.begin(), f.end(), [&](const auto& x) { return x.first == which; });
      std::ostringstream png, title;
      png << "meso_map_" << which << "_" << next_w2_map_ + 1 << ".png";
      title << which << " per loop at loading " << a.loading << " (thesis Figs. 4.25, 4.27)";
      draw_polygon_map(dir_, {png.str(), title.str(), "W2 [Pa]", true, false}, L.vertex_first,
                       L.vx.data(), L.vy.data(), it->second);
    }
    while (next_w2_map_ < w2_maps_.size() && a.loading >= w2_maps_[next_w2_map_])
      ++next_w2_map_;
  }
}

void MesoRecorder::map_snapshot(const dem::Simulation& sim, const std::vector<double>& ek,
                                double loading) {
  if (map_done_ || loading < map_from_) return;
  if (!map_start_) { // the loops at t_i and the weights |V_p n Omega_l| / |Omega_l| of (4.2)
    map_start_ = std::make_unique<analysis::MesoState>(*pending_);
    if (pending_sim_) map_start_sim_ = std::make_unique<dem::Simulation>(*pending_sim_);
    map_weight_ = analysis::map_weights(*map_start_, sim);
  }
  if (loading > map_to_) {
    write_maps(sim, loading);
    return;
  }
  analysis::add_kinetic_by_id(sim, ek, map_ek_sum_); // <E_c^p> over the interval
  ++map_n_;
}

void MesoRecorder::write_maps(const dem::Simulation& sim, double loading) {
  map_done_ = true;
  const analysis::MesoState& a = *map_start_;
  const auto& L = a.loops;
  const std::size_t nl = L.loops.size();
  const double dload = loading - a.loading;
  auto [dev, kin] = analysis::interval_map(a, sim, dload, map_weight_, map_ek_sum_, map_n_);
  std::vector<double> order(nl);
  for (std::size_t l = 0; l < nl; ++l)
    order[l] = L.loops[l].order;
  io::PolygonSeries map(dir_, "meso_map", false);
  const io::PolygonMesh mesh{L.vertex_first, L.vx.data(), L.vy.data()};
  map.write(a.time, a.loading, mesh,
            {{"mean_deviatoric_strain", dev}, {"mean_kinetic_energy", kin}, {"order", order}});
  std::vector<double> sorted = dev;
  std::sort(sorted.begin(), sorted.end());
  nlohmann::json j;
  j["from_loading"] = a.loading;
  j["to_loading"] = loading;
  j["snapshots"] = map_n_;
  j["loops"] = nl;
  j["median_mean_deviatoric_strain"] = num(median(dev));
  j["p90_mean_deviatoric_strain"] = num(nl ? sorted[nl * 9 / 10] : NAN);
  j["median_mean_kinetic_energy"] = num(median(kin));
  j["p90_over_median_deviatoric_strain"] = num(nl ? sorted[nl * 9 / 10] / median(dev) : NAN);
  io::write_atomically(dir_ + "/meso_map.json", j.dump(2) + "\n");
  if (!plots_) return;
  std::ostringstream span;
  span << " over loading " << a.loading << " - " << loading;
  draw_polygon_map(dir_,
                   {"meso_map_deviatoric_strain.png",
                    "Mean deviatoric meso-strain (4.1)" + span.str(), "[-]", false, false},
                   L.vertex_first, L.vx.data(), L.vy.data(), dev);
  draw_polygon_map(dir_,
                   {"meso_map_kinetic_energy.png", "Mean kinetic meso-energy (4.2)" + span.str(),
                    "[J]", false, true},
                   L.vertex_first, L.vx.data(), L.vy.data(), kin);
}

namespace {
const std::vector<std::string> kLifespanColumns = {"table",   "reference", "bin_start",
                                                   "bin_mid", "born",      "died"};
} // namespace

void MesoRecorder::write_lifespans() {
  const auto& tables = life_->tables();
  if (tables.empty() || std::isnan(first_loading_)) return;
  const double lo = first_loading_, hi = last_loading_ + 1e-12 * (1 + std::fabs(last_loading_));
  std::vector<std::string> rows;
  nlohmann::json j = nlohmann::json::array();
  std::vector<PlotSpec> specs;
  for (std::size_t t = 0; t < tables.size(); ++t) {
    const analysis::LifeTable& T = tables[t];
    if (!T.taken) continue;
    const auto born = analysis::histogram(T.birth, lo, hi, life_bins_);
    const auto died = analysis::histogram(T.death, lo, hi, life_bins_);
    const double w = (hi - lo) / life_bins_;
    for (int b = 0; b < life_bins_; ++b) {
      io::Row r(kLifespanColumns);
      r["table"] = static_cast<double>(t);
      r["reference"] = T.reference;
      r["bin_start"] = lo + b * w;
      r["bin_mid"] = lo + (b + 0.5) * w;
      r["born"] = born[static_cast<std::size_t>(b)];
      r["died"] = died[static_cast<std::size_t>(b)];
      rows.push_back(fmt_row(r));
    }
    const auto alive =
        std::count_if(T.death.begin(), T.death.end(), [](double d) { return std::isnan(d); });
    j.push_back({{"reference", T.reference},
                 {"loops", T.birth.size()},
                 {"alive_at_end", alive},
                 {"median_birth", num(median(T.birth))},
                 {"median_death", num(median(T.death))}});
    std::ostringstream png, title;
    png << "meso_lifespan_" << t + 1 << ".png";
    title << "Loops alive at loading " << T.reference
          << ": formation (lifespan) and disappearance (life expectancy), thesis Fig. 5.9";
    specs.emplace_back(png.str(), title.str(), "bin_mid", std::vector<std::string>{"born", "died"},
                       "loading", "loops per bin [-]", "table", static_cast<double>(t));
  }
  write_csv(dir_ + "/meso_lifespans.csv", io::csv_header(kLifespanColumns), rows);
  io::write_atomically(dir_ + "/meso_lifespans.json", j.dump(2) + "\n");
  if (plots_ && !specs.empty())
    draw_plots(dir_, dir_ + "/meso_lifespans.csv", kLifespanColumns, specs, "meso_lifespans.gp");
}

// The largest bursts so far (by peak energy) keep the data of their time lapse: up to six
// snapshots from before the onset to after the end, the inner box grown by its margin once more,
// grains as discs coloured by kinetic energy (log scale), the inner domain in red.
void MesoRecorder::time_lapse(const analysis::Burst& b, const analysis::Domain& in,
                              std::size_t before, std::size_t after) {
  namespace fs = std::filesystem;
  auto stem = [](long id) { return "meso_burst_" + std::to_string(id); };
  if (lapse_ids_.size() >= lapses_) {
    const auto low = std::min_element(lapse_ids_.begin(), lapse_ids_.end());
    if (low->first >= b.peak_energy) return;
    const std::string s = stem(low->second);
    for (const std::string& f : {plot_png(dir_, s + ".png"), plot_source(dir_, s + ".csv"),
                                 plot_source(dir_, s + ".gp"), plot_source(dir_, s + ".gp.log")})
      fs::remove(f);
    lapse_ids_.erase(low);
  }
  lapse_ids_.emplace_back(b.peak_energy, b.id);
  const double grow = in.x1 - in.x0 > 0 ? 0.5 * std::min(in.x1 - in.x0, in.y1 - in.y0) : 0.0;
  const double x0 = in.x0 - grow, x1 = in.x1 + grow, y0 = in.y0 - grow, y1 = in.y1 + grow;
  std::vector<std::size_t> frames;
  const std::size_t n = after - before + 1, count = std::min<std::size_t>(6, n);
  for (std::size_t k = 0; k < count; ++k)
    frames.push_back(before + (count > 1 ? k * (n - 1) / (count - 1) : 0));
  const std::string png = plot_png(dir_, stem(b.id) + ".png");
  const std::string data = plot_source(dir_, stem(b.id) + ".csv");
  std::ofstream d(data);
  d.precision(8);
  d << "frame,x,y,radius,kinetic_energy\n";
  double lo = INFINITY, hi = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Record& r = *history_records_[frames[k]];
    for (std::size_t i = 0; i < r.grain.size(); ++i) {
      const Eigen::Vector2d& p = r.grain[i];
      if (p.x() < x0 || p.x() > x1 || p.y() < y0 || p.y() > y1) continue;
      const double e = std::max(r.ek[i], 1e-300);
      d << k << "," << p.x() << "," << p.y() << "," << r.radius[i] << "," << e << "\n";
      lo = std::min(lo, e), hi = std::max(hi, e);
    }
    d << "\n\n"; // one gnuplot index per frame
  }
  d.close();
  std::ofstream gp(plot_source(dir_, stem(b.id) + ".gp"));
  gp << "set datafile separator ','\nset datafile columnheaders\n"
     << "set terminal pngcairo size " << 330 * frames.size() << ",420 noenhanced\n"
     << "set output '" << png << "'\nset multiplot layout 1," << frames.size() << " title 'Burst "
     << b.id << ": peak " << b.peak_energy << " J at loading " << b.peak_loading << ", "
     << b.max_grains << " grains (thesis Figs. 4.9, 4.15)'\n"
     << "set size ratio -1\nunset key\nset palette rgb 33,13,10\nset logscale cb\n"
     << "set cbrange [" << std::max(lo, hi * 1e-6) << ":" << hi << "]\nunset colorbox\n"
     << "set xrange [" << x0 << ":" << x1 << "]\nset yrange [" << y0 << ":" << y1 << "]\n"
     << "set format x ''\nset format y ''\n"
     << "set object 1 rect from " << in.x0 << "," << in.y0 << " to " << in.x1 << "," << in.y1
     << " fs empty border lc rgb 'red' lw 2 front\n";
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Record& r = *history_records_[frames[k]];
    gp << "set title 'loading " << r.loading << "'\n"
       << "plot '" << data << "' index " << k
       << " using 2:3:4:5 with circles fs solid noborder lc palette\n";
  }
  gp << "unset multiplot\nunset output\n";
  // Drawn by finish(): a top-N burst may still be displaced, and gnuplot costs 0.3 s a call.
}

void MesoRecorder::draw_time_lapses() const {
  for (const auto& [energy, id] : lapse_ids_)
    run_gnuplot(plot_source(dir_, "meso_burst_" + std::to_string(id) + ".gp"));
}

} // namespace mesogran::app
