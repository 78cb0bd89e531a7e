#include "fem/collective.hpp"

#include <deal.II/base/mpi.h>

#include <string>

#include "base/error.hpp"

namespace mesogran::fem {

namespace {
enum Kind : int { kNone = 0, kInput, kIo, kNumerical };
} // namespace

void on_every_rank(MPI_Comm comm, const std::function<void()>& f) {
  int kind = kNone, line = 0;
  std::string what, file, key; // file: an IoError's path
  try {
    f();
  } catch (const InputError& e) {
    kind = kInput, what = e.what(), file = e.file(), line = e.line(), key = e.key();
  } catch (const IoError& e) {
    kind = kIo, what = e.what(), file = e.path();
    if (what.rfind(file + ": ", 0) == 0) what.erase(0, file.size() + 2); // its constructor's prefix
  } catch (const std::exception& e) {
    kind = kNumerical, what = e.what();
  }
  const unsigned rank = dealii::Utilities::MPI::this_mpi_process(comm);
  const unsigned ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
  const unsigned first = dealii::Utilities::MPI::min(kind != kNone ? rank : ranks, comm);
  if (first == ranks) return;
  // The failing rank's words, on every rank.
  kind = dealii::Utilities::MPI::broadcast(comm, kind, first);
  line = dealii::Utilities::MPI::broadcast(comm, line, first);
  what = dealii::Utilities::MPI::broadcast(comm, what, first);
  file = dealii::Utilities::MPI::broadcast(comm, file, first);
  key = dealii::Utilities::MPI::broadcast(comm, key, first);
  if (first != rank) what += " (on rank " + std::to_string(first) + ")";
  if (kind == kInput) throw InputError(what, file, line, key);
  if (kind == kIo) throw IoError(what, file);
  throw NumericalError(what);
}

} // namespace mesogran::fem
