// A piece of work that may fail on one rank only (reading its share of a checkpoint) made to
// fail on all of them: otherwise the failing rank aborts the job and the others, waiting in
// the next collective call, never report why, and the run folder keeps saying "running".
#pragma once

#include <mpi.h>

#include <functional>

namespace mesogran::fem {

// Runs f on every rank of comm (collective). If it throws on any rank, every rank throws the
// lowest failing rank's error, of its type (InputError with its file, line and key; IoError
// with its path; NumericalError; any other std::exception as NumericalError).
void on_every_rank(MPI_Comm comm, const std::function<void()>& f);

} // namespace mesogran::fem
