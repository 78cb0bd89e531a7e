#include "apps/scenes/tilt_outputs.hpp"

#include <deal.II/base/utilities.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "analysis/domain_stats.hpp"
#include "apps/plots.hpp"
#include "apps/scenes/common.hpp"
#include "apps/scenes/meso_detail.hpp"
#include "dem/contacts.hpp"

namespace mesogran::app {

namespace {

std::string angle_tag(double a) {
  std::ostringstream s;
  s << a << "deg";
  return s.str();
}

std::string profile_file(double a) {
  return "depth_profile_" + angle_tag(a) + ".csv";
}
std::string map_file(double a) {
  return "sliding_index_" + angle_tag(a) + ".csv";
}

const std::vector<std::string> kProfileColumns = {
    "angle_deg", "y0",       "y1",       "depth",      "grains",         "speed",
    "vx",        "porosity", "pressure", "shear_rate", "inertial_number"};
const std::vector<std::string> kMapColumns = {"angle_deg",     "x0",  "y0", "x1", "y1",
                                              "sliding_index", "wall"};

// gnuplot's number (from 1) of a column of the depth profiles.
std::string gnuplot_column(const std::string& name) {
  const auto it = std::find(kProfileColumns.begin(), kProfileColumns.end(), name);
  return std::to_string(it - kProfileColumns.begin() + 1);
}

} // namespace

void declare_tilt_outputs(dealii::ParameterHandler& ph) {
  using dealii::Patterns::Double;
  ph.declare_entry("Profile angles", "10, 20, 25, 30, 35", dealii::Patterns::List(Double(0, 89)),
                   "Slope angles of the depth profiles of speed and inertial number (thesis "
                   "Fig. 5.4; depth_profile_<angle>deg.csv) [deg]");
  ph.declare_entry("Profile layers", "10", dealii::Patterns::Integer(2),
                   "Layers of equal thickness between the fixed grains and the free surface in "
                   "a depth profile [-]");
  ph.declare_entry("Sliding index maps at", "0, 10, 20", dealii::Patterns::List(Double(0, 89)),
                   "Slope angles of the maps of the contacts' sliding index (2.31), branches "
                   "coloured by I_p (thesis Fig. 5.22; sliding_index_<angle>deg.csv) [deg]");
}

TiltOutputs::TiltOutputs(const SceneParameters& prm, io::SceneState& scene)
    : profile_at_(prm.get_sorted_doubles("Tilt/Profile angles")),
      map_at_(prm.get_sorted_doubles("Tilt/Sliding index maps at")),
      layers_(static_cast<int>(prm.get_integer("Tilt/Profile layers"))), scene_(scene) {
  scene_.emplace("profiles_next", 0);
  scene_.emplace("maps_next", 0);
}

// A checkpoint of an earlier release lacks the key: the angles it passed are not written again.
std::size_t TiltOutputs::next(const char* key, const std::vector<double>& at, double a) const {
  if (const auto it = scene_.find(key); it != scene_.end())
    return static_cast<std::size_t>(it->second);
  const auto n = static_cast<std::size_t>(std::lower_bound(at.begin(), at.end(), a) - at.begin());
  scene_[key] = static_cast<double>(n);
  return n;
}

bool TiltOutputs::due(double a) const {
  const std::size_t p = next("profiles_next", profile_at_, a);
  const std::size_t m = next("maps_next", map_at_, a);
  return (p < profile_at_.size() && a >= profile_at_[p]) || (m < map_at_.size() && a >= map_at_[m]);
}

void TiltOutputs::write(const std::string& dir, const dem::Simulation& sim, double a,
                        const analysis::FreeSurface& s, double x0, double x1, double rho, double g,
                        double d) {
  std::size_t p = next("profiles_next", profile_at_, a);
  if (p < profile_at_.size() && a >= profile_at_[p]) {
    std::vector<std::string> rows;
    for (const auto& b : analysis::depth_profile(sim, s, x0, x1, layers_, rho, g, d)) {
      io::Row r(kProfileColumns);
      r["angle_deg"] = a;
      r["y0"] = b.y0;
      r["y1"] = b.y1;
      r["depth"] = b.depth;
      r["grains"] = static_cast<double>(b.grains);
      r["speed"] = b.speed;
      r["vx"] = b.vx;
      r["porosity"] = b.porosity;
      r["pressure"] = b.pressure;
      r["shear_rate"] = b.shear_rate;
      r["inertial_number"] = b.inertial;
      rows.push_back(fmt_row(r));
    }
    const std::string header = io::csv_header(kProfileColumns);
    while (p < profile_at_.size() && a >= profile_at_[p]) // one profile for angles passed at once
      write_csv(dir + "/" + profile_file(profile_at_[p++]), header, rows);
    scene_["profiles_next"] = static_cast<double>(p);
  }
  std::size_t m = next("maps_next", map_at_, a);
  if (m < map_at_.size() && a >= map_at_[m]) {
    const dem::ContactList c = dem::active_contacts(sim);
    std::vector<std::string> rows;
    const analysis::SlidingIndices si = analysis::sliding_indices(sim, c);
    for (std::size_t q = 0; q < si.value.size(); ++q) {
      const std::size_t k = si.contact[q], i = c.i[k];
      const double len = c.ai[k] + c.aj[k]; // to the other centre (to the wall: contact point)
      io::Row r(kMapColumns);
      r["angle_deg"] = a;
      r["x0"] = sim.grains.x[i];
      r["y0"] = sim.grains.y[i];
      r["x1"] = sim.grains.x[i] + len * c.nx[k];
      r["y1"] = sim.grains.y[i] + len * c.ny[k];
      r["sliding_index"] = si.value[q];
      r["wall"] = c.j[k] < 0 ? 1.0 : 0.0;
      rows.push_back(fmt_row(r));
    }
    while (m < map_at_.size() && a >= map_at_[m])
      write_csv(dir + "/" + map_file(map_at_[m++]), io::csv_header(kMapColumns), rows);
    scene_["maps_next"] = static_cast<double>(m);
  }
}

nlohmann::json TiltOutputs::finish(const std::string& dir, bool plots) const {
  namespace fs = std::filesystem;
  nlohmann::json out;
  out["depth_profiles"] = nlohmann::json::array();
  std::ostringstream speed, inertial;
  for (double a : profile_at_) {
    const std::string f = dir + "/" + profile_file(a);
    if (!fs::exists(f)) continue;
    const io::CsvTable rows(f);
    if (rows.empty()) continue;
    double imin = INFINITY, imax = 0;
    for (double i : rows.column("inertial_number"))
      if (i > 0) imin = std::min(imin, i), imax = std::max(imax, i);
    out["depth_profiles"].push_back({{"angle_deg", a},
                                     {"file", profile_file(a)},
                                     {"surface_speed", rows.at(rows.size() - 1, "speed")},
                                     {"bottom_speed", rows.at(0, "speed")},
                                     {"inertial_min", num(imin)},
                                     {"inertial_max", num(imax)}});
    const std::string depth = gnuplot_column("depth"), ic = gnuplot_column("inertial_number");
    speed << (speed.tellp() > 0 ? ", " : "") << "'" << f << "' every ::1 using "
          << gnuplot_column("speed") << ":" << depth << " with linespoints lw 2 title '" << a
          << " deg'";
    inertial << (inertial.tellp() > 0 ? ", " : "") << "'" << f << "' every ::1 using ($" << ic
             << " > 0 ? $" << ic << " : NaN):" << depth << " with linespoints lw 2 title '" << a
             << " deg'";
  }
  out["sliding_index_maps"] = nlohmann::json::array();
  for (double a : map_at_) {
    const std::string f = dir + "/" + map_file(a);
    if (!fs::exists(f)) continue;
    const io::CsvTable map(f);
    const std::vector<double> x0 = map.column("x0"), y0 = map.column("y0"), x1 = map.column("x1"),
                              y1 = map.column("y1"), ip = map.column("sliding_index");
    const std::size_t contacts = map.size();
    // Close to sliding (I_p > 0.9) overall and in five horizontal bands: a diffuse failure
    // (§5.4.1) shows the same fraction in every band.
    double ylo = INFINITY, yhi = -INFINITY;
    for (double y : y0)
      ylo = std::min(ylo, y), yhi = std::max(yhi, y);
    std::array<double, 5> close{}, all{};
    std::vector<std::array<double, 5>> seg;
    for (std::size_t k = 0; k < contacts; ++k) {
      const int b =
          yhi > ylo ? std::clamp(static_cast<int>(5 * (y0[k] - ylo) / (yhi - ylo)), 0, 4) : 0;
      all[static_cast<std::size_t>(b)] += 1;
      if (ip[k] > 0.9) close[static_cast<std::size_t>(b)] += 1;
      seg.push_back({{x0[k], y0[k], x1[k], y1[k], std::min(ip[k], 1.0)}});
    }
    nlohmann::json bands = nlohmann::json::array();
    double n_close = 0;
    for (std::size_t b = 0; b < 5; ++b) {
      bands.push_back(num(all[b] > 0 ? close[b] / all[b] : NAN));
      n_close += close[b];
    }
    const double frac = contacts == 0 ? NAN : n_close / static_cast<double>(contacts);
    out["sliding_index_maps"].push_back({{"angle_deg", a},
                                         {"file", map_file(a)},
                                         {"contacts", contacts},
                                         {"fraction_above_0_9", num(frac)},
                                         {"fraction_above_0_9_by_band_bottom_up", bands}});
    if (plots) {
      std::ostringstream title;
      title.precision(3);
      title << "Sliding index I_p (2.31) of the contacts at " << a << " deg; " << 100 * frac
            << " % above 0.9 (thesis Fig. 5.22)";
      draw_segment_map(
          dir, {"fig_5_22_sliding_index_" + angle_tag(a) + ".png", title.str(), "I_p [-]", 0, 1},
          seg);
    }
  }
  if (plots && speed.tellp() > 0) {
    const std::string script = plot_source(dir, "fig_5_4_depth_profiles.gp");
    std::ofstream gp(script);
    gp << "set datafile separator ','\nset terminal pngcairo size 1200,600 noenhanced\n"
       << "set output '" << plot_png(dir, "fig_5_4_depth_profiles.png")
       << "'\nset multiplot layout 1,2 title 'Depth profiles "
       << "(thesis Fig. 5.4): (a) mean speed, (b) inertial number (2.5) by layer'\n"
       << "set grid\nset yrange [*:*] reverse\nset ylabel 'depth below the free surface [m]'\n"
       << "set xlabel 'mean speed [m/s]'\nset key bottom right\nplot " << speed.str() << "\n"
       << "set logscale x\nset xlabel 'inertial number [-]'\nplot " << inertial.str() << "\n"
       << "unset multiplot\nunset output\n";
    gp.close();
    run_gnuplot(script);
  }
  return out;
}

} // namespace mesogran::app
