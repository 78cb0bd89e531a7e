#include "apps/plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

namespace mesogran::app {

bool draw_plots(const std::string& dir, const std::string& csv,
                const std::vector<std::string>& columns, const std::vector<PlotSpec>& plots,
                const std::string& script_name) {
  namespace fs = std::filesystem;
  fs::create_directories(fs::path(dir) / "plots");
  auto col = [&](const std::string& name) {
    const auto it = std::find(columns.begin(), columns.end(), name);
    return it == columns.end() ? 0 : static_cast<int>(it - columns.begin()) + 1;
  };
  const std::string script = (fs::path(dir) / "plots" / script_name).string();
  const std::string header = "set datafile separator ','\nset terminal pngcairo size 900,600 "
                             "noenhanced\nset key outside right\nset grid\n";
  std::vector<std::string> sections;
  for (const PlotSpec& p : plots) {
    std::ostringstream gp;
    gp << "set output '" << (fs::path(dir) / "plots" / p.png).string() << "'\n"
       << "set title '" << p.title << "'\nset xlabel '" << p.xlabel << "'\nset ylabel '" << p.ylabel
       << "'\n"
       << (p.log_y ? "set logscale y\n" : "unset logscale y\n") << "plot ";
    for (std::size_t k = 0; k < p.y.size(); ++k) {
      const int cx = col(k < p.xs.size() ? p.xs[k] : p.x), cy = col(p.y[k]);
      std::string ycol = "($" + std::to_string(cy) + ")";
      std::string keep;
      if (!p.where_column.empty())
        keep =
            "column(" + std::to_string(col(p.where_column)) + ")==" + std::to_string(p.where_value);
      if (!p.upto_column.empty())
        keep += (keep.empty() ? "" : " && ") + std::string("column(") +
                std::to_string(col(p.upto_column)) + ")<=" + std::to_string(p.upto_value);
      std::string xcol = "($" + std::to_string(cx) + ")";
      if (!keep.empty()) { // filtered rows leave the x range too
        ycol = "(" + keep + " ? $" + std::to_string(cy) + " : NaN)";
        xcol = "(" + keep + " ? $" + std::to_string(cx) + " : NaN)";
      }
      gp << (k ? ", " : "") << "'" << csv << "' every ::1 using " << xcol << ":" << ycol
         << " with lines lw 2 title '" << p.y[k] << "'";
    }
    gp << "\nunset output\n";
    sections.push_back(gp.str());
  }
  auto write = [&](const std::string& path, const std::string& body) {
    std::ofstream f(path);
    f << header << body;
  };
  std::string all;
  for (const auto& sec : sections)
    all += sec;
  write(script, all);
  if (run_gnuplot(script, false)) return true;
  // gnuplot stops at the first plot it cannot draw (a series with no finite point): draw each
  // plot alone, so that only those are lost.
  long lost = 0;
  for (std::size_t k = 0; k < sections.size(); ++k) {
    const std::string one = script + "." + std::to_string(k) + ".gp";
    write(one, sections[k]);
    if (!run_gnuplot(one, false)) {
      std::ifstream log(one + ".log");
      const std::string text((std::istreambuf_iterator<char>(log)), {});
      if (text.find("all points") != std::string::npos &&
          text.find("undefined") != std::string::npos)
        // Valid data with nothing to draw, e.g. a burst whose inner region held no loop at its
        // onset (its relative variations are NaN).
        std::fprintf(stderr, "note: %s not drawn: its series have no finite value (see %s.log)\n",
                     plots[k].png.c_str(), one.c_str());
      else
        std::fprintf(stderr, "warning: %s not drawn (see %s.log)\n", plots[k].png.c_str(),
                     one.c_str());
      ++lost;
    } else {
      fs::remove(one), fs::remove(one + ".log");
    }
  }
  return lost == 0;
}

bool draw_polygon_map(const std::string& dir, const PolygonMapSpec& spec,
                      const std::vector<std::uint32_t>& first, const double* x, const double* y,
                      const std::vector<double>& value) {
  namespace fs = std::filesystem;
  fs::create_directories(fs::path(dir) / "plots");
  const std::string base = (fs::path(dir) / "plots" / spec.png).string();
  std::vector<double> mags; // the colour range: 95th percentile of |value| (outliers saturate)
  {
    std::ofstream d(base + ".dat");
    d.precision(9);
    for (std::size_t p = 0; p + 1 < first.size(); ++p) {
      const double v = value[p];
      if (!std::isfinite(v) || (spec.log_scale && v <= 0)) continue;
      mags.push_back(std::fabs(v));
      for (std::uint32_t k = first[p]; k < first[p + 1]; ++k)
        d << x[k] << " " << y[k] << " " << v << "\n";
      d << "\n";
    }
  }
  double top = 0;
  if (!mags.empty()) {
    const auto q = mags.begin() + static_cast<std::ptrdiff_t>(mags.size() * 95 / 100);
    std::nth_element(mags.begin(), q, mags.end());
    top = *q > 0 ? *q : 1.0;
  }
  std::ofstream gp(base + ".gp");
  gp << "set terminal pngcairo size 800,1000 noenhanced\nset output '" << base << "'\n"
     << "set title '" << spec.title << "'\nset size ratio -1\nunset key\n"
     << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset cblabel '" << spec.cblabel << "'\n";
  if (spec.symmetric) // blue - white - red, centred on zero
    gp << "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\nset cbrange [" << -top
       << ":" << top << "]\n";
  else
    gp << "set palette rgb 33,13,10\n";
  if (spec.log_scale) gp << "set logscale cb\n";
  gp << "plot '" << base << ".dat' using 1:2:3 with polygons fs solid noborder fc palette z\n"
     << "unset output\n";
  gp.close();
  return run_gnuplot(base + ".gp");
}

bool draw_segment_map(const std::string& dir, const SegmentMapSpec& spec,
                      const std::vector<std::array<double, 5>>& segments) {
  namespace fs = std::filesystem;
  fs::create_directories(fs::path(dir) / "plots");
  const std::string base = (fs::path(dir) / "plots" / spec.png).string();
  {
    std::ofstream d(base + ".dat");
    d.precision(9);
    for (const auto& s : segments)
      d << s[0] << " " << s[1] << " " << s[2] - s[0] << " " << s[3] - s[1] << " " << s[4] << "\n";
  }
  std::ofstream gp(base + ".gp");
  gp << "set terminal pngcairo size 1000,800 noenhanced\nset output '" << base << "'\n"
     << "set title '" << spec.title << "'\nset size ratio -1\nunset key\n"
     << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset cblabel '" << spec.cblabel << "'\n"
     << "set palette defined (0 '#f0f0f0', 0.6 '#9ecae1', 0.9 '#2171b5', 1 '#08306b')\n"
     << "set cbrange [" << spec.lo << ":" << spec.hi << "]\n"
     << "plot '" << base << ".dat' using 1:2:3:4:5 with vectors nohead lw 1.2 lc palette z\n"
     << "unset output\n";
  gp.close();
  return run_gnuplot(base + ".gp");
}

bool run_gnuplot(const std::string& script, bool warn) {
  const std::string cmd = "gnuplot '" + script + "' 2> '" + script + ".log'";
  if (std::system(cmd.c_str()) != 0) {
    if (warn)
      std::fprintf(stderr, "warning: gnuplot failed (see %s.log); plot not drawn\n",
                   script.c_str());
    return false;
  }
  return true;
}

} // namespace mesogran::app
