// A folder of two-slot checkpoints for a followed path (fem/slope_localisation.hpp,
// RunCheckpoints): each checkpoint's pieces (every rank's files) go into the slot not named by
// the progress record, and only then does rank 0 rename a new record naming that slot, so
// that a kill during a write leaves the last whole checkpoint readable.
#pragma once

#include <mpi.h>

#include <functional>
#include <string>
#include <vector>

namespace mesogran::fem {

class PathCheckpointFolder {
public:
  // dir must exist (collective over comm only in write()).
  PathCheckpointFolder(std::string dir, MPI_Comm comm);
  // Whether dir has a progress record.
  static bool exists(const std::string& dir);
  // Writes a checkpoint after `steps` converged steps of a path whose setup reads
  // `fingerprint`: pieces(prefix) writes this rank's files, named prefix + a stem; collective.
  // Throws IoError when a write fails (the previous checkpoint then stays the newest).
  void write(long steps, const std::string& fingerprint,
             const std::function<void(const std::string& prefix)>& pieces);
  // The newest checkpoint's prefix (for the pieces of write()) and steps; throws InputError
  // (key --resume) when there is none, or it was written for another fingerprint or another
  // number of ranks.
  std::string newest(const std::string& fingerprint, long& steps) const;
  // prefix + stem + "_<r>.bin" for every rank r: the files of one piece.
  std::vector<std::string> every_rank(const std::string& prefix, const std::string& stem) const;
  // prefix + stem + "_<this rank>.bin".
  std::string this_rank(const std::string& prefix, const std::string& stem) const;

private:
  std::string progress() const { return dir_ + "/progress"; }
  std::string dir_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  int slot_ = -1; // slot of the newest checkpoint (-1: none yet)
};

} // namespace mesogran::fem
