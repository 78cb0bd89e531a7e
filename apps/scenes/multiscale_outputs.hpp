// The outputs of `mesogran multiscale` besides the run itself: the Gauss-point fields for
// ParaView, the per-step record of macro and meso W2 behind timeseries.csv and the report,
// and the statistics the report needs.
#pragma once

#include <deal.II/base/point.h>

#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "coupling/rev_law.hpp"

namespace mesogran::app {

// Pearson correlation of two samples (NaN when either is constant).
double correlation(const std::vector<double>& a, const std::vector<double>& b);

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

// Macro and meso W2 of this rank's points, step after step: the area-weighted sums of each
// committed step for timeseries.csv, and what the report needs (where each W2 first vanishes,
// the samples of the correlations).
class W2Record {
public:
  // Sums of add_step: area, sigma xx yy xy, eps xx yy, W2 macro, its <= 0 area, W2 grain,
  // W2 Weber, grain <= 0 area, kinetic energy, kinetic term, L3..L6+, bursts, DEM steps,
  // REVs not steady.
  static constexpr std::size_t kSums = 20;
  struct Vanish {
    double level = std::nan("");
    dealii::Point<2> where;
  };
  Vanish first_macro, first_meso_grain, first_meso_weber;
  std::vector<double> macro, meso, gap, kinetic_term; // over points and steps

  W2Record(std::size_t points, double rev_volume, bool meso_on, bool kinetic)
      : dek_prev_(points, std::nan("")), volume_(rev_volume), meso_(meso_on), kinetic_(kinetic) {}
  // The rank now holds points other points (after a repartition): the kinetic term (2.2),
  // which needs each point's previous step, restarts; the samples so far stay.
  void reattach(std::size_t points) { dek_prev_.assign(points, std::nan("")); }

  // Records the step just committed at load level; returns this rank's sums.
  std::array<double, kSums> add_step(const coupling::RevLaw& law, double level);

private:
  std::vector<double> dek_prev_; // each point's kinetic energy change of the previous step, J
  double volume_;
  bool meso_, kinetic_;
};

} // namespace mesogran::app
