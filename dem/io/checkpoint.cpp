#include "dem/io/checkpoint.hpp"

#include <algorithm>
#include <filesystem>
#include <set>
#include <string_view>
#include <type_traits>

#include "base/error.hpp"
#include "base/durable.hpp"
#include "dem/io/hdf5_file.hpp"

namespace mesogran::io {

namespace {

using dem::Simulation;
using I64 = std::vector<std::int64_t>;
using F64 = std::vector<double>;

template <class T> I64 to_i64(const std::vector<T>& v) {
  return I64(v.begin(), v.end());
}
template <class T> std::vector<T> from_i64(const I64& v) {
  std::vector<T> out(v.size());
  for (std::size_t k = 0; k < v.size(); ++k)
    out[k] = static_cast<T>(v[k]);
  return out;
}
F64 mat(const Eigen::Matrix2d& m) {
  return {m(0, 0), m(0, 1), m(1, 0), m(1, 1)};
}
Eigen::Matrix2d mat(const F64& v) {
  Eigen::Matrix2d m;
  m << v.at(0), v.at(1), v.at(2), v.at(3);
  return m;
}

// The slot every history has (the first of each_slot): it sizes the others.
bool required_slot(const char* name) {
  return std::string_view(name) == "ut";
}

// Every slot of a contact history under group/name; a slot other than ut that holds only zeros
// (rolling off, no slip since the reset) is left out, as it reads back as zeros.
void write_history(H5File& f, const std::string& group, const dem::ContactHistory& h) {
  dem::ContactHistory::each_slot(h, [&](const char* name, const std::vector<double>& v) {
    if (required_slot(name) || std::any_of(v.begin(), v.end(), [](double x) { return x != 0.0; }))
      f.write(group + "/" + name, v);
  });
}
// ut is required; a slot left out (all zeros, or added after the file was written) is zero.
void read_history(const H5File& f, const std::string& group, dem::ContactHistory& h) {
  std::size_t n = 0;
  dem::ContactHistory::each_slot(h, [&](const char* name, std::vector<double>& v) {
    const std::string key = group + "/" + name;
    const bool required = required_slot(name);
    v = required || f.exists(key) ? f.read_doubles(key) : F64(n, 0.0);
    if (required)
      n = v.size();
    else if (v.size() != n)
      throw IoError("contact history slot of the wrong size", key);
  });
}

// Every scalar of the simulation, in one list so save and load cannot drift apart.
template <class S, class F> void scalars(S& sim, F&& f) {
  f("time", sim.time);
  f("dt", sim.dt);
  f("dt_critical", sim.dt_critical);
  f("dt_move", sim.dt_move);
  f("local_damping", sim.local_damping);
  f("thickness", sim.thickness);
  f("max_overlap_ratio", sim.max_overlap_ratio);
  f("max_energy_error", sim.max_energy_error);
  dem::ContactModel::each_parameter(sim.law, f); // grain-wall friction is stored with each wall
  f("skin", sim.neighbor.skin);
  f("pairs_skin", sim.pairs.skin);
  f("gravity_magnitude", sim.gravity.magnitude);
  f("gravity_angle", sim.gravity.angle);
  f("gravity_rate", sim.gravity.rate);
  f("gravity_angle_max", sim.gravity.angle_max);
  f("timestep_fraction", sim.timestep.fraction);
  f("e_kinetic", sim.energy.kinetic);
  f("e_elastic", sim.energy.elastic);
  f("e_plastic", sim.energy.plastic);
  f("e_damping", sim.energy.damping);
  f("e_viscous", sim.energy.viscous);
  f("e_rolling", sim.energy.rolling);
  f("e_work_gravity", sim.energy.work_gravity);
  f("e_work_walls", sim.energy.work_walls);
  f("e_work_cell", sim.energy.work_cell);
  f("e_work_imposed", sim.energy.work_imposed);
  f("e_initial", sim.energy.initial);
  // Diagnostics of the last measured step, so that a resumed run takes the same decisions.
  f("d_plastic", sim.forces.plastic);
  f("d_viscous", sim.forces.viscous);
  f("d_rolling", sim.forces.rolling);
  f("d_elastic", sim.forces.elastic);
  f("d_max_overlap", sim.forces.max_overlap_ratio);
  f("d_sum_force", sim.forces.sum_force);
  f("d_kinetic", sim.integration.kinetic);
  f("d_damping", sim.integration.damping);
  f("d_work_gravity", sim.integration.work_gravity);
  f("d_work_imposed", sim.integration.work_imposed);
  f("d_sum_resultant", sim.integration.sum_resultant);
}

// Every integer of the simulation by name. The order is that of the positional "ints" array
// that checkpoints held before named records (read_integers still reads those).
template <class S, class F> void integers(S& sim, F&& f) {
  f("step", sim.step);
  f("pair_builds", sim.pairs.builds);
  f("timestep_update_interval", sim.timestep.update_interval);
  f("allow_unstable", sim.timestep.allow_unstable);
  f("sort_grains", sim.neighbor.sort_grains);
  f("periodic_x", sim.cell.periodic_x);
  f("periodic_y", sim.cell.periodic_y);
  f("contacts", sim.forces.contacts);
  f("wall_contacts", sim.forces.wall_contacts);
  f("free_grains", sim.integration.free_grains);
  f("measured_step", sim.measured_step);
  f("diagnostics_interval", sim.diagnostics_interval);
  f("threads", sim.threads);
}

// A wall's integers and values by name; the orders are those of the former "ints" and "vals".
template <class W, class F> void wall_integers(W& w, F&& f) {
  f("axis", w.axis);
  f("side", w.side);
  f("control", w.control);
  f("n_contacts", w.n_contacts);
}
template <class W, class F> void wall_values(W& w, F&& f) {
  f("position", w.position);
  f("velocity", w.velocity);
  f("target_stress", w.target_stress);
  f("servo_gain", w.servo_gain);
  f("max_speed", w.max_speed);
  f("friction", w.friction);
  f("force_normal", w.force_normal);
  f("force_tangent", w.force_tangent);
  f("stiffness", w.stiffness);
  f("stress", w.stress);
  f("length", w.length);
  f("position_ref", w.position_ref);
  f("target_position", w.target_position);
}

// Writes each integer of visit as the one-element dataset group/name.
template <class T, class V>
void write_integers(H5File& f, const std::string& group, const T& obj, V&& visit) {
  f.group(group);
  visit(obj, [&](const char* name, const auto& v) {
    f.write(group + "/" + name, I64{static_cast<std::int64_t>(v)});
  });
}

// Reads them back; a file from before named records has them in order in the array legacy.
template <class T, class V>
void read_integers(const H5File& f, const std::string& group, const std::string& legacy, T& obj,
                   V&& visit) {
  const bool named = f.exists(group);
  const I64 old = named ? I64{} : f.read_ints(legacy);
  std::size_t k = 0;
  visit(obj, [&](const char* name, auto& v) {
    using U = std::decay_t<decltype(v)>;
    const std::int64_t x = named ? f.read_ints(group + "/" + name).at(0) : old.at(k++);
    v = static_cast<U>(x);
  });
}

} // namespace

void save_simulation(H5File& f, const std::string& R, const Simulation& sim) {
  f.group(R + "/s");
  scalars(sim, [&](const char* name, const double& v) { f.write_scalar((R + "/s/") + name, v); });
  write_integers(f, R + "/s/i", sim, [](const Simulation& s, auto&& visit) { integers(s, visit); });
  f.write(R + "/s/h", mat(sim.cell.h));
  f.write(R + "/s/L", mat(sim.cell.L));
  f.write(R + "/s/L_move", mat(sim.L_move));
  f.write(R + "/s/fabric_prev", mat(sim.fabric_prev));
  f.write(R + "/s/fabric", mat(sim.forces.fabric_stress));
  f.write(R + "/s/h_ref", mat(sim.pairs.h_ref));
  f.write(R + "/s/origin", F64{sim.cell.origin.x(), sim.cell.origin.y()});
  f.write(R + "/s/wall_force_prev", sim.wall_force_prev);
  const auto& g = sim.grains;
  f.group(R + "/g");
  f.write(R + "/g/x", g.x);
  f.write(R + "/g/y", g.y);
  f.write(R + "/g/vx", g.vx);
  f.write(R + "/g/vy", g.vy);
  f.write(R + "/g/w", g.w);
  f.write(R + "/g/theta", g.theta);
  f.write(R + "/g/r", g.r);
  f.write(R + "/g/m", g.m);
  f.write(R + "/g/J", g.J);
  f.write(R + "/g/blocked", to_i64(g.blocked));
  f.write(R + "/g/id", g.id);
  f.group(R + "/p");
  f.write(R + "/p/start", to_i64(sim.pairs.start));
  f.write(R + "/p/j", to_i64(sim.pairs.j));
  f.write(R + "/p/kx", to_i64(sim.pairs.kx));
  f.write(R + "/p/ky", to_i64(sim.pairs.ky));
  write_history(f, R + "/p", sim.pairs);
  f.write_scalar(R + "/p/slip_released", sim.slip_released);
  f.write(R + "/p/x_ref", sim.pairs.x_ref);
  f.write(R + "/p/y_ref", sim.pairs.y_ref);
  f.group(R + "/w");
  for (std::size_t k = 0; k < sim.walls.size(); ++k) {
    const auto& w = sim.walls[k];
    const std::string p = R + "/w/" + std::to_string(k);
    f.group(p);
    f.write_string(p + "/name", w.name);
    write_integers(f, p + "/i", w,
                   [](const dem::Wall& x, auto&& visit) { wall_integers(x, visit); });
    f.group(p + "/v");
    wall_values(w, [&](const char* name, const double& v) { f.write_scalar(p + "/v/" + name, v); });
    f.write(p + "/candidates", to_i64(w.candidates));
    write_history(f, p, w);
  }
  f.write_scalar(R + "/w/count", static_cast<double>(sim.walls.size()));
}

void save_checkpoint(const Simulation& sim, const SceneState& scene, const std::string& path,
                     const std::function<void(H5File&)>& extra) {
  auto fill = [&](const std::string& tmp) {
    H5File f(tmp, H5File::Mode::kCreate);
    save_simulation(f, "", sim);
    f.group("/scene");
    for (const auto& [k, v] : scene)
      f.write_scalar("/scene/" + k, v);
    f.write_string("/scene_keys", [&] {
      std::string s;
      for (const auto& kv : scene)
        s += kv.first + "\n";
      return s;
    }());
    if (extra) extra(f);
    f.close();
  };
  // Read back everything a resume reads before the old checkpoint is replaced.
  auto verify = [&](const std::string& tmp) {
    Simulation back;
    SceneState sc;
    try {
      load_checkpoint(tmp, back, sc);
    } catch (const std::exception& e) {
      throw IoError(std::string("the new checkpoint does not read back: ") + e.what(), path);
    }
    if (back.step != sim.step || back.grains.size() != sim.grains.size() ||
        sc.size() != scene.size())
      throw IoError("the new checkpoint reads back different content", path);
  };
  replace_file(path, fill, verify);
}

void load_simulation(const H5File& f, const std::string& R, Simulation& sim) {
  Simulation s;
  // Scalars added after the first checkpoints (rolling resistance): without them it is off.
  static const std::set<std::string_view> added_later = {
      "rolling_coefficient", "rolling_stiffness_ratio", "e_rolling", "d_rolling"};
  scalars(s, [&](const char* name, double& v) {
    const std::string key = (R + "/s/") + name;
    if (added_later.count(name) && !f.exists(key)) return;
    v = f.read_scalar(key);
  });
  read_integers(f, R + "/s/i", R + "/s/ints", s,
                [](Simulation& x, auto&& visit) { integers(x, visit); });
  s.cell.h = mat(f.read_doubles(R + "/s/h"));
  s.cell.L = mat(f.read_doubles(R + "/s/L"));
  s.L_move = mat(f.read_doubles(R + "/s/L_move"));
  s.fabric_prev = mat(f.read_doubles(R + "/s/fabric_prev"));
  s.forces.fabric_stress = mat(f.read_doubles(R + "/s/fabric"));
  s.pairs.h_ref = mat(f.read_doubles(R + "/s/h_ref"));
  const F64 o = f.read_doubles(R + "/s/origin");
  s.cell.origin = Eigen::Vector2d(o.at(0), o.at(1));
  s.wall_force_prev = f.read_doubles(R + "/s/wall_force_prev");
  auto& g = s.grains;
  g.x = f.read_doubles(R + "/g/x");
  g.y = f.read_doubles(R + "/g/y");
  g.vx = f.read_doubles(R + "/g/vx");
  g.vy = f.read_doubles(R + "/g/vy");
  g.w = f.read_doubles(R + "/g/w");
  g.theta = f.read_doubles(R + "/g/theta");
  g.r = f.read_doubles(R + "/g/r");
  g.m = f.read_doubles(R + "/g/m");
  g.J = f.read_doubles(R + "/g/J");
  g.blocked = from_i64<std::uint8_t>(f.read_ints(R + "/g/blocked"));
  g.id = f.read_ints(R + "/g/id");
  g.fx.assign(g.x.size(), 0.0);
  g.fy.assign(g.x.size(), 0.0);
  g.tq.assign(g.x.size(), 0.0);
  s.pairs.start = from_i64<std::uint32_t>(f.read_ints(R + "/p/start"));
  s.pairs.j = from_i64<std::uint32_t>(f.read_ints(R + "/p/j"));
  s.pairs.kx = from_i64<std::int8_t>(f.read_ints(R + "/p/kx"));
  s.pairs.ky = from_i64<std::int8_t>(f.read_ints(R + "/p/ky"));
  read_history(f, R + "/p", s.pairs);
  // Files from before the per-contact slip account start it at zero.
  if (f.exists(R + "/p/slip_released")) s.slip_released = f.read_scalar(R + "/p/slip_released");
  s.pairs.x_ref = f.read_doubles(R + "/p/x_ref");
  s.pairs.y_ref = f.read_doubles(R + "/p/y_ref");
  g.update_inverse_masses();
  dem::update_pair_geometry(g, s.pairs);
  const auto nw = static_cast<std::size_t>(f.read_scalar(R + "/w/count"));
  for (std::size_t k = 0; k < nw; ++k) {
    const std::string p = R + "/w/" + std::to_string(k);
    dem::Wall w;
    const I64 name = f.read_ints(p + "/name");
    w.name.assign(name.begin(), name.end());
    read_integers(f, p + "/i", p + "/ints", w,
                  [](dem::Wall& x, auto&& visit) { wall_integers(x, visit); });
    if (f.exists(p + "/v")) {
      wall_values(w, [&](const char* key, double& v) { v = f.read_scalar(p + "/v/" + key); });
    } else { // before named records: the values in order
      const F64 old = f.read_doubles(p + "/vals");
      std::size_t i = 0;
      wall_values(w, [&](const char*, double& v) { v = old.at(i++); });
    }
    w.candidates = from_i64<std::uint32_t>(f.read_ints(p + "/candidates"));
    read_history(f, p, w);
    s.walls.push_back(std::move(w));
  }
  s.profile = sim.profile;
  sim = std::move(s);
}

void load_checkpoint(const std::string& path, Simulation& sim, SceneState& scene) {
  H5File f(path, H5File::Mode::kRead);
  load_simulation(f, "", sim);
  const I64 keys = f.read_ints("/scene_keys");
  std::string all(keys.begin(), keys.end()), key;
  SceneState sc;
  for (char ch : all) {
    if (ch == '\n') {
      if (!key.empty()) sc[key] = f.read_scalar("/scene/" + key);
      key.clear();
    } else {
      key += ch;
    }
  }
  scene = std::move(sc);
}

} // namespace mesogran::io
