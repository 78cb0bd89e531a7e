#include "apps/run_directory.hpp"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>

#include "dem/io/output.hpp"

namespace mesogran::app {

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) {
  g_stop.store(true);
}
} // namespace

RunDirectory::RunDirectory(std::string dir) : dir_(std::move(dir)) {
  std::filesystem::create_directories(dir_);
  io::write_atomically(file("status"), "running\n");
}

std::string RunDirectory::file(const std::string& name) const {
  return (std::filesystem::path(dir_) / name).string();
}

void RunDirectory::finish(const std::string& status) const {
  io::write_atomically(file("status"), status + "\n");
}

void install_stop_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool stop_requested() {
  return g_stop.load();
}

void Progress::update(double fraction, long steps, const std::string& phase) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (steps0_ < 0) steps0_ = steps;
  if (now - last_ < std::chrono::seconds(1)) return;
  last_ = now;
  const double el = std::chrono::duration<double>(now - start_).count();
  const double rate = el > 0 ? static_cast<double>(steps - steps0_) / el : 0.0;
  if (fraction > 1e-6)
    std::fprintf(stderr, "\r[%-11s] %5.1f%%  %9.0f steps/s  %6.0f s left   ", phase.c_str(),
                 100.0 * fraction, rate, el * (1.0 - fraction) / fraction);
  else
    std::fprintf(stderr, "\r[%-11s]   ...   %9.0f steps/s  step %ld          ", phase.c_str(), rate,
                 steps);
  std::fflush(stderr);
}

void Progress::done() {
  if (enabled_) std::fprintf(stderr, "\n");
}

} // namespace mesogran::app
