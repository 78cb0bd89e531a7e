#include "coupling/rev_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>

#include "base/error.hpp"
#include "dem/io/checkpoint.hpp"
#include "base/durable.hpp"
#include "dem/io/hdf5_file.hpp"

namespace mesogran::coupling {

RevEnvelope::RevEnvelope(const std::vector<dem::Simulation>& samples, std::vector<unsigned> owned,
                         EnvelopeSettings settings)
    : owned_(std::move(owned)), settings_(settings) {
  MESOGRAN_REQUIRE(settings_.threads >= 1 && settings_.max_calls >= 1,
                   "envelope threads and calls must be >= 1");
  for (unsigned k : owned_) {
    MESOGRAN_REQUIRE(k < samples.size(), "envelope witness beyond the library");
    witnesses_.emplace_back(samples[k]);
  }
  lateral_ratio_.assign(owned_.size(), std::nan(""));
}

namespace {

// Largest |lateral / axial| increment a held search tries: 4, beyond the (1 + sin psi) /
// (1 - sin psi) = 3 of a 30-degree dilatancy, the most a dense packing shows.
constexpr double kLateralReach = 4;

// One witness through one step: dgrad as it is, or its xx component searched so that
// sigma_xx meets target (secant, the contact tangent's C_xxxx for the first correction).
// Returns the calls made; met tells whether the target was met.
long drive(Rev& w, Matrix2 dgrad, const std::optional<double>& target, double& ratio,
           const EnvelopeSettings& s, bool& met) {
  met = true;
  if (!target) {
    w.deform(dgrad, s.driving);
    return 1;
  }
  // The search stays within kLateralReach axial increments: a secant across the REV's stress
  // noise can be nearly flat and ask a lateral strain no sample's dilatancy reaches (one asked
  // 0.228 at an axial step of 2.5e-5, beyond the REV's Max steps, and stopped the envelope).
  const double reach = dgrad(1, 1) != 0 ? kLateralReach * std::fabs(dgrad(1, 1)) : HUGE_VAL;
  if (std::isfinite(ratio) && dgrad(1, 1) != 0) dgrad(0, 0) = ratio * dgrad(1, 1);
  dgrad(0, 0) = std::clamp(dgrad(0, 0), -reach, reach);
  const Rev start = w;
  Rev best;
  double best_miss = HUGE_VAL, best_x = dgrad(0, 0), x_prev = 0, r_prev = 0;
  long calls = 0;
  for (int it = 0; it < s.max_calls; ++it) {
    w = start;
    w.deform(dgrad, s.driving);
    ++calls;
    const double r = w.stress(s.driving.kinetic_stress)(0, 0) - *target;
    if (std::fabs(r) < best_miss) best_miss = std::fabs(r), best = w, best_x = dgrad(0, 0);
    if (std::fabs(r) <= s.tolerance * std::fabs(*target)) break;
    // d sigma_xx / d eps_xx (Pa): the secant of the last two tries, else (first try, or a
    // secant across noise) the contact tangent.
    double slope = it > 0 && dgrad(0, 0) != x_prev ? (r - r_prev) / (dgrad(0, 0) - x_prev) : 0;
    if (!(slope > 0)) slope = w.contact_tangent(false)(0, 0);
    x_prev = dgrad(0, 0), r_prev = r;
    dgrad(0, 0) = std::clamp(dgrad(0, 0) - r / slope, -reach, reach);
    if (dgrad(0, 0) == x_prev) break; // at the reach: a further try would repeat this one
  }
  met = best_miss <= s.tolerance * std::fabs(*target);
  w = best;
  // From the increment itself: a resumed witness, whose accumulated strain restarts at zero,
  // then guesses the same next step.
  if (dgrad(1, 1) != 0) ratio = best_x / dgrad(1, 1);
  return calls;
}

} // namespace

EnvelopeStep RevEnvelope::advance(const Matrix2& dgrad, std::optional<double> hold_xx) {
  const long n = static_cast<long>(witnesses_.size());
  EnvelopeStep out;
  out.stress.resize(witnesses_.size());
  std::exception_ptr error;
  std::mutex lock;
  long calls = 0;
  int unmet = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(settings_.threads) \
    reduction(+ : calls, unmet)
  for (long k = 0; k < n; ++k) {
    const auto p = static_cast<std::size_t>(k);
    try {
      bool met = true;
      calls += drive(witnesses_[p], dgrad, hold_xx, lateral_ratio_[p], settings_, met);
      unmet += met ? 0 : 1;
      out.stress[p] = witnesses_[p].stress(settings_.driving.kinetic_stress);
    } catch (...) {
      const std::lock_guard<std::mutex> g(lock);
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
  out.calls = calls, out.unmet = unmet;
  return out;
}

void RevEnvelope::save(const std::string& path) const {
  io::replace_file(path, [&](const std::string& tmp) {
    io::H5File f(tmp, io::H5File::Mode::kCreate);
    f.group("/witnesses");
    std::vector<std::int64_t> index;
    std::vector<double> ratio;
    for (std::size_t k = 0; k < witnesses_.size(); ++k) {
      index.push_back(owned_[k]);
      const std::string g = "/witnesses/" + std::to_string(k);
      f.group(g);
      io::save_simulation(f, g, witnesses_[k].sim);
      ratio.push_back(lateral_ratio_[k]);
    }
    f.write("/sample", index);
    f.write("/lateral_ratio", ratio);
    f.close();
  });
}

void RevEnvelope::load(const std::vector<std::string>& paths) {
  std::map<std::int64_t, std::size_t> wanted;
  for (std::size_t k = 0; k < owned_.size(); ++k)
    wanted[owned_[k]] = k;
  std::size_t found = 0;
  for (const std::string& path : paths) {
    const io::H5File f(path, io::H5File::Mode::kRead);
    const std::vector<std::int64_t> index = f.read_ints("/sample");
    const std::vector<double> ratio = f.read_doubles("/lateral_ratio");
    for (std::size_t s = 0; s < index.size(); ++s) {
      const auto it = wanted.find(index[s]);
      if (it == wanted.end()) continue; // another rank's witness
      io::load_simulation(f, "/witnesses/" + std::to_string(s), witnesses_[it->second].sim);
      lateral_ratio_[it->second] = ratio.at(s);
      ++found;
    }
  }
  if (found != owned_.size())
    throw InputError("the checkpoint holds " + std::to_string(found) + " of this rank's " +
                     std::to_string(owned_.size()) + " envelope witnesses");
}

} // namespace mesogran::coupling
