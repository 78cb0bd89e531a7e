// The REV envelope of a multiscale run (issue 19, item 1): every sample of the REV library,
// off the mesh, driven step by step along the run's mean path, so that a run's stress can be
// read against the REV-to-REV scatter at the same strain. Each witness gets the area mean of
// the Gauss points' displacement-gradient increments; a stress component may instead be held
// at a target (the biaxial's lateral confinement), its strain then found by a secant search,
// so that the witnesses are the element tests of a homogeneous sample.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "coupling/rev.hpp"

namespace mesogran::coupling {

struct EnvelopeSettings {
  RevDriving driving;
  int threads = 1;
  // A held component is met when |sigma - target| <= tolerance |target| (above the REV's
  // stress noise: 400 grains fluctuate by about 0.1-0.5 %), within max_calls REV runs.
  double tolerance = 5e-3;
  int max_calls = 6;
};

// The witnesses' stresses after a step, each and as statistics over the library.
struct EnvelopeStep {
  std::vector<Matrix2> stress; // per witness, tension positive, Pa
  long calls = 0;              // REV runs of the step, all witnesses
  int unmet = 0;               // witnesses whose held component missed its tolerance
};

class RevEnvelope {
public:
  // samples: the library, in sample order; owned: the indices this rank drives (all on one
  // rank; k mod ranks on several).
  RevEnvelope(const std::vector<dem::Simulation>& samples, std::vector<unsigned> owned,
              EnvelopeSettings settings);

  // Drives every owned witness by dgrad (extension positive; its skew part spins the cell).
  // With hold_xx, sigma_xx is held at that value (Pa, tension positive) instead: the xx
  // component of the increment is searched, from dgrad's as the first guess. Throws
  // dem::NumericalError when a witness blows up.
  EnvelopeStep advance(const Matrix2& dgrad, std::optional<double> hold_xx);

  const std::vector<unsigned>& owned() const { return owned_; }
  const std::vector<Rev>& witnesses() const { return witnesses_; }

  // The owned witnesses into one HDF5 file (sample index beside each).
  void save(const std::string& path) const;
  // Replaces the owned witnesses by those of save() in any of paths (any rank count before).
  void load(const std::vector<std::string>& paths);

private:
  std::vector<unsigned> owned_;
  std::vector<Rev> witnesses_;
  std::vector<double> lateral_ratio_; // last step's xx over yy increment, the next guess
  EnvelopeSettings settings_;
};

} // namespace mesogran::coupling
