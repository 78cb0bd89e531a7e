#include "fem/slope_localisation.hpp"

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>

#include "base/error.hpp"
#include "fem/localisation_work.hpp"
#include "fem/path_checkpoint.hpp"
#include "fem/second_gradient.hpp"

namespace mesogran::fem {

namespace {

// A fall of the load below its running maximum that marks the peak as passed (a limit point),
// well above the Newton tolerance's wander on a plateau.
constexpr double kFall = 1e-3;

// Position, weight and band measure of every locally owned point, in a fixed order: the
// plastic shear strain, or for a point law without one (an REV) the shear strain.
using PointVisitor = std::function<void(const dealii::Point<2>&, double, double)>;

template <class Solid> void visit(const Solid& s, bool point_law, const PointVisitor& f) {
  localisation_detail::visit(s, [&](const dealii::Point<2>& x, double w, const MaterialState& m,
                                    double, const Tensor2& e) {
    f(x, w, point_law ? localisation_detail::shear_strain(e) : m.plastic_multiplier);
  });
}

// Both solids integrate with 3 x 3 Gauss points and visit them cell by cell.
constexpr std::size_t kPointsPerCell = 9;

// The toe, where the rigid base meets the free face, concentrates strain on any mesh (a corner
// singularity): the band is read beyond this many slope heights from it, so that its largest
// growth is the band's, not the corner's.
constexpr double kToeZone = 0.25;

// The band on the plastic shear strain grown since the peak, and the point field (all ranks).
// Read on cell means: within a cell the points' plastic strains can alternate (the Q0
// multiplier ties v to the cell mean of grad u only), so a point-wise half maximum would
// measure that oscillation, not the band. The band is the cells, beyond kToeZone of the toe,
// whose mean growth exceeds half the largest such mean; its width is their area over its
// length (the largest distance between two of their centres).
template <class Solid>
SlopeBand measure_band(const Solid& solid, bool point_law, const std::vector<double>& at_peak,
                       const SlopeLocalisation& s, std::vector<double>& field) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  std::vector<double> points; // x, y, kappa, growth, weight
  std::size_t k = 0;
  visit(solid, point_law, [&](const dealii::Point<2>& x, double w, double kappa) {
    const double grown = kappa - (k < at_peak.size() ? at_peak[k] : 0.0);
    points.insert(points.end(), {x[0], x[1], kappa, grown, w});
    ++k;
  });
  Assert(points.size() % (5 * kPointsPerCell) == 0, dealii::ExcInternalError());
  std::vector<double> cells; // centre x, y, area, mean growth, its weighted sd over the cell
  for (std::size_t c = 0; c < points.size(); c += 5 * kPointsPerCell) {
    double x = 0, y = 0, area = 0, mean = 0, square = 0;
    for (std::size_t q = c; q < c + 5 * kPointsPerCell; q += 5) {
      const double w = points[q + 4];
      x += w * points[q], y += w * points[q + 1], area += w;
      mean += w * points[q + 3], square += w * points[q + 3] * points[q + 3];
    }
    x /= area, y /= area, mean /= area;
    const double sd = std::sqrt(std::max(0.0, square / area - mean * mean));
    cells.insert(cells.end(), {x, y, area, mean, sd});
  }
  field.clear();
  for (const auto& part : dealii::Utilities::MPI::all_gather(comm, points))
    for (std::size_t i = 0; i + 4 < part.size(); i += 5)
      field.insert(field.end(), {part[i], part[i + 1], part[i + 2], part[i + 3]});
  std::vector<double> all;
  for (const auto& part : dealii::Utilities::MPI::all_gather(comm, cells))
    all.insert(all.end(), part.begin(), part.end());
  const dealii::Point<2> toe(slope_toe_x(s.geometry), 0.0);
  const auto beyond_toe = [&](std::size_t i) {
    return dealii::Point<2>(all[i], all[i + 1]).distance(toe) > kToeZone * s.geometry.height;
  };
  double most = 0;
  for (std::size_t i = 0; i + 4 < all.size(); i += 5)
    if (beyond_toe(i)) most = std::max(most, all[i + 3]);
  SlopeBand out;
  std::vector<dealii::Point<2>> band;
  double scatter = 0;
  for (std::size_t i = 0; i + 4 < all.size(); i += 5)
    if (most > 0 && beyond_toe(i) && all[i + 3] > 0.5 * most) {
      out.area += all[i + 2];
      scatter += all[i + 4] / all[i + 3];
      band.emplace_back(all[i], all[i + 1]);
    }
  for (std::size_t i = 0; i < band.size(); ++i)
    for (std::size_t j = i + 1; j < band.size(); ++j)
      out.length = std::max(out.length, band[i].distance(band[j]));
  if (out.length > 0) out.width = out.area / out.length;
  out.cells = out.width * s.geometry.cells_per_height / s.geometry.height;
  out.point_scatter = band.empty() ? 0.0 : scatter / static_cast<double>(band.size());
  return out;
}

// The vertical equilibrium check of SlopeLocalisationRun at gravity factor lambda (all ranks):
// the virtual displacement (0, y - base) against the weight and the surcharge, whose work is
// p times the area under the surface (exact: the surface is linear between its kinks).
template <class Solid>
double vertical_equilibrium(const Solid& solid, const SlopeLocalisation& s, double lambda) {
  const SlopeGeometry& g = s.geometry;
  const double base = -g.foundation_depth;
  std::vector<double> sums{0, 0}; // int (sigma_yy - lambda_yy), int (y - base)
  localisation_detail::visit(solid, [&](const dealii::Point<2>& x, double w, const MaterialState& m,
                                        double lyy, const Tensor2&) {
    sums[0] += (m.stress[1][1] - lyy) * w, sums[1] += (x[1] - base) * w;
  });
  sums = localisation_detail::sum_over_ranks(sums);
  const double toe = slope_toe_x(g), end = toe + (g.foundation_depth > 0 ? g.toe_width : 0.0);
  double under = 0; // int (y_s - base) dx
  for (const auto& [a, b] : {std::pair{0.0, g.crest_width}, {g.crest_width, toe}, {toe, end}})
    under += 0.5 * (b - a) * (slope_surface(g, a) + slope_surface(g, b) - 2 * base);
  const double load = s.density * s.gravity * lambda * sums[1] + s.surcharge * under;
  return std::fabs(sums[0] + load) / load;
}

// The step just committed (index k of out's curve) into out's W2 and kinetic records: W2 of
// the increment from `from` (then the committed states), the law's own W2 and kinetic energy.
// Collective.
template <class Solid>
void record_step(const Solid& solid, const PointLaw* law,
                 const localisation_detail::IncrementWork& work, bool arc,
                 localisation_detail::PointStates& from, SlopeLocalisationRun& out) {
  using namespace localisation_detail;
  const long k = static_cast<long>(out.load.size()) - 1;
  const IncrementWork::Reading w = work.read(solid, from);
  out.w2_negative_fraction.push_back(w.negative_fraction);
  out.w2_min_normalised.push_back(w.min_normalised);
  if (arc && out.first_w2_step < 0 && w.min_normalised <= 0)
    out.first_w2_step = k, out.first_w2_x = w.where[0], out.first_w2_y = w.where[1];
  std::vector<double> meso, kinetic, burst;
  if (law && law->internal_w2(meso)) {
    const InternalReading m = read_internal(solid, meso);
    out.meso_w2_negative_fraction.push_back(m.negative_fraction);
    out.meso_w2_min_normalised.push_back(m.min_normalised);
    if (arc && out.first_meso_w2_step < 0 && m.min_normalised <= 0)
      out.first_meso_w2_step = k, out.first_meso_w2_x = m.where[0],
      out.first_meso_w2_y = m.where[1];
  }
  if (law && law->internal_kinetics(kinetic, burst)) {
    std::vector<double> sums{0, 0};
    std::size_t q = 0;
    localisation_detail::visit(
        solid, [&](const dealii::Point<2>&, double wt, const MaterialState&, double,
                   const Tensor2&) { sums[0] += kinetic.at(q++) * wt, sums[1] += wt; });
    sums = sum_over_ranks(sums);
    out.kinetic_mean.push_back(sums[0] / sums[1]);
  }
}

// The phases of a path: the held out-of-balance force taken off at the first factor, a
// load-controlled rise of gravity, then arc length.
enum Phase : unsigned { kRamp = 0, kLoad = 1, kArc = 2 };

// What the path's loop carries from one step to the next, beside the solid and out's curve.
struct PathState {
  double lambda = 0, before = 0;
  unsigned phase = kLoad;
  double ramp = 1;      // share of the held imbalance taken off (committed)
  double ramp_step = 0; // share a ramp step takes off
  double load_step = 0; // gravity factor rise of the load-controlled step
  double length = 0;    // arc length of a step, m
  unsigned cuts = 0, successes = 0;
  // The peak is the first limit point: frozen once the load has fallen below it (a
  // second-gradient solid hardens again later, its double stress growing with the slip).
  bool passed = false;
  std::size_t peak_index = 0;
  std::vector<double> at_peak;           // this rank's points' band measure at the peak
  localisation_detail::PointStates from; // this rank's points at the last committed step
  // The step size of the phase: halved on a failure, doubled back after two successes.
  double& size() { return phase == kRamp ? ramp_step : phase == kLoad ? load_step : length; }
};

// Every value of a resumed path, in one list for saving and loading (PathRecorder appends the
// wall time). A change to it raises kPathFieldsLayout, so that an older checkpoint is refused.
auto path_fields(PathState& p, SlopeLocalisationRun& out) {
  return [&](auto& ar) {
    ar& p.lambda& p.before& p.phase& p.ramp& p.ramp_step& p.load_step& p.length& p.cuts;
    ar& p.successes& p.passed& p.peak_index& p.at_peak& p.from;
    ar& out.load& out.crest& out.peak_load& out.crest_at_peak& out.iterations& out.failed_steps;
    ar& out.w2_negative_fraction& out.w2_min_normalised& out.meso_w2_negative_fraction;
    ar& out.meso_w2_min_normalised& out.kinetic_mean& out.first_w2_step& out.first_meso_w2_step;
    ar& out.first_w2_x& out.first_w2_y& out.first_meso_w2_x& out.first_meso_w2_y;
    ar& out.first_arc_step& out.acceptance& out.fall_step& out.band_at_fall.area;
    ar& out.band_at_fall.length& out.band_at_fall.width& out.band_at_fall.cells;
    ar& out.band_at_fall.point_scatter;
    ar& out.field_at_fall;
  };
}
// 1: no layout in the fingerprint; 2: no W2 record; 3: no step acceptance record; 4: no band
// at the fall
constexpr int kPathFieldsLayout = 5;

// What a checkpoint must match to be resumed: the run's mesh, solid, law, material and path.
std::string fingerprint(const SlopeLocalisation& s, const std::string& law) {
  const auto& m = s.material;
  return SetupFingerprint()("layout", kPathFieldsLayout)("law", law)(
             "cells_per_height", s.geometry.cells_per_height)("height", s.geometry.height)(
             "angle", s.geometry.angle_deg)("crest", s.geometry.crest_width)(
             "toe", s.geometry.toe_width)("foundation", s.geometry.foundation_depth)("E", m.young)(
             "nu", m.poisson)("c", m.cohesion)("phi", m.friction_deg)("psi", m.dilatancy_deg)(
             "H", m.softening)("c_r", m.residual_cohesion)("rho", s.density)("g", s.gravity)(
             "start", s.start)("arc", s.length)("past_peak", s.past_peak)("D", s.modulus)(
             "ramp", s.ramp_steps)("first_step", s.first_step)("stabilisation",
                                                               s.newton.stabilisation)
      .str();
}

// The path: (with ramp_steps) the held imbalance taken off at the first factor, a
// load-controlled step, then arc length on the gravity factor until the crest has moved
// past_peak times its displacement at the peak. A failing step is halved, max_cuts times.
template <class Solid>
void drive(Solid& solid, PointLaw* law, const Tensor4& elastic, const SlopeLocalisation& s,
           const RunCheckpoints& ck, SlopeLocalisationRun& out) {
  PathRecorder rec(ck, fingerprint(s, law ? law->name() : "drucker-prager"), MPI_COMM_WORLD);
  const localisation_detail::IncrementWork work(elastic, law != nullptr);
  const dealii::Point<2> crest(s.geometry.crest_width, s.geometry.height);
  const auto gravity = [&s](double l) { return Vec2({0.0, -s.gravity * l}); };
  std::vector<double> kappa;
  const auto read = [&] {
    kappa.clear();
    visit(solid, law != nullptr,
          [&](const dealii::Point<2>&, double, double k) { kappa.push_back(k); });
    return solid.displacement_near(crest).norm();
  };
  PathState p;
  const auto finish = [&] { out.seconds = rec.elapsed(), out.checkpoints = rec.written(); };
  const auto save = [&] { rec.save(out.load.size(), solid, law, path_fields(p, out)); };
  if (!rec.resuming()) p.from = localisation_detail::snapshot(solid);
  if (rec.resuming()) {
    out.resumed_at = rec.resume(solid, law, path_fields(p, out), out.load);
  } else if (s.ramp_steps > 0) {
    solid.hold_imbalance(gravity(s.start));
    p.lambda = s.start, p.phase = kRamp, p.ramp = 0, p.ramp_step = 1.0 / s.ramp_steps;
    p.load_step = s.first_step, p.length = s.length;
  } else {
    p.load_step = s.start, p.length = s.length;
  }
  const char* names[] = {"the ramp", "the load-controlled step", "the arc-length path"};
  while (true) {
    if (!out.load.empty() && rec.stop()) { // a checkpoint holds at least one step
      save();
      out.interrupted = true;
      out.stopped = "interrupted";
      finish();
      return;
    }
    if (out.load.size() >= s.max_steps) {
      out.stopped = "the step limit (" + std::to_string(s.max_steps) + ")";
      break;
    }
    double l = p.lambda, ramp = p.ramp;
    StepReport r;
    if (p.phase == kRamp) {
      ramp = std::min(1.0, p.ramp + p.ramp_step);
      solid.set_imbalance_scale(1 - ramp);
      r = solid.solve(gravity(l));
    } else if (p.phase == kLoad) {
      l = p.lambda + p.load_step;
      r = solid.solve(gravity(l));
    } else {
      r = solid.solve(gravity, l, LoadArcLengthControl{p.length, p.lambda - p.before});
    }
    out.iterations += r.iterations;
    if (!r.converged) {
      ++out.failed_steps;
      if (p.cuts == s.max_cuts) {
        out.stopped = std::string("no convergence in ") + names[p.phase] + " at gravity factor " +
                      std::to_string(p.lambda) + " after " + std::to_string(p.cuts) +
                      " cuts: " + r.failure;
        break;
      }
      p.size() /= 2, ++p.cuts, p.successes = 0;
      continue;
    }
    solid.commit();
    if (p.cuts > 0 && ++p.successes >= 2) p.size() *= 2, --p.cuts, p.successes = 0;
    const unsigned phase = p.phase;
    if (phase == kRamp) {
      p.ramp = ramp;
      if (p.ramp >= 1) p.phase = kLoad, p.cuts = 0, p.successes = 0;
    } else {
      p.before = p.lambda, p.lambda = l;
      if (phase == kLoad) p.phase = kArc, p.cuts = 0, p.successes = 0;
    }
    const double u = read();
    out.load.push_back(p.lambda), out.crest.push_back(u);
    out.acceptance.record(r);
    if (phase == kArc && out.first_arc_step < 0)
      out.first_arc_step = static_cast<long>(out.load.size()) - 1;
    record_step(solid, law, work, phase == kArc, p.from, out);
    if (!p.passed && p.lambda > out.peak_load) {
      out.peak_load = p.lambda, out.crest_at_peak = u, p.at_peak = kappa;
      p.peak_index = out.load.size() - 1;
    }
    p.passed = p.passed || p.lambda < (1 - kFall) * out.peak_load;
    if (p.passed && out.fall_step < 0 && p.lambda <= (1 - kBandFall) * out.peak_load) {
      out.fall_step = static_cast<long>(out.load.size()) - 1;
      out.band_at_fall = measure_band(solid, law != nullptr, p.at_peak, s, out.field_at_fall);
    }
    if (p.passed && u >= s.past_peak * out.crest_at_peak) break;
    if (p.lambda <= 0) { // beyond it gravity would pull the slope up: no longer a slope
      out.stopped = "the gravity factor fell to zero: the slope has no strength left";
      break;
    }
    if (rec.due(out.load.size())) save();
    char what[128];
    if (phase == kRamp)
      std::snprintf(what, sizeof what,
                    "imbalance %.0f %% off at gravity factor %.3f g, crest %.3f mm", 100 * p.ramp,
                    p.lambda, 1e3 * u);
    else
      std::snprintf(what, sizeof what, "gravity factor %.3f g, crest displacement %.3f mm%s",
                    p.lambda, 1e3 * u, p.passed ? " (past the peak)" : "");
    rec.progress(out.load.size(), what, out.iterations); // the first solve is a step too
  }
  out.end_crest = out.crest.empty() ? 0.0 : out.crest.back();
  if (!p.passed) out.peak_load = 0, out.crest_at_peak = 0; // no limit point on the path
  const double twice = 2 * out.crest_at_peak;
  for (std::size_t k = p.peak_index + 1; p.passed && k < out.crest.size(); ++k)
    if (out.crest[k] >= twice && out.crest[k - 1] < twice) {
      const double t = (twice - out.crest[k - 1]) / (out.crest[k] - out.crest[k - 1]);
      out.load_at_twice_peak = out.load[k - 1] + t * (out.load[k] - out.load[k - 1]);
      break;
    }
  out.band = measure_band(solid, law != nullptr, p.at_peak, s, out.field);
  if (!out.load.empty()) out.vertical_equilibrium = vertical_equilibrium(solid, s, p.lambda);
  finish();
}

} // namespace

void check_slope_localisation(const SlopeLocalisation& s, bool point_law) {
  check_stabilisation(s.newton, s.modulus);
  if (!point_law) {
    check_frictional_parameters(s.material);
    if (!(s.material.softening > 0))
      throw InputError("the slope study follows a softening branch: the softening modulus must "
                       "be > 0");
  }
  if (!(s.start > 0) || !(s.length > 0) || !(s.density > 0) || !(s.gravity > 0))
    throw InputError("the first gravity factor, the arc length, the density and gravity must "
                     "be > 0");
  if (s.ramp_steps > 0 && !(s.first_step > 0))
    throw InputError("the load-controlled step after the ramp must be > 0");
  if (!(s.past_peak >= 1)) throw InputError("past_peak must be at least 1");
  if (s.modulus < 0) throw InputError("the second-gradient modulus must be >= 0");
}

SlopeLocalisationRun run_slope_localisation(const SlopeLocalisation& setup,
                                            unsigned cells_per_height,
                                            const RunCheckpoints& checkpoints,
                                            PointLaw* point_law) {
  check_slope_localisation(setup, point_law != nullptr);
  SlopeLocalisation s = setup;
  s.geometry.cells_per_height = cells_per_height;
  Triangulation tria(MPI_COMM_WORLD);
  make_slope(tria, s.geometry);
  // A rigid base, smooth sides (fem/geometry.hpp: the slope stands on its base).
  const std::vector<DisplacementBC> bcs{
      {kBottom, true, true, {}, {}}, {kLeft, true, false, {}, {}}, {kRight, true, false, {}, {}}};
  SlopeLocalisationRun out;
  out.cells_per_height = cells_per_height;
  out.cells = tria.n_global_active_cells();
  const double p = s.surcharge;
  const auto run = [&](auto& solid, const Tensor4& elastic) {
    if (p != 0)
      solid.set_tractions(
          {{kSurface, [p](const dealii::Point<2>&, const Vec2& n) { return Vec2(-p * n); }}});
    out.dofs = solid.n_dofs();
    drive(solid, point_law, elastic, s, checkpoints, out);
  };
  if (point_law && s.modulus > 0) {
    SecondGradientSolid solid(tria, *point_law, s.density, s.modulus, bcs, s.newton);
    run(solid, point_law->elastic_tangent());
  } else if (point_law) {
    QuasiStaticSolid solid(tria, *point_law, s.density, 2, bcs, s.newton, false, 3);
    run(solid, point_law->elastic_tangent());
  } else if (s.modulus > 0) {
    const DruckerPrager law(s.material);
    SecondGradientSolid solid(tria, law, s.density, s.modulus, bcs, s.newton);
    run(solid, law.elastic_tangent());
  } else {
    const DruckerPrager law(s.material);
    QuasiStaticSolid solid(tria, law, s.density, 2, bcs, s.newton, false, 3);
    run(solid, law.elastic_tangent());
  }
  return out;
}

} // namespace mesogran::fem
