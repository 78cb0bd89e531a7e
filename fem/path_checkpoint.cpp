#include "fem/path_checkpoint.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "base/durable.hpp"
#include "base/error.hpp"

namespace mesogran::fem {

namespace {

struct Progress {
  int slot = -1, ranks = 0;
  long steps = 0;
  std::string fingerprint;
};

// The record's lines: a title, then "slot", "steps", "ranks" and "setup" with their values.
Progress read_progress(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("no checkpoint to resume from", path, 0, "--resume");
  Progress p;
  std::string line, key;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    std::istringstream l(line);
    l >> key;
    if (key == "slot")
      l >> p.slot;
    else if (key == "steps")
      l >> p.steps;
    else if (key == "ranks")
      l >> p.ranks;
    else if (key == "setup")
      std::getline(l >> std::ws, p.fingerprint);
    if (l.fail()) throw InputError("the checkpoint record cannot be read", path, n, key);
  }
  if (p.slot < 0 || p.slot > 1 || p.ranks < 1)
    throw InputError("the checkpoint record has no slot or ranks", path, 0, "--resume");
  return p;
}

} // namespace

PathCheckpointFolder::PathCheckpointFolder(std::string dir, MPI_Comm comm)
    : dir_(std::move(dir)), comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
  if (exists(dir_)) slot_ = read_progress(progress()).slot;
}

bool PathCheckpointFolder::exists(const std::string& dir) {
  return std::filesystem::exists(dir + "/progress");
}

void PathCheckpointFolder::write(long steps, const std::string& fingerprint,
                                 const std::function<void(const std::string&)>& pieces) {
  const int slot = slot_ == 0 ? 1 : 0;
  const std::string prefix = dir_ + "/slot" + std::to_string(slot) + "_";
  int failed = 0;
  std::string why;
  try {
    pieces(prefix);
  } catch (const std::exception& e) { // any rank's failure, before the others wait on it
    failed = 1, why = e.what();
  }
  int any = 0;
  // Every piece is on disk, or none counts.
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, comm_);
  if (any)
    throw IoError("a piece of the checkpoint was not written" + (why.empty() ? "" : ": " + why),
                  prefix);
  if (rank_ == 0)
    io::replace_file(progress(), [&](const std::string& tmp) {
      std::ofstream f(tmp);
      f << "mesogran path checkpoint\nslot " << slot << "\nsteps " << steps << "\nranks " << ranks_
        << "\nsetup " << fingerprint << "\n";
      f.close();
      if (!f) throw IoError("cannot write the checkpoint record", tmp);
    });
  MPI_Barrier(comm_); // the record names the new slot before any rank overwrites the old one
  slot_ = slot;
}

std::string PathCheckpointFolder::newest(const std::string& fingerprint, long& steps) const {
  const Progress p = read_progress(progress());
  if (p.ranks != ranks_)
    throw InputError("the checkpoint was written by " + std::to_string(p.ranks) +
                         " ranks; resume it with as many (mpirun -n " + std::to_string(p.ranks) +
                         ")",
                     progress(), 0, "--resume");
  if (p.fingerprint != fingerprint)
    throw InputError("the checkpoint is of another setup (" + p.fingerprint +
                         ") than this run's (" + fingerprint + ")",
                     progress(), 0, "--resume");
  steps = p.steps;
  return dir_ + "/slot" + std::to_string(p.slot) + "_";
}

PathRecorder::PathRecorder(const RunCheckpoints& ck, std::string fingerprint, MPI_Comm comm)
    : ck_(ck), fingerprint_(std::move(fingerprint)), start_(std::chrono::steady_clock::now()) {
  if (!ck_.dir.empty()) folder_ = std::make_unique<PathCheckpointFolder>(ck_.dir, comm);
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  root_ = rank == 0;
}

void PathRecorder::progress(std::size_t steps, const std::string& what, unsigned iterations) const {
  if (!root_ || !ck_.progress) return;
  char tail[96];
  std::snprintf(tail, sizeof tail, ", %u Newton iterations so far, %.0f s", iterations, elapsed());
  ck_.progress("step " + std::to_string(steps) + ": " + what + tail);
}

double PathRecorder::elapsed() const {
  return before_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::vector<std::string> PathCheckpointFolder::every_rank(const std::string& prefix,
                                                          const std::string& stem) const {
  std::vector<std::string> files;
  for (int r = 0; r < ranks_; ++r)
    files.push_back(prefix + stem + "_" + std::to_string(r) + ".bin");
  return files;
}

std::string PathCheckpointFolder::this_rank(const std::string& prefix,
                                            const std::string& stem) const {
  return prefix + stem + "_" + std::to_string(rank_) + ".bin";
}

} // namespace mesogran::fem
