#include "apps/study_checkpoints.hpp"

#include <deal.II/base/mpi.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "apps/run_directory.hpp"
#include "base/error.hpp"
#include "dem/io/output.hpp"

namespace mesogran::app {

namespace {

// The first entry where a and b differ ("" if none), a.b.c for nested objects.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b,
                             const std::string& at = "") {
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : a.items()) {
      if (!b.contains(k)) return at + k;
      const std::string d = first_difference(v, b[k], at + k + ".");
      if (!d.empty()) return d;
    }
    for (const auto& [k, v] : b.items())
      if (!a.contains(k)) return at + k;
    return "";
  }
  return a == b ? "" : (at.empty() ? "(the whole)" : at.substr(0, at.size() - 1));
}

} // namespace

std::string run_tag(double D, unsigned n) {
  return (D > 0 ? "second_gradient_D" + std::to_string(std::lround(D)) : std::string("classical")) +
         "_" + std::to_string(n);
}

StudyCheckpoints::StudyCheckpoints(std::string dir, bool resume, nlohmann::json study,
                                   unsigned every, bool root)
    : dir_(std::move(dir)), study_(std::move(study)), resume_(resume), root_(root), every_(every) {
  if (dir_.empty() || !resume_) return;
  const std::string record = checkpoint() + "/study.json";
  std::ifstream in(record);
  nlohmann::json saved;
  try {
    saved = nlohmann::json::parse(in);
  } catch (const std::exception&) {
    throw InputError("no study to resume (or it cannot be read)", record, 0, "--resume");
  }
  const std::string d = first_difference(saved, study_);
  if (!d.empty())
    throw InputError("the study in the folder was run with another " + d +
                         ": repeat its command with --resume in place of --fields",
                     record, 0, "--resume");
}

void StudyCheckpoints::begin() const {
  if (dir_.empty()) return;
  if (!resume_ && root_) {
    std::filesystem::create_directories(checkpoint());
    io::write_atomically(checkpoint() + "/study.json", study_.dump(1) + "\n");
  }
  install_stop_handlers(); // from here SIGINT / SIGTERM ask for a checkpoint
}

std::optional<nlohmann::json> StudyCheckpoints::finished(const std::string& tag) const {
  const std::string done = checkpoint() + "/" + tag + ".json";
  if (!resume_ || !std::filesystem::exists(done)) return std::nullopt;
  std::ifstream in(done);
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw InputError(std::string("a finished run's record cannot be read: ") + e.what(), done, 0,
                     "--resume");
  }
}

fem::RunCheckpoints StudyCheckpoints::run(const std::string& tag) const {
  fem::RunCheckpoints ck;
  ck.progress = [tag](const std::string& line) {
    std::fprintf(stderr, "%s %s\n", tag.c_str(), line.c_str());
  };
  if (dir_.empty()) return ck;
  ck.dir = checkpoint() + "/" + tag;
  if (root_) std::filesystem::create_directories(ck.dir);
  MPI_Barrier(MPI_COMM_WORLD); // the folder exists before any rank writes into it
  ck.every = every_;
  ck.resume = resume_ && fem::PathCheckpointFolder::exists(ck.dir);
  ck.stop = [] {
    return dealii::Utilities::MPI::max(stop_requested() ? 1 : 0, MPI_COMM_WORLD) > 0;
  };
  return ck;
}

void StudyCheckpoints::finish(const std::string& tag, const nlohmann::json& run) const {
  if (dir_.empty() || !root_) return;
  io::write_atomically(checkpoint() + "/" + tag + ".json", run.dump(1) + "\n");
  std::error_code ec; // its result is on disk: the path's state is not needed
  std::filesystem::remove_all(checkpoint() + "/" + tag, ec);
}

void StudyCheckpoints::interrupted(const std::string& tag, std::size_t steps) const {
  if (root_)
    std::fprintf(stderr,
                 "interrupted at step %zu of %s: checkpoint written; continue with the same "
                 "command and --resume %s in place of --fields\n",
                 steps, tag.c_str(), dir_.c_str());
}

} // namespace mesogran::app
