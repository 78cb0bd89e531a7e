// The output folder of one run: status marker, effective parameters, progress line,
// and the SIGINT/SIGTERM flag that asks the time loop for a checkpoint and a clean exit.
#pragma once

#include <chrono>
#include <string>

namespace mesogran::app {

class RunDirectory {
public:
  // Creates dir; writes DIR/status = "running" (a run is complete only when it says so).
  explicit RunDirectory(std::string dir);
  const std::string& path() const { return dir_; }
  std::string file(const std::string& name) const;
  // Final status line: "completed", "interrupted (checkpoint written)" or "failed: why".
  void finish(const std::string& status) const;

private:
  std::string dir_;
};

// Installs SIGINT/SIGTERM handlers that only set a flag.
void install_stop_handlers();
// True once SIGINT or SIGTERM was received.
bool stop_requested();

// Progress on standard error: percent, steps per second, estimated time left.
class Progress {
public:
  explicit Progress(bool enabled)
      : enabled_(enabled), start_(std::chrono::steady_clock::now()), last_(start_) {}
  // fraction in [0, 1] of the whole run (<= 0: unknown, e.g. preparation), steps so far.
  void update(double fraction, long steps, const std::string& phase);
  void done();

private:
  bool enabled_;
  std::chrono::steady_clock::time_point start_, last_{};
  long steps0_ = -1;
};

} // namespace mesogran::app
