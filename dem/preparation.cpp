#include "dem/preparation.hpp"

#include <algorithm>
#include <cmath>

namespace mesogran::dem {

namespace {

double mean_wall_stress(const Simulation& sim) {
  double mean = 0;
  for (const Wall& w : sim.walls)
    mean += w.stress;
  return mean / static_cast<double>(std::max<std::size_t>(1, sim.walls.size()));
}

// Growth with fixed walls cannot equalise the walls of an elongated box: it aims at the mean
// wall stress; the servo phases that follow bring every wall to the pressure.
bool mean_at_pressure(const Simulation& sim, const PreparationSpec& spec) {
  return std::fabs(mean_wall_stress(sim) - spec.pressure) < spec.pressure_tolerance * spec.pressure;
}

bool walls_at_pressure(const Simulation& sim, const PreparationSpec& spec) {
  for (const Wall& w : sim.walls)
    if (std::fabs(w.stress - spec.pressure) >= spec.pressure_tolerance * spec.pressure)
      return false;
  return true;
}

// Equilibrium is judged on measured steps only, and never on a contact-free sample (the
// unbalanced force is 0 there by convention). A cloud falling under gravity can show a small
// unbalanced force while only its first grains collide (a few large contact forces against
// the weights): a deposit must also be a packing, coordination >= 2.
bool in_equilibrium(const Simulation& sim, const PreparationSpec& spec) {
  if (spec.gravity_deposition && sim.coordination() < kMinCoordination) return false;
  return sim.forces.contacts > 0 && sim.unbalanced_force() < spec.unbalanced_tolerance;
}

void enter(PreparationState& st, PrepPhase phase) {
  st.phase = phase;
  st.phase_steps = 0;
}

// After growth or deposition: the reduction if the friction is to fall, else the equilibrium.
void enter_reduction(Simulation& sim, const PreparationSpec& spec, PreparationState& st) {
  if (spec.final_friction >= spec.initial_friction) {
    enter(st, PrepPhase::kEquilibrate);
    return;
  }
  if (spec.reduction_damping >= 0) sim.local_damping = spec.reduction_damping;
  enter(st, PrepPhase::kReduceFriction);
}

double porosity_of(const Simulation& sim, const PreparationSpec& spec) {
  return spec.porosity ? spec.porosity(sim) : sim.porosity();
}

// A heavily damped packing compacts slowly: a continuous reduction outruns it, and the
// porosity goes on falling far below the target after phi is frozen. Staged, each drop of phi
// is followed by equilibrium before the porosity is read, so the stop is quasi-static and
// overshoots by at most one stage's compaction (§5.1.3: "decreased until the porosity
// resembles" the target).
void reduce_friction_staged(Simulation& sim, const PreparationSpec& spec, PreparationState& st,
                            bool measured) {
  const double phi1 = std::atan(spec.final_friction);
  if (!st.settling) {
    const double phi = std::max(phi1, std::atan(sim.law.friction) - spec.friction_stage);
    sim.law.friction = std::tan(phi);
    st.friction_end = sim.law.friction;
    st.settling = true;
    ++st.stages;
    return;
  }
  if (!measured || !in_equilibrium(sim, spec)) return;
  st.settling = false;
  const bool dense_enough =
      spec.target_porosity > 0 && porosity_of(sim, spec) <= spec.target_porosity;
  if (dense_enough || std::atan(sim.law.friction) <= phi1 + 1e-12)
    enter(st, PrepPhase::kEquilibrate);
}

} // namespace

std::vector<std::string> preparation_shortfalls(const Simulation& sim, const PreparationSpec& spec,
                                                const PreparationState& state) {
  std::vector<std::string> out;
  if (!state.converged)
    out.push_back("its budget of " + std::to_string(spec.max_steps) +
                  " steps ran out before equilibrium (Preparation/Maximum steps)");
  if (sim.coordination() < kMinCoordination)
    out.push_back("coordination " + std::to_string(sim.coordination()) + " is below " +
                  std::to_string(kMinCoordination) + " (no load-bearing contact network)");
  if (!spec.gravity_deposition) {
    const double p = mean_wall_stress(sim);
    if (std::fabs(p - spec.pressure) > spec.pressure_tolerance * spec.pressure * 2)
      out.push_back("mean wall stress " + std::to_string(p) + " Pa for a target of " +
                    std::to_string(spec.pressure) + " Pa");
  }
  return out;
}

const char* phase_name(PrepPhase phase) {
  switch (phase) {
  case PrepPhase::kGrow:
    return "radius growth";
  case PrepPhase::kDeposit:
    return "gravity deposition";
  case PrepPhase::kReduceFriction:
    return "friction reduction";
  case PrepPhase::kEquilibrate:
    return "equilibrium";
  case PrepPhase::kDone:
    return "prepared";
  }
  return "?";
}

void grow_radii_step(Simulation& sim, double density, MassModel model, double p, double max_rate,
                     double& grown) {
  const double rate = max_rate * std::clamp(1.0 - mean_wall_stress(sim) / p, -1.0, 1.0);
  for (double& r : sim.grains.r)
    r *= 1.0 + rate;
  sim.grains.update_masses(density, model, sim.thickness);
  update_pair_geometry(sim.grains, sim.pairs);
  grown += std::fabs(rate);
  // Growth eats the skin: rebuild before any pair can come within reach unseen.
  double rmax = 0;
  for (double r : sim.grains.r)
    rmax = std::max(rmax, r);
  if (2.0 * grown * rmax > 0.5 * sim.pairs.skin) {
    build_neighbors(sim.grains, sim.walls, sim.cell, sim.pairs, sim.neighbor);
    grown = 0;
  }
}

PreparationState start_preparation(Simulation& sim, const PreparationSpec& spec) {
  PreparationState st;
  sim.law.friction = spec.initial_friction;
  st.friction_end = spec.initial_friction;
  if (spec.gravity_deposition) {
    enter(st, PrepPhase::kDeposit);
  } else {
    for (Wall& w : sim.walls) {
      w.control = WallControl::kFixed;
      w.velocity = 0;
    }
    enter(st, PrepPhase::kGrow);
  }
  return st;
}

bool advance_preparation(Simulation& sim, const PreparationSpec& spec, PreparationState& st) {
  if (st.phase == PrepPhase::kDone) return true;
  if (st.steps >= spec.max_steps) {
    st.converged = false;
    enter(st, PrepPhase::kDone);
    return true;
  }
  const bool growing = st.phase == PrepPhase::kGrow;
  // Growth stores elastic energy without any work: no energy-creation check while it runs.
  const double energy_check = sim.max_energy_error;
  if (growing) sim.max_energy_error = INFINITY;
  sim.advance();
  sim.max_energy_error = energy_check;
  ++st.steps;
  ++st.phase_steps;
  const bool measured = sim.last_step_measured();

  switch (st.phase) {
  case PrepPhase::kGrow:
    if (measured && in_equilibrium(sim, spec) && mean_at_pressure(sim, spec)) {
      sim.update_timestep();
      sim.reset_energy();
      for (Wall& w : sim.walls) {
        w.control = WallControl::kStress;
        w.target_stress = spec.pressure;
      }
      enter_reduction(sim, spec, st);
    } else {
      grow_radii_step(sim, spec.density, spec.mass_model, spec.pressure, spec.growth_rate,
                      st.grown);
    }
    break;
  case PrepPhase::kDeposit:
    if (measured && in_equilibrium(sim, spec)) enter_reduction(sim, spec, st);
    break;
  case PrepPhase::kReduceFriction: {
    if (spec.friction_stage > 0) {
      reduce_friction_staged(sim, spec, st, measured);
      break;
    }
    // phi, not mu, decreases linearly: the thesis speaks of friction angles.
    const double s = std::min(1.0, static_cast<double>(st.phase_steps) /
                                       static_cast<double>(std::max(1L, spec.reduction_steps)));
    const double phi0 = std::atan(spec.initial_friction), phi1 = std::atan(spec.final_friction);
    sim.law.friction = std::tan(phi0 + (phi1 - phi0) * s);
    st.friction_end = sim.law.friction;
    const bool dense_enough =
        spec.target_porosity > 0 && measured && porosity_of(sim, spec) <= spec.target_porosity;
    if (s >= 1.0 || dense_enough) enter(st, PrepPhase::kEquilibrate);
    break;
  }
  case PrepPhase::kEquilibrate:
    if (measured && in_equilibrium(sim, spec) &&
        (spec.gravity_deposition || walls_at_pressure(sim, spec)))
      enter(st, PrepPhase::kDone);
    break;
  case PrepPhase::kDone:
    break;
  }
  return st.phase == PrepPhase::kDone;
}

} // namespace mesogran::dem
