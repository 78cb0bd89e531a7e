#include "apps/scenes/multiscale_envelope.hpp"

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "base/error.hpp"

namespace mesogran::app {

namespace {

// Mean and sample standard deviation (NaN below two values).
std::pair<double, double> mean_sd(const std::vector<double>& v) {
  double m = 0, s = 0;
  for (double x : v)
    m += x / static_cast<double>(v.size());
  for (double x : v)
    s += (x - m) * (x - m);
  return {m, v.size() > 1 ? std::sqrt(s / static_cast<double>(v.size() - 1)) : std::nan("")};
}

// A number of the report, NaN where it is null.
double number(const nlohmann::json& j) {
  return j.is_number() ? j.get<double>() : std::nan("");
}

} // namespace

RunEnvelope::RunEnvelope(const std::vector<dem::Simulation>& samples,
                         const coupling::RevLawSettings& law, std::optional<double> hold_xx,
                         MPI_Comm comm)
    : hold_xx_(hold_xx), comm_(comm), count_(samples.size()) {
  const unsigned rank = dealii::Utilities::MPI::this_mpi_process(comm),
                 ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
  std::vector<unsigned> owned;
  for (unsigned k = rank; k < samples.size(); k += ranks)
    owned.push_back(k);
  coupling::EnvelopeSettings s;
  s.driving = law.driving;
  s.threads = law.threads;
  env_ = std::make_unique<coupling::RevEnvelope>(samples, owned, s);
}

std::optional<EnvelopeRow> RunEnvelope::step(const coupling::RevLaw& law, double level,
                                             const coupling::Matrix2& run_mean) {
  if (!stopped_.empty()) return std::nullopt;
  // The area mean of the gradient increments: the path of a homogeneous sample.
  std::vector<double> sum(5, 0.0);
  for (std::size_t p = 0; p < law.keys().size(); ++p) {
    const double w = law.current_keys()[p].jxw;
    const coupling::Matrix2& g = law.last_step()[p].gradient;
    sum[0] += w * g(0, 0), sum[1] += w * g(0, 1), sum[2] += w * g(1, 0), sum[3] += w * g(1, 1);
    sum[4] += w;
  }
  MPI_Allreduce(MPI_IN_PLACE, sum.data(), static_cast<int>(sum.size()), MPI_DOUBLE, MPI_SUM, comm_);
  coupling::Matrix2 mean;
  mean << sum[0] / sum[4], sum[1] / sum[4], sum[2] / sum[4], sum[3] / sum[4];
  std::string error;
  coupling::EnvelopeStep st;
  try {
    st = env_->advance(mean, hold_xx_);
  } catch (const std::exception& e) {
    error = e.what();
  }
  if (dealii::Utilities::MPI::max(error.empty() ? 0 : 1, comm_) > 0) {
    stopped_ = "at load " + std::to_string(level) + ": " +
               (error.empty() ? std::string("a witness failed on another rank") : error);
    return std::nullopt;
  }
  // Every witness's stress on every rank, in sample order.
  std::vector<double> mine;
  for (std::size_t k = 0; k < st.stress.size(); ++k)
    mine.insert(mine.end(), {double(env_->owned()[k]), st.stress[k](0, 0), st.stress[k](1, 1),
                             0.5 * (st.stress[k](0, 1) + st.stress[k](1, 0))});
  std::vector<coupling::Matrix2> all(count_, coupling::Matrix2::Zero());
  for (const std::vector<double>& part : dealii::Utilities::MPI::all_gather(comm_, mine))
    for (std::size_t i = 0; i + 3 < part.size(); i += 4)
      all.at(static_cast<std::size_t>(part[i])) << part[i + 1], part[i + 3], part[i + 3],
          part[i + 2];
  EnvelopeRow row;
  std::vector<double> q, p;
  for (const coupling::Matrix2& s : all) {
    row.sigma_xx += s(0, 0) / double(count_), row.sigma_yy += s(1, 1) / double(count_);
    row.sigma_xy += s(0, 1) / double(count_);
    q.push_back(coupling::deviator_q(s)), p.push_back(coupling::pressure_p(s));
  }
  std::tie(row.q, row.q_sd) = mean_sd(q);
  std::tie(row.p, row.p_sd) = mean_sd(p);
  row.q_min = *std::min_element(q.begin(), q.end());
  row.q_max = *std::max_element(q.begin(), q.end());
  row.run_q = coupling::deviator_q(run_mean);
  row.calls = dealii::Utilities::MPI::sum(st.calls, comm_);
  row.unmet = dealii::Utilities::MPI::sum(st.unmet, comm_);
  levels_.push_back(level), run_q_.push_back(row.run_q), q_.push_back(q);
  if (row.unmet > 0) ++unmet_steps_;
  return row;
}

void RunEnvelope::save(const std::string& piece) {
  env_->save(piece);
}

nlohmann::json RunEnvelope::record() const {
  nlohmann::json j;
  j["levels"] = levels_, j["run_q"] = run_q_, j["q"] = q_, j["unmet_steps"] = unmet_steps_;
  j["stopped"] = stopped_;
  return j;
}

void RunEnvelope::load(const std::vector<std::string>& pieces, const nlohmann::json& record) {
  env_->load(pieces);
  levels_ = record.at("levels").get<std::vector<double>>();
  run_q_ = record.at("run_q").get<std::vector<double>>();
  q_ = record.at("q").get<std::vector<std::vector<double>>>();
  unmet_steps_ = record.at("unmet_steps").get<long>();
  stopped_ = record.value("stopped", std::string());
}

nlohmann::json RunEnvelope::report() const {
  nlohmann::json j;
  j["samples"] = count_;
  j["driving"] = hold_xx_ ? "the area mean of the Gauss points' displacement-gradient "
                            "increments, sigma_xx held at the confinement (an element test)"
                          : "the area mean of the Gauss points' displacement-gradient increments";
  // Element tests (a held lateral stress) are a reference for the run's q; iso-strain
  // witnesses at a slope's mean strain give the REV scatter only: the q of a mean stress over
  // differently oriented stresses is not theirs.
  j["element_tests"] = hold_xx_.has_value();
  j["steps"] = levels_.size();
  j["steps_with_unmet_lateral_stress"] = unmet_steps_;
  j["stopped"] = stopped_.empty() ? nlohmann::json() : nlohmann::json(stopped_);
  if (levels_.empty()) return j;
  // The run's peak q, and the envelope at that step.
  const auto peak =
      static_cast<std::size_t>(std::max_element(run_q_.begin(), run_q_.end()) - run_q_.begin());
  const auto [m, sd] = mean_sd(q_[peak]);
  j["run_peak_q"] = run_q_[peak];
  j["run_peak_load"] = levels_[peak];
  j["envelope_q_at_run_peak"] = {{"mean", m}, {"sd", sd}};
  j["run_peak_q_minus_envelope_in_sd"] = sd > 0 ? (run_q_[peak] - m) / sd : std::nan("");
  // Each witness's own peak over the steps: the scatter of the peak an REV alone would give.
  std::vector<double> peak_q, peak_load;
  for (std::size_t k = 0; k < count_; ++k) {
    std::size_t best = 0;
    for (std::size_t s = 1; s < q_.size(); ++s)
      if (q_[s][k] > q_[best][k]) best = s;
    peak_q.push_back(q_[best][k]), peak_load.push_back(levels_[best]);
  }
  const auto [pq, pq_sd] = mean_sd(peak_q);
  const auto [pl, pl_sd] = mean_sd(peak_load);
  j["witness_peak_q"] = {{"mean", pq}, {"sd", pq_sd}, {"each", peak_q}};
  j["witness_peak_load"] = {{"mean", pl}, {"sd", pl_sd}, {"each", peak_load}};
  const auto [fm, fsd] = mean_sd(q_.back());
  j["final"] = {{"load", levels_.back()},
                {"run_q", run_q_.back()},
                {"envelope_q", fm},
                {"envelope_q_sd", fsd}};
  return j;
}

void print_envelope(const nlohmann::json& r) {
  if (!r.contains("run_peak_q")) return;
  const char* stopped = r["stopped"].is_null() ? "" : "; the envelope stopped early";
  if (!r.value("element_tests", false)) { // iso-strain witnesses: a scatter, not a reference
    std::printf("multiscale: REV envelope of %zu samples at the run's mean strain (iso-strain): "
                "q %.4g +- %.3g Pa at the last step%s\n",
                r["samples"].get<std::size_t>(), number(r["final"]["envelope_q"]),
                number(r["final"]["envelope_q_sd"]), stopped);
    return;
  }
  std::printf(
      "multiscale: REV envelope of %zu samples: the run's peak q %.4g Pa at load %.4g, "
      "the envelope there %.4g +- %.3g Pa (%+.2f sd); each sample's own peak %.4g +- "
      "%.3g Pa at %.4g +- %.3g%s\n",
      r["samples"].get<std::size_t>(), r["run_peak_q"].get<double>(),
      r["run_peak_load"].get<double>(), r["envelope_q_at_run_peak"]["mean"].get<double>(),
      number(r["envelope_q_at_run_peak"]["sd"]), number(r["run_peak_q_minus_envelope_in_sd"]),
      r["witness_peak_q"]["mean"].get<double>(), number(r["witness_peak_q"]["sd"]),
      r["witness_peak_load"]["mean"].get<double>(), number(r["witness_peak_load"]["sd"]), stopped);
}

void fill_envelope(io::Row& row, const EnvelopeRow* e) {
  const double nan = std::nan("");
  row["envelope_sigma_xx"] = e ? e->sigma_xx : nan;
  row["envelope_sigma_yy"] = e ? e->sigma_yy : nan;
  row["envelope_sigma_xy"] = e ? e->sigma_xy : nan;
  row["envelope_q"] = e ? e->q : nan;
  row["envelope_q_sd"] = e ? e->q_sd : nan;
  row["envelope_q_min"] = e ? e->q_min : nan;
  row["envelope_q_max"] = e ? e->q_max : nan;
  row["envelope_p"] = e ? e->p : nan;
  row["envelope_p_sd"] = e ? e->p_sd : nan;
  row["envelope_calls"] = e ? double(e->calls) : 0.0;
  row["envelope_unmet"] = e ? double(e->unmet) : 0.0;
}

} // namespace mesogran::app
