// MPI (and PETSc, through deal.II) for the commands that need them, `slope` and `verify`, for
// the scope of the object: the DEM scenes run without MPI. One per process.
#pragma once

#include <deal.II/base/mpi.h>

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

} // namespace mesogran::app
