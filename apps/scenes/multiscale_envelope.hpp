// The REV envelope beside a multiscale run (issue 19, item 1): the library's samples driven
// along the run's mean path (coupling::RevEnvelope), their scatter in every timeseries row and
// in the report, beside the run's own q. A biaxial holds each witness's lateral stress at the
// confinement (an element test of a homogeneous sample); a slope drives them by the mean
// displacement gradient alone. Witness k lives on rank k mod ranks. Every call is collective.
#pragma once

#include <mpi.h>

#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "coupling/rev_envelope.hpp"
#include "coupling/rev_law.hpp"
#include "dem/io/output.hpp"

namespace mesogran::app {

// One committed step of the envelope, over every witness of every rank.
struct EnvelopeRow {
  double sigma_xx = 0, sigma_yy = 0, sigma_xy = 0; // means, Pa
  double q = 0, q_sd = 0, q_min = 0, q_max = 0;    // q = sigma_1 - sigma_3, Pa
  double p = 0, p_sd = 0;                          // p = -(sigma_xx + sigma_yy) / 2, Pa
  double run_q = 0;                                // q of the run's mean stress, Pa
  long calls = 0;                                  // REV runs of the witnesses
  int unmet = 0; // witnesses whose held lateral stress missed its tolerance
};

class RunEnvelope {
public:
  // samples: the library; hold_xx: the lateral stress each witness holds (Pa, tension
  // positive), or none (mean gradient only).
  RunEnvelope(const std::vector<dem::Simulation>& samples, const coupling::RevLawSettings& law,
              std::optional<double> hold_xx, MPI_Comm comm);

  // After a committed step at level: drives the witnesses by the area mean of law's gradient
  // increments over every rank; run_mean is the run's mean stress (Pa), for the record. A
  // witness that blows up stops the envelope (not the run): then, and ever after, none.
  std::optional<EnvelopeRow> step(const coupling::RevLaw& law, double level,
                                  const coupling::Matrix2& run_mean);
  // Why the envelope stopped (empty while it runs).
  const std::string& stopped() const { return stopped_; }

  // The witnesses' pieces (stem "envelope") and the record, for the checkpoint's scene values.
  void save(const std::string& piece);
  nlohmann::json record() const;
  // Back from the pieces and record of a checkpoint.
  void load(const std::vector<std::string>& pieces, const nlohmann::json& record);

  // The report's "rev_envelope": how the witnesses were driven; the run's peak q against the
  // envelope at the same step; the peak of each witness, as mean and sd.
  nlohmann::json report() const;

private:
  std::unique_ptr<coupling::RevEnvelope> env_;
  std::optional<double> hold_xx_;
  MPI_Comm comm_;
  std::size_t count_ = 0;              // witnesses on every rank
  std::vector<double> levels_, run_q_; // per committed step
  std::vector<std::vector<double>> q_; // per step, per witness (sample order)
  long unmet_steps_ = 0;               // steps with a held stress missed
  std::string stopped_;
};

// The report's envelope, one line on stdout.
void print_envelope(const nlohmann::json& report);

// The envelope columns of a timeseries row (of kMultiscaleColumns): NaN without an envelope.
void fill_envelope(io::Row& row, const EnvelopeRow* e);

} // namespace mesogran::app
