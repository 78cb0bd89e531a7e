#include "dem/simulation.hpp"

#include <chrono>
#include <cmath>
#include <sstream>

#include "base/error.hpp"
#include "dem/timestep.hpp"

namespace mesogran::dem {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
} // namespace

void Simulation::initialize(double overlap_tolerance) {
  law.validate();
  for (const Wall& w : walls)
    MESOGRAN_REQUIRE(w.friction >= 0, "friction of wall '" + w.name + "' must be >= 0");
  MESOGRAN_REQUIRE(thickness > 0, "out-of-plane thickness must be positive");
  MESOGRAN_REQUIRE(timestep.fraction > 0, "time step fraction must be positive");
  MESOGRAN_REQUIRE(
      timestep.fraction <= 1.0 || timestep.allow_unstable,
      "time step fraction above 1 exceeds the stable limit (set allow unstable to study it)");
  MESOGRAN_REQUIRE(local_damping >= 0 && local_damping < 1, "local damping must lie in [0, 1)");
  MESOGRAN_REQUIRE(grains.size() > 0, "the sample has no grain");
  for (std::size_t i = 0; i < grains.size(); ++i) {
    MESOGRAN_REQUIRE(grains.r[i] > 0 && grains.m[i] > 0, "grain radius and mass must be positive");
    MESOGRAN_REQUIRE(std::isfinite(grains.x[i]) && std::isfinite(grains.y[i]),
                     "grain position is not finite");
  }
  if (cell.any_periodic()) MESOGRAN_REQUIRE(cell.area() > 0, "periodic cell has zero area");
  for (std::size_t a = 0; a < walls.size(); ++a)
    for (std::size_t b = a + 1; b < walls.size(); ++b)
      if (walls[a].axis == walls[b].axis && walls[a].side != walls[b].side) {
        const Wall& lo = walls[a].side > 0 ? walls[a] : walls[b];
        const Wall& hi = walls[a].side > 0 ? walls[b] : walls[a];
        MESOGRAN_REQUIRE(hi.position > lo.position,
                         "walls '" + lo.name + "' and '" + hi.name + "' enclose a zero-size box");
      }
  if (neighbor.skin <= 0) {
    double rmin = grains.r[0];
    for (double r : grains.r)
      rmin = std::min(rmin, r);
    neighbor.skin = 0.2 * rmin;
  }
  build_neighbors(grains, walls, cell, pairs, neighbor);

  // Initial overlaps beyond tolerance are an input error, named by grain ids.
  const ForceTally probe = static_forces().tally;
  if (probe.max_overlap_ratio > overlap_tolerance) {
    std::ostringstream os;
    for (std::size_t i = 0; i < grains.size() && os.tellp() < 200; ++i)
      for (std::uint32_t k = pairs.start[i]; k < pairs.start[i + 1]; ++k) {
        const std::uint32_t j = pairs.j[k];
        const Eigen::Vector2d b = branch_vector(grains, pairs, cell, i, k);
        const double delta = grains.r[i] + grains.r[j] - std::hypot(b.x(), b.y());
        if (delta > overlap_tolerance * std::min(grains.r[i], grains.r[j]))
          os << " (" << grains.id[i] << "," << grains.id[j] << ")";
      }
    throw InputError("initial grains overlap by up to " + std::to_string(probe.max_overlap_ratio) +
                     " of a radius (tolerance " + std::to_string(overlap_tolerance) +
                     "); pairs:" + os.str());
  }
  wall_force_prev.assign(walls.size(), 0.0);
  update_timestep();
  dt_move = 0;
  reset_energy();
}

void Simulation::update_timestep() {
  dt_critical = critical_timestep(grains, pairs, walls, law, cell, threads);
  dt = timestep.fraction * dt_critical;
  if (!std::isfinite(dt) || dt <= 0)
    throw NumericalError("no finite critical time step (check radii, masses and E)");
}

void Simulation::reset_energy() {
  const StaticForces now = static_forces();
  const ForceTally& t = now.tally;
  double ek = 0;
  for (std::size_t i = 0; i < grains.size(); ++i)
    ek += 0.5 * grains.m[i] * (grains.vx[i] * grains.vx[i] + grains.vy[i] * grains.vy[i]) +
          0.5 * grains.J[i] * grains.w[i] * grains.w[i];
  energy = EnergyLedger{};
  energy.kinetic = ek;
  energy.elastic = t.elastic;
  energy.initial = ek + t.elastic;
  fabric_prev = t.fabric_stress;
  for (std::size_t w = 0; w < now.wall_force.size() && w < wall_force_prev.size(); ++w)
    wall_force_prev[w] = now.wall_force[w];
}

Simulation::StaticForces Simulation::static_forces() const {
  // On copies: contact state and forces of the running simulation stay untouched.
  Grains copy = grains;
  PairList pl = pairs;
  std::vector<Wall> ws = walls;
  std::fill(copy.fx.begin(), copy.fx.end(), 0.0);
  std::fill(copy.fy.begin(), copy.fy.end(), 0.0);
  std::fill(copy.tq.begin(), copy.tq.end(), 0.0);
  StaticForces out;
  pair_forces(copy, pl, law, cell, 0.0, out.tally);
  wall_forces(copy, ws, law, 0.0, out.tally);
  for (const Wall& w : ws)
    out.wall_force.push_back(w.force_normal);
  return out;
}

void Simulation::servo_walls() {
  for (std::size_t w = 0; w < walls.size(); ++w) {
    Wall& wall = walls[w];
    wall.length = extent(1 - wall.axis);
    wall.stress = wall.length > 0 ? wall.force_normal / (wall.length * thickness) : 0.0;
    if (wall.control == WallControl::kPosition) {
      wall.velocity =
          std::clamp((wall.target_position - wall.position) / dt, -wall.max_speed, wall.max_speed);
      continue;
    }
    if (wall.control != WallControl::kStress) continue;
    // Stiffness-based servo: close the force gap by a fraction per step, capped in speed.
    const double target = wall.target_stress * wall.length * thickness;
    double v;
    if (wall.stiffness > 0) {
      const double dp = wall.servo_gain * (wall.force_normal - target) / wall.stiffness;
      v = -wall.side * dp / dt;
    } else {
      v = wall.side * wall.max_speed; // no contact yet: approach the grains
    }
    wall.velocity = std::clamp(v, -wall.max_speed, wall.max_speed);
  }
}

namespace {
// The likely cause of a blow-up, from the time step that was used.
std::string blowup_cause(double dt_ratio) {
  if (dt_ratio > 1.0)
    return "the time step is above the stable limit (Time/Timestep fraction, Allow unstable)";
  return "the time step is stable, so the loading drives it (a wall or cell speed, a servo gain, "
         "a growth rate too high for the stiffness E): lower the rate or raise E";
}
} // namespace

void Simulation::advance(bool measure) {
  measure = measure || diagnostics_interval <= 1 || (step + 1) % diagnostics_interval == 0;
  auto t0 = Clock::now();
  if (needs_rebuild(grains, walls, cell, pairs, threads))
    build_neighbors(grains, walls, cell, pairs, neighbor);
  if (profile) {
    timers.neighbors += seconds_since(t0);
    t0 = Clock::now();
  }

  ForceTally tally;
  scratch_.threads = threads;
  scratch_.overwrite = true;
  pair_forces(grains, pairs, law, cell, dt_move, tally, measure, &scratch_);
  wall_forces(grains, walls, law, dt_move, tally);
  if (profile) {
    timers.forces += seconds_since(t0);
    t0 = Clock::now();
  }

  // Work of walls and cell over the last move, trapezoidal in the force.
  for (std::size_t w = 0; w < walls.size(); ++w) {
    energy.work_walls += 0.5 * (wall_force_prev[w] + walls[w].force_normal) * walls[w].side *
                         walls[w].velocity * dt_move;
    wall_force_prev[w] = walls[w].force_normal;
  }
  if (cell.any_periodic()) {
    energy.work_cell -=
        0.5 * ((fabric_prev + tally.fabric_stress).cwiseProduct(L_move)).sum() * dt_move;
    fabric_prev = tally.fabric_stress;
  }
  servo_walls();

  IntegrationTally motion;
  leapfrog(grains, cell, gravity.vector(), local_damping, dt, motion, measure, threads);
  if (profile) {
    timers.integration += seconds_since(t0);
    t0 = Clock::now();
  }

  if (measure) energy.kinetic = motion.kinetic; // kinetic and elastic: measured steps only
  if (measure) energy.elastic = tally.elastic;  // the balance is exact on measured steps
  energy.plastic += tally.plastic;
  slip_released += tally.slip_released;
  energy.viscous += tally.viscous;
  energy.rolling += tally.rolling;
  energy.damping += motion.damping;
  energy.work_gravity += motion.work_gravity;
  energy.work_imposed += motion.work_imposed;
  if (measure) {
    forces = tally;
    integration = motion;
    measured_step = step;
  }

  for (Wall& wall : walls)
    wall.position += wall.velocity * dt;
  L_move = cell.L;
  if (cell.deforming()) cell.deform(dt);
  dt_move = dt;
  time += dt;
  ++step;
  gravity.advance(dt);

  if (measure && !std::isfinite(motion.kinetic + motion.damping))
    throw NumericalError("numerical blow-up at step " + std::to_string(step) +
                         ": energy is not finite (dt = " + std::to_string(dt) + " s, critical " +
                         std::to_string(dt_critical) + " s)");
  if (measure && tally.max_overlap_ratio > max_overlap_ratio)
    throw NumericalError("numerical blow-up at step " + std::to_string(step) +
                         ": overlap reached " + std::to_string(tally.max_overlap_ratio) +
                         " of a radius (limit " + std::to_string(max_overlap_ratio) + "); dt = " +
                         std::to_string(dt) + " s is " + std::to_string(dt / dt_critical) +
                         " x the critical step: " + blowup_cause(dt / dt_critical));
  // An unstable scheme creates energy from nothing (residual > 0, growing to the whole
  // energy); discretisation errors of collisions are far smaller or lose energy.
  const double scale = energy.kinetic + energy.elastic + energy.dissipated() +
                       std::fabs(energy.external_work()) + std::fabs(energy.initial);
  if (measure && scale > 0 && energy.residual() > max_energy_error * scale)
    throw NumericalError("numerical blow-up at step " + std::to_string(step) +
                         ": energy balance violated (residual " +
                         std::to_string(energy.residual()) + " J of " + std::to_string(scale) +
                         " J exchanged); dt = " + std::to_string(dt / dt_critical) +
                         " x the critical step: " + blowup_cause(dt / dt_critical));
  if (timestep.update_interval > 0 && step % timestep.update_interval == 0) update_timestep();
  if (profile) timers.other += seconds_since(t0);
}

double Simulation::unbalanced_force() const {
  const long nc = forces.contacts + forces.wall_contacts;
  if (integration.free_grains == 0 || nc == 0 || forces.sum_force == 0) return 0.0;
  return (integration.sum_resultant / static_cast<double>(integration.free_grains)) /
         (forces.sum_force / static_cast<double>(nc)); // (2.30)
}

double Simulation::extent(int axis) const {
  const bool per = axis == 0 ? cell.periodic_x : cell.periodic_y;
  if (per) return cell.width(axis);
  double lo = NAN, hi = NAN;
  for (const Wall& w : walls)
    if (w.axis == axis) (w.side > 0 ? lo : hi) = w.position;
  if (std::isfinite(lo) && std::isfinite(hi)) return hi - lo;
  const std::vector<double>& c = axis == 0 ? grains.x : grains.y;
  double mn = INFINITY, mx = -INFINITY;
  for (std::size_t i = 0; i < c.size(); ++i) {
    mn = std::min(mn, c[i] - grains.r[i]);
    mx = std::max(mx, c[i] + grains.r[i]);
  }
  return mx - mn;
}

Eigen::Matrix2d Simulation::stress(bool include_kinetic) const {
  const double volume =
      (cell.periodic_x && cell.periodic_y ? cell.area() : extent(0) * extent(1)) * thickness;
  Eigen::Matrix2d s = forces.fabric_stress;
  if (include_kinetic)
    for (std::size_t i = 0; i < grains.size(); ++i) {
      const Eigen::Vector2d v(grains.vx[i], grains.vy[i]);
      s += grains.m[i] * v * v.transpose();
    }
  return s / volume;
}

double Simulation::coordination() const {
  if (grains.size() == 0) return 0.0;
  return 2.0 * static_cast<double>(forces.contacts) / static_cast<double>(grains.size()) +
         static_cast<double>(forces.wall_contacts) / static_cast<double>(grains.size());
}

double Simulation::porosity() const {
  double solid = 0;
  for (double r : grains.r)
    solid += M_PI * r * r;
  const double area = cell.periodic_x && cell.periodic_y ? cell.area() : extent(0) * extent(1);
  return 1.0 - solid / area;
}

int Simulation::wall_index(const std::string& name) const {
  for (std::size_t w = 0; w < walls.size(); ++w)
    if (walls[w].name == name) return static_cast<int>(w);
  return -1;
}

} // namespace mesogran::dem
