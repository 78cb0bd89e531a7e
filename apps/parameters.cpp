#include "apps/parameters.hpp"

#include <deal.II/base/utilities.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

namespace mesogran::app {

namespace {

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : path) {
    if (c == '/') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

std::string join(const std::vector<std::string>& parts) {
  std::string s;
  for (const auto& p : parts)
    s += (s.empty() ? "" : "/") + p;
  return s;
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return {};
  const auto b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

// deal.II's exception text, on one line.
std::string info_of(const dealii::ExceptionBase& e) {
  std::ostringstream os;
  e.print_info(os);
  return std::regex_replace(trim(os.str()), std::regex("\\s+"), " ");
}

// Runs f inside the subsections of path; returns the last component (the key).
template <class F>
auto in_subsection(dealii::ParameterHandler& ph, const std::string& path, F&& f) {
  const auto parts = split_path(path);
  for (std::size_t k = 0; k + 1 < parts.size(); ++k)
    ph.enter_subsection(parts[k]);
  struct Leave {
    dealii::ParameterHandler& ph;
    std::size_t n;
    ~Leave() {
      for (std::size_t k = 0; k < n; ++k)
        ph.leave_subsection();
    }
  } leave{ph, parts.size() - 1};
  return f(parts.back());
}

enum class PrmLine { kSubsection, kEnd, kSet };

// One pass over a .prm file, comments stripped: on_line(kind, subsection stack, name, line
// number) for every subsection (stack includes it), end (stack before it closes) and set line;
// stops when on_line returns true.
template <class F> void walk_prm(const std::string& path, F&& on_line) {
  std::ifstream in(path);
  static const std::regex sub("^\\s*subsection\\s+(.*?)\\s*$"), end("^\\s*end\\s*$"),
      set("^\\s*set\\s+(.*?)\\s*=.*$");
  std::vector<std::string> stack;
  std::string line;
  std::smatch m;
  for (int n = 1; std::getline(in, line); ++n) {
    line = line.substr(0, line.find('#'));
    if (std::regex_match(line, m, sub)) {
      stack.push_back(m[1]);
      if (on_line(PrmLine::kSubsection, stack, stack.back(), n)) return;
    } else if (std::regex_match(line, m, end)) {
      if (on_line(PrmLine::kEnd, stack, std::string(), n)) return;
      if (!stack.empty()) stack.pop_back();
    } else if (std::regex_match(line, m, set)) {
      if (on_line(PrmLine::kSet, stack, std::string(m[1]), n)) return;
    }
  }
}

// Entries of earlier releases that changed their unit (an alias cannot convert): what to
// write instead. Renamed entries of the same unit are deal.II aliases where they are declared.
const std::map<std::string, std::string>& removed_entries() {
  static const std::map<std::string, std::string> m = {
      {"REV/Friction", "removed: the REV's friction is now 'Friction angle' in degrees (atan of "
                       "the coefficient), as in Contact"}};
  return m;
}

} // namespace

SceneParameters::SceneParameters(const std::function<void(dealii::ParameterHandler&)>& declare) {
  declare(ph_);
}

void SceneParameters::prescan(const std::string& path) const {
  // deal.II keeps the last of two values of a key and reports an unknown subsection without
  // its name: both are caught here, with the line.
  std::map<std::string, int> seen;
  walk_prm(path, [&](PrmLine kind, const std::vector<std::string>& stack, const std::string& name,
                     int n) {
    if (kind == PrmLine::kSubsection && !ph_.subsection_path_exists(stack))
      throw InputError("unknown subsection '" + name + "'" +
                           (stack.size() > 1 ? " inside '" + stack[stack.size() - 2] + "'" : ""),
                       path, n, join(stack));
    if (kind == PrmLine::kEnd && stack.empty())
      throw InputError("'end' without a subsection", path, n);
    if (kind == PrmLine::kSet) {
      auto key = stack;
      key.push_back(name);
      if (const auto r = removed_entries().find(join(key)); r != removed_entries().end())
        throw InputError(r->second, path, n, join(key));
      const auto [it, fresh] = seen.emplace(join(key), n);
      if (!fresh)
        throw InputError("set twice (first on line " + std::to_string(it->second) +
                             "): remove one of the two",
                         path, n, join(key));
    }
    return false;
  });
}

void SceneParameters::parse_file(const std::string& path) {
  file_ = path;
  std::ifstream probe(path);
  if (!probe) throw InputError("cannot open the scene file", path);
  const bool json = path.size() > 5 && path.substr(path.size() - 5) == ".json";
  if (!json) prescan(path);
  try {
    ph_.parse_input(path, "", false, false);
  } catch (const dealii::ExceptionBase& e) {
    const std::string info = info_of(e);
    // deal.II reports "Line <N> of file <F>: ... <Key> ..."; keep N and the key for our format.
    std::smatch m;
    int line = 0;
    std::string key;
    if (std::regex_search(info, m, std::regex("Line <([0-9]+)>"))) line = std::stoi(m[1]);
    if (std::regex_search(info, m, std::regex("name <([^>]+)>")) ||
        std::regex_search(info, m, std::regex("entry named <?([^<>]+?)>? does not match")) ||
        std::regex_search(info, m, std::regex("entry <([^>]+)>")))
      key = trim(m[1]);
    std::string what = info;
    if (line > 0)
      what = std::regex_replace(what, std::regex("^Line <[0-9]+> of file <[^>]*>: ?"), "");
    throw InputError(what, path, line, key);
  }
}

void SceneParameters::apply_set(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos)
    throw InputError("expected \"Subsection/Key=value\" in --set, got \"" + assignment + "\"",
                     "--set");
  const std::string path = trim(assignment.substr(0, eq)), value = trim(assignment.substr(eq + 1));
  if (const auto r = removed_entries().find(path); r != removed_entries().end())
    throw InputError(r->second, "--set", 0, path);
  try {
    in_subsection(ph_, path, [&](const std::string& key) {
      ph_.set(key, value);
      return 0;
    });
  } catch (const dealii::ExceptionBase& e) {
    throw InputError(info_of(e), "--set", 0, path);
  }
  set_sources_.push_back(path);
}

void SceneParameters::check_mandatory() const {
  try {
    ph_.assert_that_entries_have_been_set();
  } catch (const dealii::ExceptionBase& e) {
    throw InputError("mandatory entries missing: " + info_of(e), file_);
  }
}

// deal.II's pattern accepts some values its conversion then refuses (1e-320, a denormal):
// reported like any bad entry.
template <class F> auto SceneParameters::converted(const std::string& path, F&& get) const {
  try {
    return in_subsection(ph_, path, get);
  } catch (const dealii::ExceptionBase& e) {
    throw invalid(path, "cannot be converted: " + info_of(e));
  }
}

double SceneParameters::get_double(const std::string& path) const {
  const double v = converted(path, [&](const std::string& k) { return ph_.get_double(k); });
  if (!std::isfinite(v)) throw invalid(path, "must be a finite number, got " + get(path));
  return v;
}
std::vector<double> SceneParameters::get_sorted_doubles(const std::string& path) const {
  std::vector<double> out;
  for (const std::string& v : dealii::Utilities::split_string_list(get(path)))
    out.push_back(dealii::Utilities::string_to_double(v));
  std::sort(out.begin(), out.end());
  return out;
}
long SceneParameters::get_integer(const std::string& path) const {
  return converted(path, [&](const std::string& k) { return ph_.get_integer(k); });
}
bool SceneParameters::get_bool(const std::string& path) const {
  return converted(path, [&](const std::string& k) { return ph_.get_bool(k); });
}
std::string SceneParameters::get(const std::string& path) const {
  return in_subsection(ph_, path, [&](const std::string& k) { return ph_.get(k); });
}

int SceneParameters::locate(const std::string& path) const {
  if (file_.empty()) return 0;
  const auto parts = split_path(path);
  const std::vector<std::string> sub(parts.begin(), parts.end() - 1);
  int found = 0;
  walk_prm(file_, [&](PrmLine kind, const std::vector<std::string>& stack, const std::string& name,
                      int n) {
    if (kind == PrmLine::kSet && name == parts.back() && stack == sub) found = n;
    return found > 0;
  });
  return found;
}

InputError SceneParameters::invalid(const std::string& path, const std::string& what) const {
  for (const auto& s : set_sources_)
    if (s == path) return InputError(what, "--set", 0, path);
  const int line = locate(path);
  return InputError(what, line > 0 ? file_ : (file_.empty() ? "defaults" : file_), line, path);
}

double SceneParameters::positive(const std::string& path, bool allow_zero) const {
  const double v = get_double(path);
  if (allow_zero ? v < 0 : v <= 0)
    throw invalid(path,
                  std::string("must be ") + (allow_zero ? ">= 0" : "> 0") + ", got " + get(path));
  return v;
}

std::string SceneParameters::to_prm() const {
  std::ostringstream os;
  ph_.print_parameters(os, dealii::ParameterHandler::OutputStyle::PRM);
  return os.str();
}

} // namespace mesogran::app
