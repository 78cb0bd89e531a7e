// Boundary conditions shared by the plane-strain solvers (QuasiStaticSolid, SecondGradientSolid):
// the Dirichlet lines of DisplacementBCs on the displacement components of any FESystem whose
// components 0 and 1 are u, and the boundary tractions of a cell.
#pragma once

#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/petsc_vector.h>
#include <deal.II/lac/vector.h>

#include <vector>

#include "fem/solid.hpp"

namespace mesogran::fem {

// Adds to c (reinit on the relevant dofs) a line for every boundary dof of bcs not yet
// constrained: the change from the committed displacement committed (ghosted) to the BC's
// value when inhomogeneous, else zero; a BC with `where` only at the support points it accepts.
void add_displacement_constraints(const dealii::DoFHandler<2>& dof,
                                  const std::vector<DisplacementBC>& bcs,
                                  const dealii::IndexSet& relevant,
                                  const dealii::PETScWrappers::MPI::Vector& committed,
                                  bool inhomogeneous, dealii::AffineConstraints<double>& c);

// The BCs of a moving boundary's unit motion: bcs with boundary bc's value the direction and
// every other value dropped (held at the committed displacement), for arc-length and
// dissipation control.
std::vector<DisplacementBC> unit_motion_bcs(std::vector<DisplacementBC> bcs, unsigned bc,
                                            const Vec2& direction);

// Adds the tractions acting on the boundary faces of cell to cell_rhs (u the displacement
// view of ffv's element) and their squared magnitudes to f_ext2. configuration (ghosted total
// displacement; ffv with gradients): on the moved boundary, its point, normal and length
// (updated Lagrangian); null: on the reference one. cell_matrix (with configuration): minus
// the change of those forces with the displacement is added to it (the follower part of the
// tangent; the traction's own change with the point and the normal by central differences).
void add_tractions(const typename dealii::DoFHandler<2>::active_cell_iterator& cell,
                   dealii::FEFaceValues<2>& ffv, const dealii::FEValuesExtractors::Vector& u,
                   const std::vector<TractionBC>& tractions, dealii::Vector<double>& cell_rhs,
                   double& f_ext2,
                   const dealii::PETScWrappers::MPI::Vector* configuration = nullptr,
                   dealii::FullMatrix<double>* cell_matrix = nullptr);

} // namespace mesogran::fem
