// What the localisation study reads at its points, step by step (fem/localisation.cpp; the
// slope's, fem/slope_localisation.cpp, its visits):
// the plastic work and the second-order work W2 = dsigma : deps (2.4) of each committed step,
// and W2 over windows of the platen's travel. A rough law's stress (an REV's) fluctuates at
// the scale of its contacts' thresholds; over the short steps of arc-length control those
// fluctuations outgrow the step's own stress change and W2 <= 0 then reads noise. A window as
// long as a displacement step compares every part of the path at the same resolution as the
// hardening steps, where the REVs give no W2 <= 0 (docs/multiscale.md).
#pragma once

#include <deal.II/base/array_view.h>
#include <deal.II/base/mpi.h>

#include <cmath>
#include <functional>
#include <vector>

#include "fem/constitutive.hpp"
#include "fem/point_history.hpp"
#include "fem/second_gradient.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem::localisation_detail {

// What the study reads at a point: position, weight, state, the yy component of the
// second-gradient multiplier (zero for the classical solid), whose difference with sigma_yy
// is the stress that balances the platen force, and the committed small strain sym(grad u).
using PointVisitor = std::function<void(const dealii::Point<2>&, double, const MaterialState&,
                                        double, const Tensor2&)>;

inline Tensor2 plane_strain(const dealii::Tensor<2, 2>& g) {
  Tensor2 e;
  e[0][0] = g[0][0], e[1][1] = g[1][1], e[0][1] = 0.5 * (g[0][1] + g[1][0]);
  return e;
}

// Largest shear strain of a plane strain, (eps_1 - eps_2): the band's measure when the law's
// states carry no plastic strain (an REV).
inline double shear_strain(const Tensor2& e) {
  return std::sqrt((e[0][0] - e[1][1]) * (e[0][0] - e[1][1]) + 4 * e[0][1] * e[0][1]);
}

inline void visit(const QuasiStaticSolid& s, const PointVisitor& f) {
  s.for_each_point_with_gradient(
      [&](const dealii::Point<2>& x, double w, const MaterialState& m,
          const dealii::Tensor<2, 2>& g) { f(x, w, m, 0.0, plane_strain(g)); });
}

inline void visit(const SecondGradientSolid& s, const PointVisitor& f) {
  s.for_each_point(
      [&](const dealii::Point<2>& x, double w, const MaterialState& m,
          const dealii::Tensor<2, 2>& g, const dealii::Tensor<2, 2>&,
          const dealii::Tensor<2, 2>& lambda) { f(x, w, m, lambda[1][1], plane_strain(g)); });
}

// This rank's points' committed stress, plastic strain and strain, in visit order: the start
// of an increment. Saved with a checkpoint (a resume needs the same ranks, as its REVs do).
struct PointStates {
  std::vector<Tensor2> stress, plastic, strain;
  template <class Archive> void serialize(Archive& ar, unsigned) { ar& stress& plastic& strain; }
};

template <class Solid> PointStates snapshot(const Solid& solid) {
  PointStates s;
  visit(solid, [&](const dealii::Point<2>&, double, const MaterialState& m, double,
                   const Tensor2& e) {
    s.stress.push_back(m.stress), s.plastic.push_back(m.plastic_strain), s.strain.push_back(e);
  });
  return s;
}

// Element-wise sum of v over every rank. Collective.
inline std::vector<double> sum_over_ranks(const std::vector<double>& v) {
  std::vector<double> out(v.size());
  dealii::Utilities::MPI::sum(dealii::make_array_view(v), MPI_COMM_WORLD,
                              dealii::make_array_view(out));
  return out;
}

// This rank's W2 <= 0 area and area, least normalised W2 and its place, over every rank:
// returns the area fraction, sets least and where to the least of all ranks. Collective.
inline double over_ranks(double negative, double area, double& least, dealii::Point<2>& where) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const auto m = dealii::Utilities::MPI::min_max_avg(least, comm);
  least = m.min;
  std::vector<double> xy{where[0], where[1]};
  xy = dealii::Utilities::MPI::broadcast(comm, xy, m.min_index);
  where = dealii::Point<2>(xy[0], xy[1]);
  return dealii::Utilities::MPI::sum(negative, comm) / dealii::Utilities::MPI::sum(area, comm);
}

// The work of an increment of every point, read from its states alone, so that both solids
// are read alike (they carry the same law): the strain increment is de = C^-1 : ds + de_p,
// exact for an elastoplastic law of constant stiffness C. For a law without plastic strain in
// its states (an REV), de is the increment of sym(grad u) and the plastic work is not known.
class IncrementWork {
public:
  struct Reading {
    double dissipation = 0;       // J/m, s1 : de_p (a step's)
    double negative_fraction = 0; // of the area where W2 <= 0 (points that changed)
    double min_normalised = 1;    // W2 / (|ds| |de|)
    dealii::Point<2> where;       // of that minimum
    std::vector<double> negative; // x, y, weight of every point with W2 <= 0 (all ranks)
  };
  // from_strain: de from the strain field, else from the law's elastic compliance.
  IncrementWork(const Tensor4& elastic_tangent, bool from_strain)
      : compliance_(dealii::invert(elastic_tangent)), from_strain_(from_strain) {}

  // The increment from `from` to the solid's committed states, then from = those states.
  // Collective; the negative points are gathered only when asked.
  template <class Solid>
  Reading read(const Solid& solid, PointStates& from, bool gather_negative = false) const {
    Reading out;
    double work = 0, negative = 0, area = 0;
    std::vector<double> mine;
    std::size_t k = 0;
    visit(solid, [&](const dealii::Point<2>& x, double w, const MaterialState& m, double,
                     const Tensor2& e) {
      const Tensor2 ds = m.stress - from.stress[k], dp = m.plastic_strain - from.plastic[k];
      const Tensor2 de = from_strain_ ? e - from.strain[k] : compliance_ * ds + dp;
      if (!from_strain_) work += (m.stress * dp) * w;           // as fem/dissipation.hpp
      const double w2 = ds * de, scale = ds.norm() * de.norm(); // (2.4)
      const double normalised = scale > 0 ? w2 / scale : 1.0;
      area += w;
      if (scale > 0 && w2 <= 0) {
        negative += w;
        if (gather_negative) mine.insert(mine.end(), {x[0], x[1], w});
      }
      if (normalised < out.min_normalised) out.min_normalised = normalised, out.where = x;
      from.stress[k] = m.stress, from.plastic[k] = m.plastic_strain, from.strain[k] = e;
      ++k;
    });
    const MPI_Comm comm = MPI_COMM_WORLD;
    out.dissipation = dealii::Utilities::MPI::sum(work, comm);
    out.negative_fraction = over_ranks(negative, area, out.min_normalised, out.where);
    if (gather_negative)
      for (const auto& part : dealii::Utilities::MPI::all_gather(comm, mine))
        out.negative.insert(out.negative.end(), part.begin(), part.end());
    return out;
  }

private:
  Tensor4 compliance_;
  bool from_strain_;
};

// A law's own W2 of the last step at the points (normalised, in visit order, which is the
// law's attach order; NaN: not known): the area fraction where it is <= 0, its minimum and
// where that is. Collective.
struct InternalReading {
  double negative_fraction = 0, min_normalised = 1;
  dealii::Point<2> where;
};
template <class Solid>
InternalReading read_internal(const Solid& solid, const std::vector<double>& normalised) {
  InternalReading out;
  double negative = 0, area = 0;
  std::size_t k = 0;
  visit(solid,
        [&](const dealii::Point<2>& x, double w, const MaterialState&, double, const Tensor2&) {
          const double v = normalised.at(k++);
          area += w;
          if (!std::isfinite(v)) return;
          if (v <= 0) negative += w;
          if (v < out.min_normalised) out.min_normalised = v, out.where = x;
        });
  out.negative_fraction = over_ranks(negative, area, out.min_normalised, out.where);
  return out;
}

// Area share of the solid's points within distance d of a band line (distance(x, y) its
// distance from the line): the chance that a place drawn at random lies as close. Collective.
template <class Solid, class Distance>
double area_share_within(const Solid& solid, const Distance& distance, double d) {
  double near = 0, area = 0;
  visit(solid,
        [&](const dealii::Point<2>& x, double w, const MaterialState&, double, const Tensor2&) {
          area += w;
          if (distance(x[0], x[1]) <= d) near += w;
        });
  const MPI_Comm comm = MPI_COMM_WORLD;
  return dealii::Utilities::MPI::sum(near, comm) /
         std::max(dealii::Utilities::MPI::sum(area, comm), 1e-300);
}

// The law's internal motion (PointLaw::internal_kinetics: an REV's kinetic energy and grain
// bursts) step after step, kept for this rank's points in visit order so that it can be read
// against the band once the band is known. Saved with a checkpoint.
struct KineticsHistory {
  std::vector<double> kinetic, burst_share; // steps x points, a step's points together
  template <class Archive> void serialize(Archive& ar, unsigned) { ar& kinetic& burst_share; }
};

// Per step of a history, over every rank: the area fraction of points with a burst and the
// area-mean kinetic energy; against a band (inside: this rank's points in it; all false
// without one) the share of the burst area inside (-1: no burst) and the mean kinetic energy
// inside over that outside (-1: a side empty). inside and weight in visit order. Collective.
struct KineticsReading {
  std::vector<double> burst_area_fraction, kinetic_mean, burst_in_band, kinetic_ratio;
};
inline KineticsReading read_kinetics(const KineticsHistory& h, const std::vector<char>& inside,
                                     const std::vector<double>& weight) {
  const std::size_t n = weight.size(), steps = n > 0 ? h.kinetic.size() / n : 0;
  // burst area in, burst area, kinetic x area in, area in, kinetic x area out, area out
  const double all_steps = dealii::Utilities::MPI::max(static_cast<double>(steps), MPI_COMM_WORLD);
  std::vector<double> sums(6 * static_cast<std::size_t>(all_steps), 0.0); // a rank may own none
  for (std::size_t t = 0; t < steps; ++t)
    for (std::size_t k = 0; k < n; ++k) {
      const double w = weight[k], e = h.kinetic[t * n + k];
      double* s = &sums[6 * t];
      if (h.burst_share[t * n + k] > 0) s[0] += inside[k] ? w : 0, s[1] += w;
      if (inside[k])
        s[2] += e * w, s[3] += w;
      else
        s[4] += e * w, s[5] += w;
    }
  sums = sum_over_ranks(sums);
  KineticsReading out;
  for (std::size_t t = 0; 6 * t < sums.size(); ++t) {
    const double* s = &sums[6 * t];
    const double area = s[3] + s[5];
    out.burst_area_fraction.push_back(s[1] / area);
    out.kinetic_mean.push_back((s[2] + s[4]) / area);
    out.burst_in_band.push_back(s[1] > 0 ? s[0] / s[1] : -1);
    const bool both = s[3] > 0 && s[5] > 0 && s[4] > 0;
    out.kinetic_ratio.push_back(both ? (s[2] / s[3]) / (s[4] / s[5]) : -1);
  }
  return out;
}

} // namespace mesogran::fem::localisation_detail
