// A solid's committed solution in a checkpoint file, cell by cell: each locally owned cell's
// dof values of the total solution, of the last step and (optionally) of a held imbalance,
// and its points' committed states, keyed by the cell's id so that any partition of the same
// mesh reads them back. One file per rank; QuasiStaticSolid and SecondGradientSolid share it.
#pragma once

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/lac/petsc_vector.h>

#include <map>
#include <string>
#include <vector>

#include "fem/point_history.hpp"

namespace mesogran::fem {

struct SavedCell {
  std::vector<double> values, step, imbalance; // step, imbalance: empty when not kept
  std::vector<MaterialState> states;
};
struct SavedCells {
  std::map<std::string, SavedCell> cells; // by cell id
  double last_dissipation = 0; // plastic work of the last committed step, J/m (0: not kept)
};

// Writes this rank's locally owned cells of dof (total, last and imbalance ghosted; imbalance
// may be null: none held) with the committed states of history and the last step's plastic
// work (the same on every rank), through path.tmp, fsync and a rename (base/durable.hpp). Throws
// IoError when the write fails (the previous file at path is then intact).
void save_cells(const std::string& path, const dealii::DoFHandler<2>& dof,
                const dealii::PETScWrappers::MPI::Vector& total,
                const dealii::PETScWrappers::MPI::Vector& last,
                const dealii::PETScWrappers::MPI::Vector* imbalance, const PointStorage& history,
                double last_dissipation = 0);

// Reads the files of save_cells (those of every rank that wrote them) for cells of
// points_per_cell points. Throws InputError (key --resume) for a file that cannot be read or
// was written for another element or quadrature.
SavedCells read_cells(const std::vector<std::string>& paths, unsigned points_per_cell);
// Whether any rank's saved cells hold an imbalance (collective).
bool holds_imbalance(const SavedCells& saved, MPI_Comm comm);

// Sets total, last (and imbalance, when not null) and the committed and trial states of history
// on every locally owned cell of dof from saved; the vectors are compressed. Throws InputError
// (key --resume) when a cell is missing or has another number of dofs.
void restore_cells(const SavedCells& saved, const dealii::DoFHandler<2>& dof,
                   dealii::PETScWrappers::MPI::Vector& total,
                   dealii::PETScWrappers::MPI::Vector& last,
                   dealii::PETScWrappers::MPI::Vector* imbalance, PointStorage& history);

} // namespace mesogran::fem
