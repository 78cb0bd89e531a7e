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

namespace fs = std::filesystem;

std::string plot_png(const std::string& dir, const std::string& png) {
  fs::create_directories(fs::path(dir) / "plots");
  return (fs::path(dir) / "plots" / png).string();
}

std::string plot_source(const std::string& dir, const std::string& name) {
  fs::create_directories(fs::path(dir) / "plots" / "source");
  return (fs::path(dir) / "plots" / "source" / name).string();
}

std::string plot_stem(const std::string& png) {
  return png.size() > 4 && png.compare(png.size() - 4, 4, ".png") == 0
             ? png.substr(0, png.size() - 4)
             : png;
}

bool draw_plots(const std::string& dir, const std::string& csv,
                const std::vector<std::string>& columns, const std::vector<PlotSpec>& plots,
                const std::string& script_name) {
  // A name that is not a column would plot gnuplot's $0 (the row number): such a plot is not
  // drawn, and says which name it lacks.
  std::string missing;
  auto col = [&](const std::string& name) {
    const auto it = std::find(columns.begin(), columns.end(), name);
    if (it != columns.end()) return static_cast<int>(it - columns.begin()) + 1;
    missing = name;
    return 0;
  };
  const std::string script = plot_source(dir, script_name);
  const std::string header = "set datafile separator ','\nset terminal pngcairo size 900,600 "
                             "noenhanced\nset key outside right\nset grid\n";
  std::vector<std::string> sections;
  std::vector<std::size_t> drawn; // index in plots of each section
  long lost = 0;
  for (std::size_t s = 0; s < plots.size(); ++s) {
    const PlotSpec& p = plots[s];
    missing.clear();
    std::ostringstream gp;
    gp << "set output '" << plot_png(dir, p.png) << "'\n"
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
    if (!missing.empty()) {
      std::fprintf(stderr, "warning: %s not drawn: '%s' is not a column of %s\n", p.png.c_str(),
                   missing.c_str(), csv.c_str());
      ++lost;
      continue;
    }
    sections.push_back(gp.str());
    drawn.push_back(s);
  }
  auto write = [&](const std::string& path, const std::string& body) {
    std::ofstream f(path);
    f << header << body;
  };
  std::string all;
  for (const auto& sec : sections)
    all += sec;
  write(script, all);
  if (run_gnuplot(script, false)) return lost == 0;
  // gnuplot stops at the first plot it cannot draw (a series with no finite point): draw each
  // plot alone, so that only those are lost.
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
                     plots[drawn[k]].png.c_str(), one.c_str());
      else
        std::fprintf(stderr, "warning: %s not drawn (see %s.log)\n", plots[drawn[k]].png.c_str(),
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
  const std::string png = plot_png(dir, spec.png);
  const std::string data = plot_source(dir, plot_stem(spec.png) + ".csv");
  std::vector<double> mags; // the colour range: 95th percentile of |value| (outliers saturate)
  {
    std::ofstream d(data);
    d.precision(9);
    d << "polygon,x,y,value\n";
    for (std::size_t p = 0; p + 1 < first.size(); ++p) {
      const double v = value[p];
      if (!std::isfinite(v) || (spec.log_scale && v <= 0)) continue;
      mags.push_back(std::fabs(v));
      for (std::uint32_t k = first[p]; k < first[p + 1]; ++k)
        d << p << "," << x[k] << "," << y[k] << "," << v << "\n";
      d << "\n"; // gnuplot closes a polygon at a blank line
    }
  }
  double top = 0;
  if (!mags.empty()) {
    const auto q = mags.begin() + static_cast<std::ptrdiff_t>(mags.size() * 95 / 100);
    std::nth_element(mags.begin(), q, mags.end());
    top = *q > 0 ? *q : 1.0;
  }
  const std::string script = plot_source(dir, plot_stem(spec.png) + ".gp");
  std::ofstream gp(script);
  gp << "set datafile separator ','\nset datafile columnheaders\n"
     << "set terminal pngcairo size 800,1000 noenhanced\nset output '" << png << "'\n"
     << "set title '" << spec.title << "'\nset size ratio -1\nunset key\n"
     << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset cblabel '" << spec.cblabel << "'\n";
  if (spec.symmetric) // blue - white - red, centred on zero
    gp << "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\nset cbrange [" << -top
       << ":" << top << "]\n";
  else
    gp << "set palette rgb 33,13,10\n";
  if (spec.log_scale) gp << "set logscale cb\n";
  gp << "plot '" << data << "' using 2:3:4 with polygons fs solid noborder fc palette z\n"
     << "unset output\n";
  gp.close();
  return run_gnuplot(script);
}

bool draw_segment_map(const std::string& dir, const SegmentMapSpec& spec,
                      const std::vector<std::array<double, 5>>& segments) {
  const std::string png = plot_png(dir, spec.png);
  const std::string data = plot_source(dir, plot_stem(spec.png) + ".csv");
  {
    std::ofstream d(data);
    d.precision(9);
    d << "x0,y0,x1,y1,value\n";
    for (const auto& s : segments)
      d << s[0] << "," << s[1] << "," << s[2] << "," << s[3] << "," << s[4] << "\n";
  }
  const std::string script = plot_source(dir, plot_stem(spec.png) + ".gp");
  std::ofstream gp(script);
  gp << "set datafile separator ','\nset datafile columnheaders\n"
     << "set terminal pngcairo size 1000,800 noenhanced\nset output '" << png << "'\n"
     << "set title '" << spec.title << "'\nset size ratio -1\nunset key\n"
     << "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset cblabel '" << spec.cblabel << "'\n"
     << "set palette defined (0 '#f0f0f0', 0.6 '#9ecae1', 0.9 '#2171b5', 1 '#08306b')\n"
     << "set cbrange [" << spec.lo << ":" << spec.hi << "]\n"
     << "plot '" << data
     << "' using 1:2:($3-$1):($4-$2):5 with vectors nohead lw 1.2 lc palette z\n"
     << "unset output\n";
  gp.close();
  return run_gnuplot(script);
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
