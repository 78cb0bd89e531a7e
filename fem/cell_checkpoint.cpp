#include "fem/cell_checkpoint.hpp"
#include "fem/collective.hpp"

#include <boost/archive/binary_iarchive.hpp>
#include <boost/archive/binary_oarchive.hpp>
#include <boost/serialization/utility.hpp>
#include <boost/serialization/vector.hpp>

#include <algorithm>
#include <fstream>

#include "base/durable.hpp"
#include "base/error.hpp"

namespace mesogran::fem {

void save_cells(const std::string& path, const dealii::DoFHandler<2>& dof,
                const dealii::PETScWrappers::MPI::Vector& total,
                const dealii::PETScWrappers::MPI::Vector& last,
                const dealii::PETScWrappers::MPI::Vector* imbalance, const PointStorage& history,
                double last_dissipation) {
  std::vector<std::string> ids;
  std::vector<std::vector<double>> values, steps, held;
  std::vector<MaterialState> states;
  dealii::Vector<double> local(dof.get_fe().n_dofs_per_cell());
  for (const auto& cell : dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    ids.push_back(cell->id().to_string());
    cell->get_dof_values(total, local);
    values.emplace_back(local.begin(), local.end());
    cell->get_dof_values(last, local);
    steps.emplace_back(local.begin(), local.end());
    if (imbalance) {
      cell->get_dof_values(*imbalance, local);
      held.emplace_back(local.begin(), local.end());
    }
    for (const auto& p : history.get_data(cell))
      states.push_back(p->committed);
  }
  io::replace_file(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    {
      // The last step, the held imbalance (empty: none) and the last step's plastic work after
      // the states: checkpoints written before they were kept end before them.
      boost::archive::binary_oarchive ar(f);
      ar << ids << values << states << steps << held << last_dissipation;
    }
    f.close();
    // A full disk shows here, before the rename could replace the previous checkpoint.
    if (!f) throw IoError("cannot write the continuum checkpoint", tmp);
  });
}

SavedCells read_cells(const std::vector<std::string>& paths, unsigned nq) {
  SavedCells saved;
  for (const std::string& path : paths) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw InputError("cannot read the continuum checkpoint", path, 0, "--resume");
    std::vector<std::string> ids;
    std::vector<std::vector<double>> values, steps, held;
    std::vector<MaterialState> states;
    double dissipated = 0;
    try {
      boost::archive::binary_iarchive ar(f);
      ar >> ids >> values >> states;
      try {
        ar >> steps;
      } catch (const boost::archive::archive_exception&) {
        steps.clear(); // an older checkpoint: no last step
      }
      try {
        if (!steps.empty()) ar >> held;
      } catch (const boost::archive::archive_exception&) {
        held.clear(); // none held, or a checkpoint written before it was kept
      }
      try {
        if (!steps.empty()) ar >> dissipated;
      } catch (const boost::archive::archive_exception&) {
        dissipated = 0; // a checkpoint written before it was kept
      }
    } catch (const boost::archive::archive_exception& e) {
      throw InputError(std::string("the continuum checkpoint cannot be read: ") + e.what(), path, 0,
                       "--resume");
    }
    if (states.size() != ids.size() * nq || values.size() != ids.size() ||
        (!steps.empty() && steps.size() != ids.size()) ||
        (!held.empty() && held.size() != ids.size()))
      throw InputError("the checkpoint has another quadrature or element than this mesh's", path, 0,
                       "--resume");
    saved.last_dissipation = std::max(saved.last_dissipation, dissipated);
    for (std::size_t c = 0; c < ids.size(); ++c)
      saved.cells[ids[c]] = {
          values[c], steps.empty() ? std::vector<double>() : steps[c],
          held.empty() ? std::vector<double>() : held[c],
          std::vector<MaterialState>(states.begin() + c * nq, states.begin() + (c + 1) * nq)};
  }
  return saved;
}

void restore_cells(const SavedCells& saved, const dealii::DoFHandler<2>& dof,
                   dealii::PETScWrappers::MPI::Vector& total,
                   dealii::PETScWrappers::MPI::Vector& last,
                   dealii::PETScWrappers::MPI::Vector* imbalance, PointStorage& history) {
  const dealii::IndexSet& owned = dof.locally_owned_dofs();
  std::vector<dealii::types::global_dof_index> dofs(dof.get_fe().n_dofs_per_cell());
  // A cell missing on one rank fails every rank before the collective compress below.
  on_every_rank(dof.get_communicator(), [&] {
    for (const auto& cell : dof.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      const auto it = saved.cells.find(cell->id().to_string());
      if (it == saved.cells.end() || it->second.values.size() != dofs.size())
        throw InputError("the checkpoint has no state for cell " + cell->id().to_string(), "", 0,
                         "--resume");
      const SavedCell& s = it->second;
      cell->get_dof_indices(dofs);
      for (unsigned i = 0; i < dofs.size(); ++i)
        if (owned.is_element(dofs[i])) {
          total[dofs[i]] = s.values[i];
          if (!s.step.empty()) last[dofs[i]] = s.step[i];
          if (imbalance && !s.imbalance.empty()) (*imbalance)[dofs[i]] = s.imbalance[i];
        }
      unsigned q = 0;
      for (const auto& p : history.get_data(cell))
        p->committed = p->trial = s.states[q++];
    }
  });
  total.compress(dealii::VectorOperation::insert);
  last.compress(dealii::VectorOperation::insert);
  if (imbalance) imbalance->compress(dealii::VectorOperation::insert);
}

bool holds_imbalance(const SavedCells& saved, MPI_Comm comm) {
  bool held = false;
  for (const auto& c : saved.cells)
    held = held || !c.second.imbalance.empty();
  return dealii::Utilities::MPI::max(held ? 1 : 0, comm) > 0;
}

} // namespace mesogran::fem
