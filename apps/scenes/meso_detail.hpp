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

// Writes header and rows to path atomically.
inline void write_csv(const std::string& path, const std::string& header,
                      const std::vector<std::string>& rows) {
  std::ostringstream s;
  s << header << "\n";
  for (const auto& r : rows)
    s << r << "\n";
  io::write_atomically(path, s.str());
}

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
