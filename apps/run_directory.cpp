#include "apps/run_directory.hpp"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <sys/file.h>
#include <unistd.h>

#include "base/error.hpp"

#include "dem/io/output.hpp"

namespace mesogran::app {

namespace fs = std::filesystem;

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) {
  g_stop.store(true);
}
std::string g_unfinished; // folder whose status says "running"

constexpr const char* kLock = "lock";

// True when a live process holds dir's lock (an flock: released when its holder dies).
bool locked_by_another(const std::string& dir) {
  const int fd = ::open((fs::path(dir) / kLock).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false; // no lock file: no run of this build has used the folder
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);
  return held;
}

// True when dir holds nothing but, perhaps, its lock (a run that stopped before its status).
bool holds_nothing(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kLock) return false;
  return !ec;
}

// The command-line key an error about the folder names.
const char* folder_key(FolderUse use) {
  return use == FolderUse::kNew || use == FolderUse::kOverwrite ? "--out" : "--resume";
}
} // namespace

std::string read_status(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "status");
  std::string line;
  std::getline(in, line);
  return line;
}

std::string RunDirectory::refusal(const std::string& dir, FolderUse use) {
  if (dir.empty()) return "the output folder name is empty";
  std::error_code ec;
  const auto st = fs::status(dir, ec);
  const bool exists = fs::exists(st);
  if (exists && !fs::is_directory(st)) return "exists and is not a folder";
  if (exists && locked_by_another(dir))
    return "is in use by a running mesogran process: wait for it, or stop it (SIGINT writes its "
           "checkpoint) and then resume";
  if (use == FolderUse::kResume || use == FolderUse::kExtend) {
    if (!exists) return "no such run folder";
    const std::string status = read_status(dir);
    if (status.empty()) return "not a mesogran run folder (no status file)";
    if (status == "completed" && use == FolderUse::kResume)
      return "this run is completed: nothing to resume (start a new run with --out, or change its "
             "end and resume an interrupted one)";
    return "";
  }
  if (!exists) {
    // The nearest existing parent must be a writable folder.
    fs::path p = fs::absolute(dir, ec).parent_path();
    while (!p.empty() && !fs::exists(p, ec))
      p = p.parent_path();
    if (p.empty() || !fs::is_directory(p, ec))
      return "cannot be created: " + p.string() + " is not a folder";
    if (::access(p.c_str(), W_OK) != 0)
      return "cannot be created in " + p.string() + ": " + std::strerror(errno);
    return "";
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    return std::string("is not writable: ") + std::strerror(errno);
  if (holds_nothing(dir)) return "";
  if (use == FolderUse::kNew) {
    const std::string status = read_status(dir);
    return "is not empty" +
           (status.empty() ? std::string() : " (a run that says '" + status + "')") +
           ": choose another --out, continue an interrupted run with --resume, or replace an "
           "earlier run with --overwrite";
  }
  if (read_status(dir).empty())
    return "is not empty and is not a mesogran run folder (no status file): --overwrite clears "
           "only run folders";
  return "";
}

void RunDirectory::require(const std::string& dir, FolderUse use) {
  const std::string why = refusal(dir, use);
  if (!why.empty()) throw InputError(why, dir, 0, folder_key(use));
}

RunDirectory::RunDirectory(std::string dir, FolderUse use) : dir_(std::move(dir)) {
  require(dir_, use);
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw InputError("cannot create the output folder: " + ec.message(), dir_, 0, "--out");
  // Locked before anything in it changes: of two runs given one folder at once, one takes it.
  lock_.fd = ::open(file(kLock).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_.fd < 0)
    throw IoError(std::string("cannot create the folder's lock: ") + std::strerror(errno),
                  file(kLock));
  if (::flock(lock_.fd, LOCK_EX | LOCK_NB) != 0)
    throw InputError("is in use by a running mesogran process (it took the folder just now)", dir_,
                     0, folder_key(use));
  if (use == FolderUse::kOverwrite)
    for (const auto& e : fs::directory_iterator(dir_)) {
      if (e.path().filename() == kLock) continue; // another file would be another lock
      fs::remove_all(e.path(), ec);
      if (ec) throw IoError("cannot clear the folder for --overwrite: " + ec.message(), e.path());
    }
  io::write_atomically(file("status"), "running\n");
  g_unfinished = dir_;
}

RunDirectory::Lock::~Lock() {
  if (fd >= 0) ::close(fd);
}

std::string RunDirectory::file(const std::string& name) const {
  return (fs::path(dir_) / name).string();
}

void RunDirectory::finish(const std::string& status) const {
  if (g_unfinished == dir_) g_unfinished.clear();
  io::write_atomically(file("status"), status + "\n");
}

void RunDirectory::mark_failed(const std::string& dir, const std::string& why) {
  if (g_unfinished == dir) g_unfinished.clear();
  io::write_atomically((fs::path(dir) / "status").string(), "failed: " + why + "\n");
}

std::string unfinished_run() {
  return g_unfinished;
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
  if (now - last_ < std::chrono::seconds(1) && !recent_.empty()) return;
  last_ = now;
  // Rate and time left from this phase's last two minutes: not the whole run's elapsed time
  // (a preparation, a busy spell or a resume before it say nothing of what is left).
  constexpr double kWindow = 120; // s
  if (phase != phase_) recent_.clear(), phase_ = phase;
  recent_.push_back({now, fraction, steps});
  while (recent_.size() > 2 && std::chrono::duration<double>(now - recent_[1].t).count() > kWindow)
    recent_.pop_front();
  const Sample& old = recent_.front();
  const double span = std::chrono::duration<double>(now - old.t).count();
  const double rate = span > 0 ? static_cast<double>(steps - old.steps) / span : 0.0;
  const double gained = fraction - old.fraction;
  if (fraction > 1e-6 && gained > 1e-9 && span > 0)
    std::fprintf(stderr, "\r[%-11s] %5.1f%%  %9.0f steps/s  %6.0f s left   ", phase.c_str(),
                 100.0 * fraction, rate, span * (1.0 - fraction) / gained);
  else if (fraction > 1e-6)
    std::fprintf(stderr, "\r[%-11s] %5.1f%%  %9.0f steps/s     ... s left   ", phase.c_str(),
                 100.0 * fraction, rate);
  else
    std::fprintf(stderr, "\r[%-11s]   ...   %9.0f steps/s  step %ld          ", phase.c_str(), rate,
                 steps);
  std::fflush(stderr);
}

void Progress::done() {
  if (enabled_) std::fprintf(stderr, "\n");
}

} // namespace mesogran::app
