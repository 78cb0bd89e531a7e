// The project's error types, shared by every library (dem, analysis, fem, coupling, apps), and
// error handling in two kinds, after MFEM's general/error.hpp:
//  - checks that always run, for what a user can get wrong (input, numerical blow-up);
//  - debug-only invariants (MESOGRAN_ASSERT), compiled out of Release builds.
// Each type maps to one exit code of the program (apps/main.cpp, docs/usage.md).
#pragma once

#include <stdexcept>
#include <string>

namespace mesogran {

// Bad user input; where() names the file, line and key when known.
class InputError : public std::runtime_error {
public:
  InputError(const std::string& what, std::string file = {}, int line = 0, std::string key = {})
      : std::runtime_error(what), file_(std::move(file)), line_(line), key_(std::move(key)) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  // "file:line: key: what", omitting the parts that are unknown.
  std::string where() const;

private:
  std::string file_;
  int line_;
  std::string key_;
};

// A write or read of an output file failed (disk full, file size limit, permissions);
// path() names the file. Runs end with exit code 5 and their previous checkpoint intact.
class IoError : public std::runtime_error {
public:
  IoError(const std::string& what, std::string path)
      : std::runtime_error(path + ": " + what), path_(std::move(path)) {}
  const std::string& path() const { return path_; }

private:
  std::string path_;
};

// A preparation that stopped before its targets (pressure, equilibrium, step budget).
class PreparationError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

// The simulation left its domain of validity (NaN, overlap blow-up, lost grain, dt too large).
class NumericalError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

namespace detail {
// The InputError of a failed MESOGRAN_REQUIRE: msg, then the condition and its source location.
[[noreturn]] void require_failed(const std::string& msg, const char* cond, const char* file,
                                 int line);
} // namespace detail

} // namespace mesogran

// Always-on check of user input or run-time state: throws InputError whose message ends with
// "(check 'cond' failed at dem/simulation.cpp:24)" (paths relative to the source tree).
#define MESOGRAN_REQUIRE(cond, msg)                                                                \
  do {                                                                                             \
    if (!(cond)) ::mesogran::detail::require_failed(msg, #cond, __FILE__, __LINE__);               \
  } while (false)

#ifdef NDEBUG
#define MESOGRAN_ASSERT(cond) ((void)0)
#else
#include <cstdio>
#include <cstdlib>
#define MESOGRAN_ASSERT(cond)                                                                      \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      std::fprintf(stderr, "%s:%d: invariant failed: %s\n", __FILE__, __LINE__, #cond);            \
      std::abort();                                                                                \
    }                                                                                              \
  } while (false)
#endif
