// Scene files: deal.II ParameterHandler (.prm, or .json by extension), overrides from the
// command line, and errors that name the file, the line and the key.
#pragma once

#include <deal.II/base/parameter_handler.h>

#include <functional>
#include <string>
#include <vector>

#include "base/error.hpp"

namespace mesogran::app {

class SceneParameters {
public:
  // declare fills the handler with every entry of the scene, documented with units.
  explicit SceneParameters(const std::function<void(dealii::ParameterHandler&)>& declare);

  // Reads a scene file; throws InputError naming file, line and key on any bad entry.
  void parse_file(const std::string& path);
  // Applies "Subsection/Key=value" (subsections separated by '/'); throws InputError.
  void apply_set(const std::string& assignment);
  // Throws InputError for entries declared mandatory and not set.
  void check_mandatory() const;

  // Value accessors by "Subsection/Key" path.
  double get_double(const std::string& path) const;
  long get_integer(const std::string& path) const;
  bool get_bool(const std::string& path) const;
  std::string get(const std::string& path) const;
  // A List(Double) entry, in increasing order.
  std::vector<double> get_sorted_doubles(const std::string& path) const;

  // InputError for a value that parsed but is out of range, located in the scene file.
  InputError invalid(const std::string& path, const std::string& what) const;
  // Requires get_double(path) > 0 (or >= 0 when allow_zero).
  double positive(const std::string& path, bool allow_zero = false) const;

  // The full, documented parameter file (defaults or effective values).
  std::string to_prm() const;
  const std::string& file() const { return file_; }

private:
  // Duplicate keys and unknown subsections of a .prm file, located; throws InputError.
  void prescan(const std::string& path) const;
  template <class F> auto converted(const std::string& path, F&& get) const;
  // Line of "set Key" inside the subsection path in the scene file, or 0.
  int locate(const std::string& path) const;
  mutable dealii::ParameterHandler ph_;
  std::string file_;
  std::vector<std::string> set_sources_; // --set assignments, for error messages
};

} // namespace mesogran::app
