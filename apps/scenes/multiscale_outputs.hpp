// The outputs of `mesogran multiscale` besides the run itself: the Gauss-point fields for
// ParaView, the per-step record of macro and meso W2 behind timeseries.csv and the report,
// and the statistics the report needs.
#pragma once

#include <deal.II/base/mpi.h>
#include <deal.II/base/point.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "apps/scenes/multiscale_input.hpp"
#include "coupling/rev_law.hpp"
#include "dem/io/output.hpp"
#include "fem/solid.hpp"

namespace mesogran::app {

// Pearson correlation of two samples (NaN when either is constant).
double correlation(const std::vector<double>& a, const std::vector<double>& b);

// The correlation of a and b over independent REVs: within each step, a and b are averaged
// over the points of each library sample (copies under a homogeneous strain) and the step's
// mean over samples is taken away (the loading trend every REV shares); the deviations of
// all steps are then pooled. NaN with fewer than two samples in every step.
struct IndependentCorrelation {
  double r = std::nan("");
  std::size_t values = 0; // (step, sample) pairs pooled
};
IndependentCorrelation within_step_correlation(const std::vector<double>& a,
                                               const std::vector<double>& b,
                                               const std::vector<double>& step,
                                               const std::vector<double>& sample);

// One piece of the Gauss-point fields (one VTK vertex per point), written atomically.
void write_gauss_piece(const std::string& path, const std::vector<dealii::Point<2>>& x,
                       const std::vector<std::pair<std::string, std::vector<double>>>& fields);

// The parallel record naming every rank's piece, written atomically.
void write_gauss_record(const std::string& path, const std::vector<std::string>& pieces,
                        const std::vector<std::string>& names);

// The committed state of this rank's Gauss points as named fields, for gauss_NNNN.pvtu.
struct GaussFields {
  std::vector<dealii::Point<2>> x;
  std::vector<std::pair<std::string, std::vector<double>>> fields;
};
// This rank's points: their positions and fields (rank: the owner, written as a field).
GaussFields gauss_fields(const coupling::RevLaw& law, bool kinetic, unsigned rank);

struct W2Sums;
// Warns (stderr) each time more REVs than at the last warning (warned, updated) have left
// [p0 / range, range p0].
void warn_pressure(const W2Sums& sums, long steps, std::size_t points, double range,
                   double& warned);

// This rank's sums over its points of one committed step, by name: area-weighted where
// timeseries.csv shows a mean (divide by area), plain for totals.
struct W2Sums {
  double area = 0;                                 // m^2 (per unit thickness)
  double sigma_xx = 0, sigma_yy = 0, sigma_xy = 0; // Pa m^2
  double eps_xx = 0, eps_yy = 0;                   // m^2
  double w2_macro = 0, w2_macro_negative_area = 0; // Pa m^2, m^2
  double w2_grain = 0, w2_weber = 0, w2_grain_negative_area = 0;
  double kinetic = 0;                                                // J, total
  double kinetic_term = 0;                                           // Pa m^2
  double loops_L3 = 0, loops_L4 = 0, loops_L5 = 0, loops_L6plus = 0; // fractions x m^2
  double bursts = 0, dem_steps = 0, not_steady = 0;                  // totals
  double pressure_outside = 0; // points whose REV pressure p left [p0 / range, range p0]
  double w2_normalised = 0, w2_normalised_area = 0; // cos(dsigma, deps) x m^2, m^2 where defined
  double w2_normalised_min = HUGE_VAL;              // min over points (over ranks by min)
  // The Weber meso W2 over the same |dsigma| |deps| (x m^2, m^2 where defined), its min, and
  // the area where the Weber meso W2 <= 0 (m^2).
  double w2_weber_normalised = 0, w2_weber_normalised_area = 0, w2_weber_negative_area = 0;
  double w2_weber_normalised_min = HUGE_VAL;
  // min and max over points of p / p0 (over ranks by min and max, so not in each())
  double pressure_ratio_min = HUGE_VAL, pressure_ratio_max = -HUGE_VAL;
  // Sums every field over the ranks, the pressure ratios by min and max (collective).
  void sum_over_ranks(MPI_Comm comm);
  // Every field, for the sum over ranks.
  template <class F> void each(F&& f) {
    for (double* v : {&area,
                      &sigma_xx,
                      &sigma_yy,
                      &sigma_xy,
                      &eps_xx,
                      &eps_yy,
                      &w2_macro,
                      &w2_macro_negative_area,
                      &w2_grain,
                      &w2_weber,
                      &w2_grain_negative_area,
                      &kinetic,
                      &kinetic_term,
                      &loops_L3,
                      &loops_L4,
                      &loops_L5,
                      &loops_L6plus,
                      &bursts,
                      &dem_steps,
                      &not_steady,
                      &pressure_outside,
                      &w2_normalised,
                      &w2_normalised_area,
                      &w2_weber_normalised,
                      &w2_weber_normalised_area,
                      &w2_weber_negative_area})
      f(*v);
  }
};

// Macro and meso W2 of this rank's points, step after step: the sums of each committed step
// for timeseries.csv, and what the report needs (where each W2 first vanishes, the samples of
// the correlations).
class W2Record {
public:
  struct Vanish {
    double level = std::nan("");
    long step = 0; // the committed step (0: not yet)
    dealii::Point<2> where;
  };
  Vanish first_macro, first_meso_grain, first_meso_weber;
  std::vector<double> macro, meso, gap, kinetic_term; // over points and steps
  std::vector<double> step_of, sample_of;             // of each macro / meso entry

  // range: the factor of REV/Pressure range around each point's preparation pressure p0
  // (its library sample's at rest).
  W2Record(std::size_t points, bool meso_on, bool kinetic, double range)
      : dek_prev_(points, std::nan("")), meso_(meso_on), kinetic_(kinetic), range_(range) {}
  // The rank now holds points other points (after a repartition): the kinetic term (2.2),
  // which needs each point's previous step, restarts; the samples so far stay.
  void reattach(std::size_t points) { dek_prev_.assign(points, std::nan("")); }

  // Records committed step number step at load level; returns this rank's sums. The first W2
  // <= 0 is marked only on a loading step (not in a ramp that brings gravity or a geostatic
  // imbalance on at Start: there the REVs settle, the load does not move).
  W2Sums add_step(const coupling::RevLaw& law, double level, long step, bool loading);
  // The first W2 <= 0 over every rank (the earliest step, its load and point): "macro",
  // "meso_grain", "meso_weber", each {load, step, point} or nulls (collective).
  nlohmann::json first_vanish(MPI_Comm comm) const;
  // A continued run: the first W2 <= 0 of its checkpoint (first_vanish's record).
  void restore(const nlohmann::json& first);

private:
  std::vector<double> dek_prev_; // each point's kinetic energy change of the previous step, J
  bool meso_, kinetic_;
  double range_;
};

// The columns of a multiscale run's timeseries.csv, in order (new ones are appended, so that
// earlier readers keep working).
extern const std::vector<std::string> kMultiscaleColumns;

// The timeseries row of committed step steps at loading level: means over the area of the
// rank-summed sums, the REV cost (calls, secs) and the control point's displacement.
io::Row step_row(long steps, double level, const fem::StepReport& r, const W2Sums& sums, long calls,
                 double secs, double step_seconds, long cuts, const fem::Vec2& u_control);

} // namespace mesogran::app
