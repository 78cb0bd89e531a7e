// MPI (and PETSc, through deal.II) for the commands that need them, `slope` and `verify`, for
// the scope of the object: the DEM scenes run without MPI. One per process.
#pragma once

#include <deal.II/base/mpi.h>

#include <sys/resource.h>

#include <vector>

namespace mesogran::app {

class MpiSession {
public:
  MpiSession() : argv_(args_), mpi_(argc_, argv_, 1) {}
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

private:
  // MPI_Init wants argc and argv; the command line is CLI11's, so give the program name only.
  int argc_ = 1;
  char name_[9] = "mesogran";
  char* args_[2] = {name_, nullptr};
  char** argv_;
  dealii::Utilities::MPI::MPI_InitFinalize mpi_;
};

// Each rank's peak resident memory so far (MB; the process's, since it started), on every
// rank: a study's memory per REV is read from runs of different sizes (collective).
inline std::vector<double> peak_rss_mb(MPI_Comm comm) {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return dealii::Utilities::MPI::all_gather(comm, static_cast<double>(ru.ru_maxrss) / 1024.0);
}

} // namespace mesogran::app
