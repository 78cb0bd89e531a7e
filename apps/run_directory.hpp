// The output folder of one run: who may use it (a new run, an explicit overwrite, a resume),
// the status marker, the progress line, and the SIGINT/SIGTERM flag that asks the time loop
// for a checkpoint and a clean exit.
#pragma once

#include <chrono>
#include <deque>
#include <string>

namespace mesogran::app {

// How a run takes its folder (docs: README "Run folders").
enum class FolderUse {
  kNew,       // absent or empty; anything else is refused
  kOverwrite, // --overwrite: an earlier run folder (it has a status file) is cleared first
  kResume,    // --resume: an earlier run, not completed, with its checkpoint
  kExtend     // --resume with a later end of the loading: a completed run may go on too
};

class RunDirectory {
public:
  // Why dir cannot be used that way ("" if it can); touches nothing.
  static std::string refusal(const std::string& dir, FolderUse use);
  // Throws InputError (key --out or --resume) with refusal(dir, use), if any; touches nothing.
  static void require(const std::string& dir, FolderUse use);
  // Takes dir (throws InputError with refusal()), locks it (DIR/lock, held while this object
  // lives and released by the system when the process dies, so a crashed run's folder can be
  // resumed and a live one's cannot be taken), clears it for kOverwrite, writes
  // DIR/status = "running": a run is complete only when it says so.
  RunDirectory(std::string dir, FolderUse use);
  const std::string& path() const { return dir_; }
  std::string file(const std::string& name) const;
  // Final status line: "completed", "interrupted (checkpoint written)" or "failed: why".
  void finish(const std::string& status) const;
  // Writes "failed: why" as the status of dir (main, when an exception ended the run).
  static void mark_failed(const std::string& dir, const std::string& why);

private:
  // The descriptor holding DIR/lock; closing it releases the lock (the file stays: removing
  // it would race a new taker, who would lock another file).
  struct Lock {
    int fd = -1;
    Lock() = default;
    Lock(const Lock&) = delete;
    Lock& operator=(const Lock&) = delete;
    ~Lock();
  };
  std::string dir_;
  Lock lock_;
};

// The folder of the run in progress whose status is still "running" (or ""): main writes
// "failed: why" there when an exception ends the program.
std::string unfinished_run();
// The status file of dir ("" if none), without its newline.
std::string read_status(const std::string& dir);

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
  struct Sample {
    std::chrono::steady_clock::time_point t;
    double fraction;
    long steps;
  };
  bool enabled_;
  std::chrono::steady_clock::time_point start_, last_{};
  std::deque<Sample> recent_; // one per second, the last kWindow seconds of this phase
  std::string phase_;
};

} // namespace mesogran::app
