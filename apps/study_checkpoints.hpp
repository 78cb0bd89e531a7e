// The checkpoints of a localisation study (apps/localisation_study.hpp) in its folder:
// DIR/checkpoint/study.json (what a resume must repeat), one JSON per finished run, and the
// checkpoint folder of the run in progress (fem/path_checkpoint.hpp). A study interrupted by
// SIGINT / SIGTERM goes on with the same command and --resume DIR in place of --fields DIR:
// finished runs are read back, the interrupted one continues from its checkpoint.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

#include "fem/path_checkpoint.hpp"

namespace mesogran::app {

// A run's name in the folder: classical_N or second_gradient_DD_N (its point field's stem).
std::string run_tag(double D, unsigned n);

class StudyCheckpoints {
public:
  // dir "": no checkpoints. resume: study must equal DIR/checkpoint/study.json (else InputError,
  // key --resume, naming the first entry that differs). Touches nothing: call it before the
  // study's folder is taken, so that a refused resume leaves the folder as it was.
  StudyCheckpoints(std::string dir, bool resume, nlohmann::json study, unsigned every, bool root);
  // Once the folder is taken: writes the record of a new study (root) and installs the stop
  // handlers.
  void begin() const;
  bool enabled() const { return !dir_.empty(); }
  // The JSON of run tag when a resumed study had finished it.
  std::optional<nlohmann::json> finished(const std::string& tag) const;
  // The checkpoints of run tag (its folder made; resumed when it holds one) and its progress
  // lines, "<tag> step N: ...", on stderr. Collective.
  fem::RunCheckpoints run(const std::string& tag) const;
  // Keeps the finished run's JSON and removes its path's checkpoint (root).
  void finish(const std::string& tag, const nlohmann::json& run) const;
  // Says on standard error (root) where the interrupted run tag stopped and how to go on.
  void interrupted(const std::string& tag, std::size_t steps) const;

private:
  std::string checkpoint() const { return dir_ + "/checkpoint"; }
  std::string dir_;
  nlohmann::json study_;
  bool resume_, root_;
  unsigned every_;
};

} // namespace mesogran::app
