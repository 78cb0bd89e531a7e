// Sample preparation protocols of the thesis as a resumable state machine: radius growth in
// a wall box to a confining pressure (§4.1.1, §5.1.1) or deposition under gravity (§5.1.3),
// then friction reduction to densify and a final equilibrium on the unbalanced force (2.30).
// One call per time step, so that scenes keep their progress line, checkpoints and SIGINT.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "dem/simulation.hpp"

namespace mesogran::dem {

enum class PrepPhase { kGrow = 0, kDeposit = 1, kReduceFriction = 2, kEquilibrate = 3, kDone = 4 };

struct PreparationSpec {
  bool gravity_deposition = false;    // false: radius growth in the walls; true: deposition
  double pressure = 1e5;              // Pa: growth target, then servo stress of every wall
  double pressure_tolerance = 0.01;   // wall stresses within this fraction of pressure
  double unbalanced_tolerance = 1e-5; // equilibrium when the unbalanced force (2.30) is below
  double initial_friction = 0.7002;   // mu = tan(phi) while growing / depositing (35 deg)
  double final_friction = 0.0;        // mu at the end of the reduction
  long reduction_steps = 20000;       // phi decreases linearly over this many steps
  // > 0: staged reduction instead: phi drops by this angle [rad], the sample is brought back to
  // equilibrium, its porosity is measured, and so on until target_porosity or final_friction.
  double friction_stage = 0;
  // >= 0: Cundall damping from the friction reduction on (a loose deposit needs heavy damping
  // to settle without compacting, its reduction a light one to equilibrate); < 0: unchanged.
  double reduction_damping = -1;
  double target_porosity = 0; // > 0: the reduction stops once porosity <= this
  double growth_rate = 2e-4;  // largest relative radius growth per step
  double density = 24000;     // kg/m^3, for the masses of growing grains
  MassModel mass_model = MassModel::kSphere;
  long max_steps = 1000000; // gives up (converged = false) after this many steps in all
  // Porosity used by target_porosity; default Simulation::porosity().
  std::function<double(const Simulation&)> porosity;
};

struct PreparationState {
  PrepPhase phase = PrepPhase::kGrow;
  long steps = 0;          // steps of the whole preparation
  long phase_steps = 0;    // steps in the current phase
  double grown = 0;        // relative radius growth since the last neighbour build
  double friction_end = 0; // mu where the reduction stopped
  bool settling = false;   // staged reduction: waiting for equilibrium after a drop of phi
  int stages = 0;          // staged reduction: drops of phi so far
  bool converged = true;   // false when max_steps ran out
};

// First phase of spec; sets the walls (fixed for growth, stress servo otherwise left to the
// scene) and the friction.
PreparationState start_preparation(Simulation& sim, const PreparationSpec& spec);
// Advances one time step of the protocol; returns true once the sample is prepared (phase
// kDone). Throws NumericalError on blow-up.
bool advance_preparation(Simulation& sim, const PreparationSpec& spec, PreparationState& state);
// Below this mean number of contacts per grain a sample carries no load (a deposit is not a
// packing yet, a prepared sample is not one at all).
inline constexpr double kMinCoordination = 2.0;

// What a finished preparation missed of its targets, one sentence each (empty: none): its
// step budget, a load-bearing coordination, and for a wall box a mean wall stress within twice
// the pressure tolerance.
std::vector<std::string> preparation_shortfalls(const Simulation& sim, const PreparationSpec& spec,
                                                const PreparationState& state);

// Name of a phase for progress lines and logs.
const char* phase_name(PrepPhase phase);

// One step of homothetic radius growth (§4.1.1): radii times 1 + rate (1 - p_walls / p), rate
// capped at max_rate, masses updated; grown accumulates |rate| and triggers neighbour rebuilds.
void grow_radii_step(Simulation& sim, double density, MassModel model, double p, double max_rate,
                     double& grown);

} // namespace mesogran::dem
