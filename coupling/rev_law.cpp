#include "coupling/rev_law.hpp"

#include <omp.h>

#include <chrono>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>

#include "base/durable.hpp"
#include "base/error.hpp"
#include "coupling/rev_library.hpp"
#include "dem/io/checkpoint.hpp"
#include "dem/io/hdf5_file.hpp"

namespace mesogran::coupling {

fem::Tensor2 embed_stress(const Matrix2& s) {
  fem::Tensor2 t;
  t[0][0] = s(0, 0), t[1][1] = s(1, 1), t[0][1] = 0.5 * (s(0, 1) + s(1, 0));
  return t; // zz: a 2D sample carries no out-of-plane stress
}

fem::Tensor4 embed_tangent(const Tangent3& m) {
  // Column xy of m answers eps_xy = eps_yx = delta; the tensor splits it over both.
  const unsigned ii[3] = {0, 1, 0}, jj[3] = {0, 1, 1};
  fem::Tensor4 c;
  for (unsigned a = 0; a < 3; ++a)
    for (unsigned b = 0; b < 3; ++b)
      c[ii[a]][jj[a]][ii[b]][jj[b]] = b == 2 ? 0.5 * m(a, b) : m(a, b);
  return c;
}

Matrix2 in_plane(const fem::Tensor2& e) {
  Matrix2 m;
  m << e[0][0], e[0][1], e[0][1], e[1][1];
  return m;
}

RevLaw::RevLaw(const dem::Simulation& sample, RevLawSettings settings)
    : RevLaw(std::vector<dem::Simulation>{sample}, std::move(settings)) {}

RevLaw::RevLaw(std::vector<dem::Simulation> samples, RevLawSettings settings)
    : samples_(std::move(samples)), settings_(std::move(settings)),
      sliding_(settings_.tangent == TangentKind::kContactSliding) {
  MESOGRAN_REQUIRE(settings_.threads >= 1, "REV threads must be >= 1");
  MESOGRAN_REQUIRE(!samples_.empty(), "an REV law needs at least one sample");
  // The mean over the library: the stiffness of the first iteration of a step.
  for (const dem::Simulation& s : samples_) {
    const Rev r(s);
    elastic_ += embed_tangent(r.contact_tangent(false));
    sample_pressure_.push_back(pressure_p(r.stress(settings_.driving.kinetic_stress)));
  }
  elastic_ /= static_cast<double>(samples_.size());
}

void RevLaw::rebase(std::size_t p) {
  // The scene's own kind: a step retried with the perturbation tangent must not change it.
  committed_tangent_[p] = embed_tangent(committed_[p].contact_tangent(sliding_));
  if (settings_.meso) meso_start_[p] = rev_meso_state(committed_[p]);
  kinetic_start_[p] = committed_[p].kinetic_energy();
}

fem::MaterialResponse RevLaw::response(const Rev& rev) const {
  fem::MaterialResponse r;
  r.state.stress = embed_stress(rev.stress(settings_.driving.kinetic_stress));
  return r;
}

void RevLaw::set_groups(std::size_t per_group,
                        std::function<std::size_t(const fem::QuadraturePointKey&)> group_of) {
  MESOGRAN_REQUIRE(per_group > 0 && samples_.size() % per_group == 0,
                   "REV library groups must split the library evenly");
  per_group_ = per_group;
  group_of_ = std::move(group_of);
}

std::vector<fem::MaterialState> RevLaw::attach(const std::vector<fem::QuadraturePointKey>& keys) {
  keys_ = keys;
  const std::size_t n = keys.size();
  std::vector<Rev> prototypes;
  for (const dem::Simulation& s : samples_)
    prototypes.emplace_back(s);
  sample_index_.resize(n);
  committed_.clear();
  for (std::size_t p = 0; p < n; ++p) {
    const std::size_t per = per_group_ > 0 ? per_group_ : samples_.size();
    const std::size_t group = per_group_ > 0 ? group_of_(keys[p]) : 0;
    MESOGRAN_REQUIRE(group < samples_.size() / per, "REV library group out of range");
    sample_index_[p] =
        static_cast<unsigned>(group * per + draw_sample(keys[p].cell.to_string(), keys[p].q, per));
    committed_.push_back(prototypes[sample_index_[p]]);
  }
  trial_ = committed_;
  // What rebase() would give, once per library sample.
  std::vector<fem::Tensor4> c0;
  std::vector<analysis::MesoState> m0;
  std::vector<double> k0;
  for (const Rev& r : prototypes) {
    c0.push_back(embed_tangent(r.contact_tangent(sliding_)));
    if (settings_.meso) m0.push_back(rev_meso_state(r));
    k0.push_back(r.kinetic_energy());
  }
  committed_tangent_.resize(n);
  meso_start_.clear();
  if (settings_.meso) meso_start_.resize(n);
  kinetic_start_.resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    const unsigned k = sample_index_[p];
    committed_tangent_[p] = c0[k];
    if (settings_.meso) meso_start_[p] = m0[k];
    kinetic_start_[p] = k0[k];
  }
  step_.assign(n, RevPointStep{});
  last_.assign(n, RevPointStep{});
  strain_.assign(n, fem::Tensor2());
  cost_.assign(n, 0.0);
  std::vector<fem::MaterialState> states(n);
  for (std::size_t p = 0; p < n; ++p)
    states[p] = response(committed_[p]).state;
  return states;
}

void RevLaw::update_points(const std::vector<fem::MaterialState>& /*committed*/,
                           const std::vector<fem::Tensor2>& increments,
                           std::vector<fem::MaterialResponse>& out) {
  const long n = static_cast<long>(keys_.size());
  MESOGRAN_ASSERT(static_cast<long>(increments.size()) == n);
  out.resize(keys_.size());
  std::exception_ptr error;
  std::mutex lock;
  double seconds = 0;
  long calls = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(settings_.threads) \
    reduction(+ : seconds, calls)
  for (long k = 0; k < n; ++k) {
    const auto p = static_cast<std::size_t>(k);
    try {
      Matrix2 dg = in_plane(increments[p]);
      if (settings_.full_gradient) {
        MESOGRAN_ASSERT(gradients_.size() == keys_.size());
        dg << gradients_[p][0][0], gradients_[p][0][1], gradients_[p][1][0], gradients_[p][1][1];
      }
      if (dg.cwiseAbs().maxCoeff() == 0) { // the first iteration of a step: nothing to run
        trial_[p] = committed_[p];
        out[p] = response(committed_[p]);
        out[p].tangent = committed_tangent_[p];
        continue;
      }
      trial_[p] = committed_[p]; // copy-assign: reuses the trial's buffers
      const RevCall call = trial_[p].deform(dg, settings_.driving);
      double t = call.seconds;
      out[p] = response(trial_[p]);
      if (settings_.tangent == TangentKind::kPerturbation) {
        const auto t0 = std::chrono::steady_clock::now();
        out[p].tangent = embed_tangent(
            perturbation_tangent(committed_[p], dg, settings_.driving, settings_.perturbation));
        t += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      } else {
        out[p].tangent = embed_tangent(
            trial_[p].contact_tangent(settings_.tangent == TangentKind::kContactSliding));
      }
      step_[p].seconds += t;
      step_[p].calls += 1;
      step_[p].dem_steps += call.strain_steps + call.relax_steps;
      step_[p].steady = step_[p].steady && call.steady;
      cost_[p] += t;
      seconds += t;
      calls += 1;
    } catch (...) {
      const std::lock_guard<std::mutex> g(lock);
      if (!error) error = std::current_exception();
    }
  }
  seconds_ += seconds;
  calls_ += calls;
  if (error) std::rethrow_exception(error);
}

void RevLaw::commit_points(const std::vector<fem::Tensor2>& increments,
                           const std::vector<double>& w2) {
  const long n = static_cast<long>(keys_.size());
  std::exception_ptr error;
  std::mutex lock;
#pragma omp parallel for schedule(dynamic, 1) num_threads(settings_.threads)
  for (long k = 0; k < n; ++k) {
    const auto p = static_cast<std::size_t>(k);
    try {
      RevPointStep s = step_[p];
      s.increment = increments[p];
      s.gradient = in_plane(increments[p]);
      if (settings_.full_gradient && gradients_.size() == keys_.size())
        for (unsigned i = 0; i < 2; ++i)
          for (unsigned j = 0; j < 2; ++j)
            s.gradient(i, j) = gradients_[p][i][j];
      s.w2_macro = w2[p]; // (2.4) at the Gauss point, from the solver
      const Matrix2 ds = trial_[p].stress(settings_.driving.kinetic_stress) -
                         committed_[p].stress(settings_.driving.kinetic_stress);
      const double norms = ds.norm() * in_plane(increments[p]).norm();
      s.w2_normalised = norms > 0 ? w2[p] / norms : std::nan("");
      s.w2_scale = norms > 0 ? norms : std::nan("");
      if (settings_.meso)
        s.meso = rev_meso(meso_start_[p], kinetic_start_[p], trial_[p], settings_.meso_settings);
      std::swap(committed_[p], trial_[p]);
      rebase(p);
      strain_[p] += increments[p];
      last_[p] = s;
      step_[p] = RevPointStep{};
    } catch (...) {
      const std::lock_guard<std::mutex> g(lock);
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

bool RevLaw::internal_w2(std::vector<double>& normalised) const {
  if (!settings_.meso) return false;
  normalised.resize(last_.size());
  for (std::size_t p = 0; p < last_.size(); ++p)
    normalised[p] = last_[p].meso.w2_weber / last_[p].w2_scale; // NaN scale: no step yet
  return true;
}

bool RevLaw::internal_kinetics(std::vector<double>& kinetic,
                               std::vector<double>& burst_share) const {
  if (!settings_.meso) return false;
  kinetic.resize(last_.size()), burst_share.resize(last_.size());
  for (std::size_t p = 0; p < last_.size(); ++p) {
    kinetic[p] = last_[p].meso.kinetic;
    const auto grains = static_cast<double>(committed_[p].sim.grains.size());
    burst_share[p] = grains > 0 ? static_cast<double>(last_[p].meso.burst_grains) / grains : 0;
  }
  return true;
}

void RevLaw::revert_points() {
  for (RevPointStep& s : step_)
    s = RevPointStep{}; // the trial REVs are overwritten by the next update
}

void RevLaw::save(const std::string& path) const {
  io::replace_file(path, [&](const std::string& tmp) {
    io::H5File f(tmp, io::H5File::Mode::kCreate);
    f.group("/points");
    std::string ids;
    std::vector<double> strain, cost;
    std::vector<std::int64_t> q;
    for (std::size_t k = 0; k < keys_.size(); ++k) {
      ids += keys_[k].cell.to_string() + "\n";
      q.push_back(keys_[k].q);
      const fem::Tensor2& e = strain_[k];
      strain.insert(strain.end(), {e[0][0], e[1][1], e[0][1]});
      cost.push_back(cost_[k]);
      const std::string g = "/points/" + std::to_string(k);
      f.group(g);
      io::save_simulation(f, g, committed_[k].sim);
    }
    f.write_string("/cells", ids);
    f.write("/q", q);
    f.write("/strain", strain, 3);
    f.write("/cost", cost);
    f.close();
  });
}

namespace {

// Cell id and point index of every entry of one file of RevLaw::save.
std::vector<std::pair<std::string, std::int64_t>> saved_points(const io::H5File& f) {
  const std::vector<std::int64_t> raw = f.read_ints("/cells");
  const std::string all(raw.begin(), raw.end());
  const std::vector<std::int64_t> q = f.read_ints("/q");
  std::vector<std::pair<std::string, std::int64_t>> out;
  std::size_t start = 0;
  for (std::size_t e = all.find('\n'); e != std::string::npos; e = all.find('\n', start)) {
    out.emplace_back(all.substr(start, e - start), q.at(out.size()));
    start = e + 1;
  }
  return out;
}

} // namespace

std::map<std::string, double> RevLaw::saved_cell_costs(const std::vector<std::string>& paths) {
  std::map<std::string, double> cost;
  for (const std::string& path : paths) {
    const io::H5File f(path, io::H5File::Mode::kRead);
    const auto points = saved_points(f);
    const std::vector<double> c = f.read_doubles("/cost");
    for (std::size_t k = 0; k < points.size(); ++k)
      cost[points[k].first] += c.at(k);
  }
  return cost;
}

void RevLaw::load(const std::vector<std::string>& paths) {
  std::map<std::pair<std::string, std::int64_t>, std::size_t> wanted;
  for (std::size_t p = 0; p < keys_.size(); ++p)
    wanted[{keys_[p].cell.to_string(), keys_[p].q}] = p;
  std::size_t found = 0;
  for (const std::string& path : paths) {
    const io::H5File f(path, io::H5File::Mode::kRead);
    const auto points = saved_points(f);
    const std::vector<double> strain = f.read_doubles("/strain"), cost = f.read_doubles("/cost");
    for (std::size_t s = 0; s < points.size(); ++s) {
      const auto it = wanted.find(points[s]);
      if (it == wanted.end()) continue; // another rank's point
      const std::size_t p = it->second;
      io::load_simulation(f, "/points/" + std::to_string(s), committed_[p].sim);
      trial_[p] = committed_[p];
      strain_[p] = fem::Tensor2();
      strain_[p][0][0] = strain.at(3 * s), strain_[p][1][1] = strain.at(3 * s + 1),
      strain_[p][0][1] = strain.at(3 * s + 2);
      cost_[p] = cost.at(s);
      rebase(p);
      ++found;
    }
  }
  if (found != keys_.size())
    throw InputError("the checkpoint holds " + std::to_string(found) + " of this rank's " +
                     std::to_string(keys_.size()) + " REVs");
}

} // namespace mesogran::coupling
