// Per-quadrature-point history (deal.II step-44 style, stored in a CellDataStorage): the
// state committed at the last converged load step and the trial state of the current one.
// A Newton iteration updates the trial state from the committed one; a converged step
// commits it, a failed step (the load step is cut) reverts it.
#pragma once

#include "fem/constitutive.hpp"

namespace mesogran::fem {

struct PointHistory {
  MaterialState committed;
  MaterialState trial;
  // Trial state, stress and tangent for the total strain increment of the current step.
  MaterialResponse update(const ConstitutiveLaw& law, const Tensor2& strain_increment) {
    MaterialResponse r = law.update(committed, strain_increment);
    trial = r.state;
    return r;
  }
  void commit() { committed = trial; }
  void revert() { trial = committed; }
  // Checkpoints hold the committed state only: a restart begins a load step.
  template <class Archive> void serialize(Archive& ar, const unsigned int /*version*/) {
    ar& committed;
    if (Archive::is_loading::value) trial = committed;
  }
};

} // namespace mesogran::fem
