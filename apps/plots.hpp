// PNG plots of a run's timeseries.csv, drawn by gnuplot (Debian gnuplot-nox).
#pragma once

#include <string>
#include <vector>

namespace mesogran::app {

struct PlotSpec {
  std::string png; // file name in DIR/plots
  std::string title;
  std::string x;              // column name
  std::vector<std::string> y; // column names
  std::string xlabel, ylabel;
  std::string where_column; // optional: plot only rows where this column equals where_value
  double where_value = 0;
};

// Writes DIR/plots/plots.gp and runs gnuplot; returns false (with a warning) if gnuplot fails.
bool draw_plots(const std::string& dir, const std::string& csv,
                const std::vector<std::string>& columns, const std::vector<PlotSpec>& plots);

} // namespace mesogran::app
