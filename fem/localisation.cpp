#include "fem/localisation.hpp"

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <type_traits>

#include "base/error.hpp"
#include "fem/band_profile.hpp"
#include "fem/geometry.hpp"
#include "fem/localisation_work.hpp"
#include "fem/second_gradient.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem {

namespace {

using namespace localisation_detail;

constexpr double kPi = 3.14159265358979323846;

// Rows of cells crossed by the band: in each, the half-maximum width of the plastic strain
// grown since the peak (the mean over the points of one x) and where its maximum is. A row
// counts if its maximum is at least half the largest and lies 0.1 of the width inside the
// sides (away from where the band meets a side), and the field falls below half that maximum
// on some side of it (else the row strains throughout: no band). The band's angle is the
// least-squares slope of those maxima, its width the median row width times sin(angle),
// normal to the band.
template <class Solid>
void measure_band(const Solid& solid, const std::vector<double>& kappa,
                  const std::vector<double>& kappa_at_peak, const BiaxialLocalisation& s,
                  LocalisationRun& out) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const double hy = s.height / out.cells_y;
  std::vector<double> local; // x, y, kappa, growth
  std::size_t k = 0;
  visit(solid,
        [&](const dealii::Point<2>& x, double, const MaterialState&, double, const Tensor2&) {
          const double grown = kappa[k] - (kappa_at_peak.empty() ? kappa[k] : kappa_at_peak[k]);
          local.insert(local.end(), {x[0], x[1], kappa[k], grown});
          ++k;
        });
  std::vector<std::vector<std::pair<double, double>>> rows(out.cells_y);
  double largest = 0;
  std::vector<double> all_x, all_y, all_g; // every point's x, y and growth, for the profile
  out.field.clear();
  for (const auto& part : dealii::Utilities::MPI::all_gather(comm, local)) {
    out.field.insert(out.field.end(), part.begin(), part.end());
    for (std::size_t i = 0; i + 3 < part.size(); i += 4) {
      const auto row =
          std::min<std::size_t>(out.cells_y - 1, static_cast<std::size_t>(part[i + 1] / hy));
      rows[row].emplace_back(part[i], part[i + 3]);
      all_x.push_back(part[i]), all_y.push_back(part[i + 1]), all_g.push_back(part[i + 3]);
      largest = std::max(largest, part[i + 3]);
    }
  }
  if (!all_x.empty()) out.profile = profile_band(all_x, all_y, all_g, s.width, s.height);
  std::vector<double> widths, ys, xs;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    auto& row = rows[r];
    std::sort(row.begin(), row.end());
    std::vector<double> x, v, n; // the mean over the points of one x
    for (const auto& [px, pv] : row) {
      if (x.empty() || px - x.back() > 1e-9 * s.width) {
        x.push_back(px), v.push_back(pv), n.push_back(1);
      } else {
        v.back() += pv, n.back() += 1;
      }
    }
    for (std::size_t i = 0; i < v.size(); ++i)
      v[i] /= n[i];
    if (v.empty() || *std::max_element(v.begin(), v.end()) < 0.5 * largest) continue;
    const auto [width, where] = half_maximum_width(x, v);
    if (width < 0) continue; // a diffuse row (a second-gradient solid straining throughout)
    if (where < 0.1 * s.width || where > 0.9 * s.width) continue;
    widths.push_back(width), ys.push_back((static_cast<double>(r) + 0.5) * hy), xs.push_back(where);
  }
  out.band_rows = static_cast<unsigned>(widths.size());
  if (widths.size() < 2 || !(largest > 0)) return;
  const BandLine line = fit_band_line(ys, xs); // the band's run per unit rise
  out.band_x = line.x0, out.band_y = line.y0, out.band_slope = line.slope;
  out.band_angle_deg = band_angle_deg(line.slope);
  out.band_width = normal_width(widths, line.slope);
  out.band_cells = out.band_width / (s.width / out.cells_x);
}

// One load step: the platen moved by inc (displacement control), or moved as far as the
// dissipation tau asks (the classical solid under dissipation control).
// Under arc-length control tau is the step's length (m).
template <class Solid>
StepReport solve_step(Solid& solid, double& target, bool controlled, double inc, double tau,
                      bool arc_length) {
  if (controlled) {
    double motion = target;
    StepReport r;
    if (arc_length) {
      ArcLengthControl c;
      c.boundary = 2, c.direction = Vec2({0, 1}), c.length = tau; // the top platen
      r = solid.solve(motion, c);
    } else if constexpr (std::is_same_v<Solid, QuasiStaticSolid>) {
      DissipationControl c;
      c.boundary = 2, c.direction = Vec2({0, 1}), c.dissipation = tau;
      r = solid.solve(motion, c);
    }
    if (r.converged) target = motion;
    return r;
  }
  (void)controlled, (void)tau, (void)arc_length;
  target -= inc;
  const StepReport r = solid.solve(Vec2());
  if (!r.converged) target += inc;
  return r;
}

// What the path's loop carries from one step to the next, beside the solid and out's curves.
struct PathState {
  double increment = 0, tau = 0, tau_max = 0, first_slope = 0, most_strain = 0;
  unsigned cuts = 0, successes = 0;
  bool controlled = false;
  std::vector<double> kappa_at_peak; // this rank's points' band measure at the peak
  PointStates window;                // this rank's points at the start of the W2 window
  double window_travel = 0;          // the platen's travel since then, m
  KineticsHistory kinetics;          // this rank's points' internal motion, step by step
};

// Every value of a resumed path (target: the platen's displacement), in one list for saving
// and loading (PathRecorder appends the wall time).
auto path_fields(PathState& p, double& target, LocalisationRun& o) {
  return [&](auto& ar) {
    ar& p.increment& p.tau& p.tau_max& p.first_slope& p.most_strain& p.cuts& p.successes;
    ar& p.controlled& p.kappa_at_peak& target;
    ar& o.strain& o.stress& o.dissipation& o.w2_negative_fraction& o.w2_min_normalised;
    ar& o.peak_stress& o.peak_strain& o.first_controlled_step& o.snap_back& o.first_w2_step;
    ar& o.first_w2_strain& o.first_w2_stress& o.first_w2_x& o.first_w2_y& o.iterations;
    ar& o.failed_steps;
    ar& p.window& p.window_travel& o.window_step& o.window_negative_fraction;
    ar& o.window_min_normalised& o.first_window_w2& o.first_window_w2_x& o.first_window_w2_y;
    ar& o.window_negative& o.window_negative_points& o.meso_w2_negative_fraction;
    ar& o.meso_w2_min_normalised& o.first_meso_w2_step& o.first_meso_w2_x& o.first_meso_w2_y;
    ar& p.kinetics& o.acceptance;
  };
}

// The layout of path_fields: raise it with every change there, so that a checkpoint of another
// layout is refused by its fingerprint rather than read into the wrong fields (the archive
// cannot tell). 2: the W2 windows, the law's W2 and the internal-motion history; 3: each
// step's acceptance.
constexpr int kPathFieldsLayout = 3;

// What a checkpoint must match to be resumed: the mesh, the solid, the law and the path.
std::string fingerprint(const BiaxialLocalisation& s, unsigned nx, const std::string& law) {
  const auto& m = s.material;
  return SetupFingerprint()("cells_x", nx)("width", s.width)("height", s.height)("law", law)(
             "E", m.young)("nu", m.poisson)("c", m.cohesion)("phi", m.friction_deg)(
             "psi", m.dilatancy_deg)("H", m.softening)("c_r", m.residual_cohesion)(
             "confining", s.confining)("axial_strain", s.axial_strain)("steps", s.steps)(
             "weak_size", s.weak_size)("weak_cohesion", s.weak_cohesion)("D", s.modulus)(
             "dissipation", s.dissipation_control)("arc", s.arc_length)("switch", s.switch_slope)(
             "w2_window", s.w2_window)("layout", kPathFieldsLayout)("stabilisation",
                                                                    s.newton.stabilisation)
      .str();
}

// Where the first W2 <= 0 lies against the band read across it, beside what places drawn at
// random would give (the sample's area share as close to the band's line). Collective.
template <class Solid> void place_against_band(const Solid& solid, LocalisationRun& out) {
  const ProfileBand& band = out.profile;
  const auto distance = [&band](double x, double y) { return band.distance(x, y); };
  // A point's distance from the line, and the area share as close.
  const auto place = [&](double x, double y, double& d, double& share) {
    d = distance(x, y);
    share = area_share_within(solid, distance, d);
  };
  if (out.first_w2_step >= 0)
    place(out.first_w2_x, out.first_w2_y, out.first_w2_profile_distance,
          out.first_w2_share_as_close);
  if (out.first_meso_w2_step >= 0)
    place(out.first_meso_w2_x, out.first_meso_w2_y, out.first_meso_w2_distance,
          out.first_meso_w2_share_as_close);
  if (out.first_window_w2 >= 0)
    place(out.first_window_w2_x, out.first_window_w2_y, out.first_window_w2_distance,
          out.first_window_w2_share_as_close);
  out.band_area_share = area_share_within(solid, distance, 0.5 * band.width);
  const auto& n = out.window_negative;
  std::size_t i = 0;
  for (const unsigned points : out.window_negative_points) {
    double in = 0, all = 0;
    for (const std::size_t end = i + 3 * points; i < end; i += 3) {
      all += n[i + 2];
      if (distance(n[i], n[i + 1]) <= 0.5 * band.width) in += n[i + 2];
    }
    out.window_negative_in_band.push_back(all > 0 ? in / all : -1);
  }
}

// The point law's own W2 of the step just committed, when it has one (an REV's meso W2).
template <class Solid>
void record_meso(const Solid& solid, const PointLaw* law, LocalisationRun& out) {
  std::vector<double> meso;
  if (!law || !law->internal_w2(meso)) return;
  const InternalReading m = read_internal(solid, meso);
  if (out.meso_w2_negative_fraction.empty()) // the initial state's entry
    out.meso_w2_negative_fraction.push_back(0), out.meso_w2_min_normalised.push_back(1);
  out.meso_w2_negative_fraction.push_back(m.negative_fraction);
  out.meso_w2_min_normalised.push_back(m.min_normalised);
  if (out.first_meso_w2_step < 0 && m.min_normalised < 0) {
    out.first_meso_w2_step = static_cast<long>(out.strain.size()) - 1;
    out.first_meso_w2_x = m.where[0], out.first_meso_w2_y = m.where[1];
  }
}

// The law's internal motion at the step just committed, when it has one (an REV's kinetic
// energy and bursts): this rank's points into the history.
void record_kinetics(const PointLaw* law, KineticsHistory& h) {
  std::vector<double> kinetic, burst;
  if (!law || !law->internal_kinetics(kinetic, burst)) return;
  h.kinetic.insert(h.kinetic.end(), kinetic.begin(), kinetic.end());
  h.burst_share.insert(h.burst_share.end(), burst.begin(), burst.end());
}

// The internal motion over the whole path, once the band is known: the steps' area means and
// their reading against the band (when there is one) into out, and every point's history,
// gathered from every rank, into out.kinetics_points (its place, weight, kinetic energy and
// burst share step by step). Collective; nothing without a history on any rank.
template <class Solid>
void finish_kinetics(const Solid& solid, const KineticsHistory& h, LocalisationRun& out) {
  if (dealii::Utilities::MPI::max(static_cast<double>(h.kinetic.size()), MPI_COMM_WORLD) == 0)
    return;
  const bool band = out.profile.width > 0;
  std::vector<char> inside;
  std::vector<double> w, mine;
  std::vector<dealii::Point<2>> x;
  visit(solid, [&](const dealii::Point<2>& p, double weight, const MaterialState&, double,
                   const Tensor2&) {
    x.push_back(p), w.push_back(weight);
    inside.push_back(band && out.profile.distance(p[0], p[1]) <= 0.5 * out.profile.width);
  });
  const KineticsReading k = read_kinetics(h, inside, w);
  // The first entry is the initial state's, as for strain and stress.
  const auto with_start = [](double start, const std::vector<double>& v) {
    std::vector<double> all{start};
    all.insert(all.end(), v.begin(), v.end());
    return all;
  };
  out.burst_area_fraction = with_start(0, k.burst_area_fraction);
  out.kinetic_mean = with_start(0, k.kinetic_mean);
  if (band) {
    out.burst_in_band = with_start(-1, k.burst_in_band);
    out.kinetic_band_ratio = with_start(-1, k.kinetic_ratio);
  }
  const std::size_t n = x.size(), steps = n > 0 ? h.kinetic.size() / n : 0;
  for (std::size_t p = 0; p < n; ++p) {
    mine.insert(mine.end(), {x[p][0], x[p][1], w[p]});
    for (std::size_t t = 0; t < steps; ++t)
      mine.push_back(h.kinetic[t * n + p]);
    for (std::size_t t = 0; t < steps; ++t)
      mine.push_back(h.burst_share[t * n + p]);
  }
  out.kinetics_points.clear();
  for (const auto& part : dealii::Utilities::MPI::all_gather(MPI_COMM_WORLD, mine))
    out.kinetics_points.insert(out.kinetics_points.end(), part.begin(), part.end());
}

// Closes the W2 window at the step just committed and opens the next one there.
template <class Solid>
void record_window(const Solid& solid, const IncrementWork& work, PathState& p,
                   LocalisationRun& out) {
  const IncrementWork::Reading v = work.read(solid, p.window, true);
  out.window_step.push_back(static_cast<long>(out.strain.size()) - 1);
  out.window_negative_fraction.push_back(v.negative_fraction);
  out.window_min_normalised.push_back(v.min_normalised);
  out.window_negative.insert(out.window_negative.end(), v.negative.begin(), v.negative.end());
  out.window_negative_points.push_back(static_cast<unsigned>(v.negative.size() / 3));
  if (out.first_window_w2 < 0 && v.min_normalised < 0) {
    out.first_window_w2 = static_cast<long>(out.window_step.size()) - 1;
    out.first_window_w2_x = v.where[0], out.first_window_w2_y = v.where[1];
  }
  p.window_travel = 0;
}

// point_law: the law keeps its own states (an REV): the band is read on the shear strain, the
// initial stress is measured, and W2 comes from the strain field.
template <class Solid>
void drive(Solid& solid, double& target, const Tensor4& elastic, PointLaw* law,
           const BiaxialLocalisation& s, unsigned nx, const RunCheckpoints& ck,
           LocalisationRun& out) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const bool point_law = law != nullptr;
  const double total = s.axial_strain * s.height, full = total / s.steps;
  const double area = s.width * s.height;
  PathRecorder rec(ck, fingerprint(s, nx, point_law ? law->name() : "drucker-prager"), comm);
  PathState p;
  p.increment = full;
  const auto save = [&] { rec.save(out.strain.size(), solid, law, path_fields(p, target, out)); };
  std::vector<double>& kappa_at_peak = p.kappa_at_peak;
  std::vector<double> kappa;
  double &increment = p.increment, &tau = p.tau, &tau_max = p.tau_max;
  double &first_slope = p.first_slope, &most_strain = p.most_strain;
  unsigned &cuts = p.cuts, &successes = p.successes;
  bool& controlled = p.controlled;
  if (rec.resuming())
    out.resumed_at = rec.resume(solid, law, path_fields(p, target, out), out.strain);
  const IncrementWork work(elastic, point_law);
  PointStates step_start = snapshot(solid); // the committed state, also of a resumed run
  if (!rec.resuming()) p.window = step_start;
  const double window = s.w2_window > 0 ? s.w2_window * s.height : full; // of travel, m
  // The committed state: each point's band measure into kappa, and the platen's stress (its
  // force over the width, compression positive: the points' stresses less the multiplier's
  // yy part). Collective.
  const auto read = [&] {
    double force = 0;
    kappa.clear();
    visit(solid, [&](const dealii::Point<2>&, double w, const MaterialState& m, double lyy,
                     const Tensor2& e) {
      force -= (m.stress[1][1] - lyy) * w;
      kappa.push_back(point_law ? shear_strain(e) : m.plastic_multiplier);
    });
    return dealii::Utilities::MPI::sum(force, comm) / area;
  };
  if (rec.resuming()) {
    read(); // kappa of the committed state, should the path end before another step
  } else {
    const double initial = read();
    out.strain.push_back(0);
    out.stress.push_back(point_law ? initial : s.confining);
    out.dissipation.push_back(0), out.w2_negative_fraction.push_back(0);
    out.w2_min_normalised.push_back(1);
  }
  while (-target < total * (1 - 1e-12)) {
    if (rec.stop()) {
      save();
      out.interrupted = true;
      out.stopped = "interrupted";
      out.seconds = rec.elapsed(), out.checkpoints = rec.written();
      return;
    }
    if (out.strain.size() > s.max_steps) {
      out.stopped = "the step limit (" + std::to_string(s.max_steps) + ") at axial strain " +
                    std::to_string(-target / s.height);
      break;
    }
    const double inc = std::min(increment, total + target), before = target;
    const StepReport r = solve_step(solid, target, controlled, inc, tau, s.arc_length);
    out.iterations += r.iterations;
    if (!r.converged) {
      ++out.failed_steps;
      if (cuts == s.max_cuts) {
        out.stopped = "no convergence at axial strain " + std::to_string(-target / s.height) +
                      (controlled ? (s.arc_length ? " under arc-length control"
                                                  : " under dissipation control")
                                  : "") +
                      " after " + std::to_string(cuts) + " cuts: " + r.failure;
        break;
      }
      (controlled ? tau : increment) /= 2, ++cuts, successes = 0;
      continue;
    }
    solid.commit();
    out.acceptance.record(r);
    if (cuts > 0 && ++successes >= 2)
      (controlled ? tau : increment) *= 2, --cuts, successes = 0;
    else if (controlled && cuts == 0 && r.iterations <= 6)
      tau = std::min(1.5 * tau, tau_max);
    // A controlled step moves the platen at most as far as a displacement step: the curve
    // keeps the resolution of the displacement-controlled one (its peak among others).
    const double moved = std::fabs(target - before);
    if (controlled && moved > full) tau *= full / moved;
    const double stress = read();
    const double strain = -target / s.height;
    const IncrementWork::Reading w = work.read(solid, step_start);
    const double slope =
        (stress - out.stress.back()) / std::max(strain - out.strain.back(), 1e-300);
    out.strain.push_back(strain), out.stress.push_back(stress);
    out.dissipation.push_back(w.dissipation);
    out.w2_negative_fraction.push_back(w.negative_fraction);
    out.w2_min_normalised.push_back(w.min_normalised);
    if (out.first_w2_step < 0 && w.min_normalised < 0) {
      out.first_w2_step = static_cast<long>(out.strain.size()) - 1;
      out.first_w2_strain = strain, out.first_w2_stress = stress;
      out.first_w2_x = w.where[0], out.first_w2_y = w.where[1];
    }
    record_meso(solid, law, out);
    record_kinetics(law, p.kinetics);
    p.window_travel += moved;
    if (p.window_travel >= window * (1 - 1e-9)) record_window(solid, work, p, out);
    if (stress > out.peak_stress) {
      out.peak_stress = stress, out.peak_strain = strain;
      kappa_at_peak = kappa;
      most_strain = strain; // from the peak on
    }
    most_strain = std::max(most_strain, strain);
    out.snap_back = std::max(out.snap_back, most_strain - strain);
    if (out.strain.size() == 2) first_slope = slope;
    if (s.dissipation_control && !controlled && out.strain.size() > 2 && w.dissipation > 0 &&
        slope < s.switch_slope * first_slope) {
      // Near the peak: from here each step dissipates what this one did, up to the work of a
      // full displacement step at the peak force.
      controlled = true, tau = w.dissipation, cuts = 0, successes = 0;
      tau_max = std::max(tau, out.peak_stress * s.width * full);
      out.first_controlled_step = static_cast<long>(out.strain.size());
    }
    if (s.arc_length && !controlled && out.strain.size() > 2 &&
        slope < s.switch_slope * first_slope) {
      // Near the peak: from here each step is as long as this one.
      controlled = true, tau = tau_max = solid.last_step_rms(), cuts = 0, successes = 0;
      out.first_controlled_step = static_cast<long>(out.strain.size());
    }
    if (rec.due(out.strain.size())) save();
    char what[128];
    std::snprintf(what, sizeof what,
                  "axial strain %.4f %%, axial stress %.2f kPa%s, W2 <= 0 on %.1f %%", 100 * strain,
                  stress / 1e3, controlled ? " (path controlled)" : "", 100 * w.negative_fraction);
    rec.progress(out.strain.size() - 1, what, out.iterations);
    if (strain < 0) { // arc length can choose the unloading branch and follow it on
      out.stopped = "the path turned back: the platen rose above its start (axial strain " +
                    std::to_string(strain) + ")";
      break;
    }
  }
  out.end_strain = -target / s.height;
  for (std::size_t k = 1; k < out.strain.size(); ++k)
    if (out.strain[k] >= 2 * out.peak_strain && out.strain[k - 1] < 2 * out.peak_strain) {
      const double t =
          (2 * out.peak_strain - out.strain[k - 1]) / (out.strain[k] - out.strain[k - 1]);
      out.stress_at_twice_peak = out.stress[k - 1] + t * (out.stress[k] - out.stress[k - 1]);
      break;
    }
  measure_band(solid, kappa, kappa_at_peak, s, out);
  if (out.first_w2_step >= 0 && out.band_rows >= 2)
    out.first_w2_band_distance =
        std::fabs(out.first_w2_x - out.band_x - out.band_slope * (out.first_w2_y - out.band_y)) /
        std::sqrt(1 + out.band_slope * out.band_slope);
  if (out.profile.width > 0) place_against_band(solid, out);
  finish_kinetics(solid, p.kinetics, out);
  out.seconds = rec.elapsed(), out.checkpoints = rec.written();
}

} // namespace

double mohr_coulomb_axial_stress(const BiaxialLocalisation& setup, double cohesion) {
  const double phi = setup.material.friction_deg * kPi / 180.0;
  return (setup.confining * (1 + std::sin(phi)) + 2 * cohesion * std::cos(phi)) /
         (1 - std::sin(phi));
}

void check_biaxial_localisation(const BiaxialLocalisation& s, unsigned nx) {
  if (s.newton.stabilisation > 0) // its share is read against a body load's work
    throw InputError("the stabilisation is for the slope study (its share of the body load's "
                     "work): the biaxial has no body load",
                     {}, 0, "Solver/Stabilisation");
  const double ny = s.height / s.width * nx;
  if (!(s.width > 0 && s.height > 0)) throw InputError("the sample's width and height must be > 0");
  if (nx == 0 || std::fabs(ny - std::round(ny)) > 1e-9 * ny)
    throw InputError("the height must be a whole number of cells of width " +
                     std::to_string(s.width / std::max(nx, 1u)) + " m");
  if (!(s.weak_cohesion > 0 && s.weak_cohesion <= 1))
    throw InputError("the weak zone's cohesion fraction must lie in (0, 1]");
  if (s.weak_cohesion < 1 && !(s.material.softening > 0))
    throw InputError("a weakened zone needs a softening modulus (its cohesion is lowered by an "
                     "initial plastic strain)");
  if (s.dissipation_control && s.modulus > 0)
    throw InputError("dissipation control runs on the classical solid only (modulus 0)");
  if (s.dissipation_control && s.arc_length)
    throw InputError("dissipation and arc-length control exclude each other");
  if (!(s.switch_slope > 0 && s.switch_slope < 1 && s.max_steps > 0))
    throw InputError("the switch slope must lie in (0, 1) and the step limit be > 0");
  if (!(s.w2_window >= 0 && s.w2_window < s.axial_strain))
    throw InputError("the W2 window must be >= 0 (0: one displacement step) and below the axial "
                     "strain");
  if (!(s.confining >= 0 && s.axial_strain > 0 && s.steps > 0 && s.modulus >= 0))
    throw InputError("the confining pressure must be >= 0, the axial strain and the steps > 0, "
                     "the modulus >= 0");
  const DruckerPrager law(s.material); // throws for bad material parameters
}

LocalisationRun run_biaxial_localisation(const BiaxialLocalisation& s, unsigned nx,
                                         PointLaw* point_law, const RunCheckpoints& checkpoints) {
  check_biaxial_localisation(s, nx);
  if (point_law && s.weak_cohesion < 1)
    throw InputError("a weak zone lowers the Drucker-Prager cohesion; a point law (REVs) is "
                     "seeded by its own scatter: weak cohesion must be 1");
  if (point_law && s.dissipation_control)
    throw InputError("dissipation control needs the plastic work, which a point law's states "
                     "do not give");
  LocalisationRun out;
  out.cells_x = nx;
  out.cells_y = static_cast<unsigned>(std::lround(s.height / s.width * nx));
  const DruckerPrager law(s.material);
  Triangulation tria(MPI_COMM_WORLD);
  make_rectangle(tria, s.width, s.height, nx, out.cells_y);
  double target = 0; // the top's total vertical displacement, m (read by its BC)
  std::vector<DisplacementBC> bcs{
      {kBottom, false, true, {}, {}},
      {kBottom, true, false, {}, [](const dealii::Point<2>& p) { return p.norm() < 1e-9; }},
      {kSurface,
       false,
       true,
       [&target](const dealii::Point<2>&) {
         return Vec2({0, target});
       },
       {}}};
  const double p = s.confining;
  const std::vector<TractionBC> sides{
      {kLeft, [p](const dealii::Point<2>&, const Vec2& n) { return -p * n; }},
      {kRight, [p](const dealii::Point<2>&, const Vec2& n) { return -p * n; }}};
  const double kappa0 = s.weak_cohesion < 1
                            ? (1 - s.weak_cohesion) * s.material.cohesion / s.material.softening
                            : 0.0;
  const auto initial = [&](const dealii::Point<2>& x, MaterialState& m) {
    m.stress = -p * dealii::unit_symmetric_tensor<3>();
    if (x[0] < s.weak_size && x[1] < s.weak_size) m.plastic_multiplier = kappa0;
  };
  // A point law's points start from its own states (an REV's prepared stress).
  const auto prepare = [&](auto& solid) {
    solid.set_tractions(sides);
    if (!point_law) solid.set_initial_states(initial);
    out.dofs = solid.n_dofs();
    drive(solid, target, point_law ? point_law->elastic_tangent() : law.elastic_tangent(),
          point_law, s, nx, checkpoints, out);
  };
  if (s.modulus > 0 && point_law) {
    SecondGradientSolid solid(tria, *point_law, 0.0, s.modulus, bcs, s.newton);
    prepare(solid);
  } else if (s.modulus > 0) {
    SecondGradientSolid solid(tria, law, 0.0, s.modulus, bcs, s.newton);
    prepare(solid);
  } else if (point_law) {
    QuasiStaticSolid solid(tria, *point_law, 0.0, 2, bcs, s.newton, false, 3);
    prepare(solid);
  } else {
    QuasiStaticSolid solid(tria, law, 0.0, 2, bcs, s.newton, false, 3);
    prepare(solid);
  }
  return out;
}

} // namespace mesogran::fem
