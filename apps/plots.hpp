// PNG plots of a run, drawn by gnuplot (Debian gnuplot-nox). DIR/plots holds the PNGs only;
// their gnuplot scripts, the data of the maps (named CSV columns) and gnuplot's logs are in
// DIR/plots/source, so a user re-plots from there.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mesogran::app {

// DIR/plots/<png>, the PNG's path (DIR/plots is created).
std::string plot_png(const std::string& dir, const std::string& png);
// DIR/plots/source/<name>, where a plot's script, data and log go (the folder is created).
std::string plot_source(const std::string& dir, const std::string& name);
// A PNG's file name without ".png" (its script and data are named after it).
std::string plot_stem(const std::string& png);

struct PlotSpec {
  PlotSpec(std::string png_, std::string title_, std::string x_, std::vector<std::string> y_,
           std::string xlabel_, std::string ylabel_, std::string where = "", double value = 0)
      : png(std::move(png_)), title(std::move(title_)), x(std::move(x_)), y(std::move(y_)),
        xlabel(std::move(xlabel_)), ylabel(std::move(ylabel_)), where_column(std::move(where)),
        where_value(value) {}
  std::string png; // file name in DIR/plots
  std::string title;
  std::string x;              // column name
  std::vector<std::string> y; // column names
  std::string xlabel, ylabel;
  std::string where_column; // optional: plot only rows where this column equals where_value
  double where_value = 0;
  std::vector<std::string> xs; // optional: x column of each series (q-p paths), else x
  bool log_y = false;
  std::string upto_column; // optional: and only rows where this column is <= upto_value
  double upto_value = 0;
};

// Writes DIR/plots/source/<script_name> (plotting the named columns of csv) and runs gnuplot;
// returns false (with a warning) if gnuplot fails or a plot names a column not in columns (that
// plot is not drawn).
bool draw_plots(const std::string& dir, const std::string& csv,
                const std::vector<std::string>& columns, const std::vector<PlotSpec>& plots,
                const std::string& script_name = "plots.gp");

// A map of polygons (grain loops) filled by value: DIR/plots/<png>, its data in
// source/<stem>.csv (polygon,x,y,value; a blank line between polygons).
// symmetric: a diverging palette centred on zero (signed fields such as W2). NaN values are
// left out. Returns false (with a warning) if gnuplot fails.
struct PolygonMapSpec {
  std::string png, title, cblabel;
  bool symmetric = false;
  bool log_scale = false;
};
bool draw_polygon_map(const std::string& dir, const PolygonMapSpec& spec,
                      const std::vector<std::uint32_t>& first, const double* x, const double* y,
                      const std::vector<double>& value);

// A map of segments (contact branches) coloured by value over [lo, hi]: DIR/plots/<png>, its
// data in source/<stem>.csv (x0,y0,x1,y1,value). Returns false (with a warning) if gnuplot fails.
struct SegmentMapSpec {
  std::string png, title, cblabel;
  double lo = 0, hi = 1;
};
bool draw_segment_map(const std::string& dir, const SegmentMapSpec& spec,
                      const std::vector<std::array<double, 5>>& segments);

// Runs gnuplot on a script, its errors to <script>.log; false if it fails (with a warning
// naming the log when warn).
bool run_gnuplot(const std::string& script, bool warn = true);

} // namespace mesogran::app
