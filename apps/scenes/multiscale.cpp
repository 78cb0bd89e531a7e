#include "apps/scenes/multiscale.hpp"

#include <deal.II/base/mpi.h>

#include <nlohmann/json.hpp>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>

#include "apps/mpi_session.hpp"
#include "apps/plots.hpp"
#include "apps/scenes/continuum_run.hpp"
#include "apps/scenes/meso_detail.hpp"
#include "apps/scenes/multiscale_envelope.hpp"
#include "apps/scenes/multiscale_input.hpp"
#include "apps/scenes/multiscale_library.hpp"
#include "apps/scenes/multiscale_outputs.hpp"
#include "apps/scenes/multiscale_report.hpp"
#include "apps/scenes/slope.hpp"
#include "base/error.hpp"
#include "coupling/rev_law.hpp"
#include "coupling/rev_library.hpp"
#include "dem/io/output.hpp"
#include "fem/collective.hpp"
#include "fem/geometry.hpp"
#include "fem/solid.hpp"

namespace mesogran::app {

namespace {

// Repartitions the cells so that each weighs the REV seconds its points have cost so far (the
// files of RevLaw::save, any rank count): a collective call.
void repartition_by_cost(fem::Triangulation& tria, const std::vector<std::string>& rev_files) {
  const std::map<std::string, double> cost = coupling::RevLaw::saved_cell_costs(rev_files);
  double mean = 0;
  for (const auto& c : cost)
    mean += c.second / static_cast<double>(cost.size());
  auto weights =
      tria.signals.weight.connect([&](const dealii::Triangulation<2>::cell_iterator& cell,
                                      const dealii::Triangulation<2>::CellStatus) -> unsigned {
        const auto it = cost.find(cell->id().to_string());
        if (it == cost.end() || !(mean > 0)) return 1000;
        return static_cast<unsigned>(std::max(1L, std::lround(1000 * it->second / mean)));
      });
  tria.repartition();
  weights.disconnect();
}

// The mesh and its loads: Guo & Zhao's biaxial sample or a slope.
struct ContinuumModel {
  std::vector<fem::DisplacementBC> bcs;
  std::vector<fem::TractionBC> tractions;
  dealii::Point<2> control; // top right corner of a biaxial sample, the crest of a slope
  double height = 0;        // m, of the sample or the slope
};

ContinuumModel make_model(const SceneParameters& prm, const MultiscaleInput& in,
                          fem::Triangulation& tria, const fem::LoadStepper& stepper) {
  ContinuumModel m;
  const double pressure = in.pressure;
  const auto confine = [pressure](const dealii::Point<2>&, const fem::Vec2& n) {
    return -pressure * n;
  };
  const double height = prm.positive("Geometry/Height");
  m.height = height;
  if (in.biaxial) {
    const double width = prm.positive("Geometry/Width");
    fem::make_rectangle(tria, width, height,
                        static_cast<unsigned>(prm.get_integer("Geometry/Cells x")),
                        static_cast<unsigned>(prm.get_integer("Geometry/Cells y")));
    // Smooth platens (Guo & Zhao): base and top on rollers, the top pushed down by
    // level * height; the centre of the base pinned against sliding; sides confined.
    const double centre = 0.5 * width, tol = 1e-9 * width;
    m.bcs.push_back({fem::kBottom, false, true, {}, {}});
    m.bcs.push_back({fem::kSurface,
                     false,
                     true,
                     [&stepper, height](const dealii::Point<2>&) {
                       fem::Vec2 u;
                       u[1] = -stepper.level() * height;
                       return u;
                     },
                     {}});
    m.bcs.push_back({fem::kBottom, true, false, {}, [centre, tol](const dealii::Point<2>& p) {
                       return std::fabs(p[0] - centre) < tol;
                     }});
    m.tractions.push_back({fem::kLeft, confine});
    m.tractions.push_back({fem::kRight, confine});
    m.control = dealii::Point<2>(width, height);
    return m;
  }
  const fem::SlopeGeometry geo = read_slope_shape(prm);
  try {
    fem::make_slope(tria, geo);
  } catch (const InputError& e) {
    throw prm.invalid("Geometry/Height", e.what());
  }
  // Base fixed, sides on rollers; the free surface carries the REVs' confinement, which
  // balances their initial isotropic stress (a surcharge p on the slope).
  m.bcs.push_back({fem::kBottom, true, true, {}, {}});
  m.bcs.push_back({fem::kLeft, true, false, {}, {}});
  m.bcs.push_back({fem::kRight, true, false, {}, {}});
  m.tractions.push_back({fem::kSurface, confine});
  m.control = dealii::Point<2>(geo.crest_width, height);
  return m;
}

// The Gauss-point fields of a committed step (one VTU piece per rank, the record written by
// rank 0) and the mesh fields, added to gauss.pvd and mesh.pvd at loading at.
void write_step_fields(ContinuumRun& run, const coupling::RevLaw& law,
                       const fem::QuasiStaticSolid& solid, bool kinetic_stress, long steps,
                       double at, unsigned rank, unsigned ranks) {
  const GaussFields g = gauss_fields(law, kinetic_stress, rank);
  char piece[64];
  std::snprintf(piece, sizeof piece, "gauss_%04ld_%03u.vtu", steps, rank);
  write_gauss_piece(run.dir() + "/fields/" + piece, g.x, g.fields);
  const std::string mesh =
      solid.write_vtu(run.dir() + "/fields", "mesh", static_cast<unsigned>(steps));
  std::vector<std::string> pieces, fnames;
  for (unsigned r = 0; r < ranks; ++r) {
    std::snprintf(piece, sizeof piece, "gauss_%04ld_%03u.vtu", steps, r);
    pieces.push_back(piece);
  }
  for (const auto& c : g.fields)
    fnames.push_back(c.first);
  char record[64];
  std::snprintf(record, sizeof record, "gauss_%04ld.pvtu", steps);
  if (rank == 0) write_gauss_record(run.dir() + "/fields/" + record, pieces, fnames);
  run.add_field("gauss.pvd", at, std::string("fields/") + record);
  run.add_field("mesh.pvd", at, "fields/" + mesh);
}

// The REVs and the solver of the current partition; rebuilt from a checkpoint after a
// repartition (the REVs of a cell then live on its new rank).
class RevSolid {
public:
  // group_of: each point's pressure level of the library (geostatic REVs), or null.
  RevSolid(const RevLibrary& lib, const MultiscaleInput& in, fem::Triangulation& tria,
           const ContinuumModel& model, double density,
           std::function<std::size_t(const fem::QuadraturePointKey&)> group_of, MPI_Comm comm)
      : lib_(lib), in_(in), tria_(tria), model_(model), density_(density),
        group_of_(std::move(group_of)), comm_(comm),
        rank_(dealii::Utilities::MPI::this_mpi_process(comm)),
        ranks_(dealii::Utilities::MPI::n_mpi_processes(comm)) {}
  // New REVs and solver on the current partition, loaded from the pieces when given.
  void build(const std::vector<std::string>& solid_in, const std::vector<std::string>& revs_in) {
    solid_.reset();
    law_ = std::make_unique<coupling::RevLaw>(lib_.samples, in_.settings);
    if (group_of_) law_->set_groups(lib_.seeds, group_of_);
    solid_ = std::make_unique<fem::QuasiStaticSolid>(tria_, *law_, density_, in_.degree, model_.bcs,
                                                     in_.newton, false, in_.gauss);
    solid_->set_tractions(model_.tractions);
    if (!solid_in.empty()) {
      solid_->load(solid_in);
      fem::on_every_rank(comm_, [&] { law_->load(revs_in); }); // each rank's own REVs
    }
    solid_->set_updated_lagrangian(in_.updated_lagrangian); // after load: the moved mesh
  }
  coupling::RevLaw& law() { return *law_; }
  fem::QuasiStaticSolid& solid() { return *solid_; }
  // This rank's REV seconds over every partition of the run.
  double seconds() const { return seconds_before_ + law_->seconds(); }
  // The envelope saved with every checkpoint (none: null).
  void set_envelope(RunEnvelope* e) { envelope_ = e; }
  // The run's first W2 <= 0, saved with every checkpoint (none: null).
  void set_record(const W2Record* r) { record_ = r; }
  // This rank's pieces and the run's checkpoint of state (collective).
  void checkpoint(ContinuumRun& run, const fem::LoadStepState& state) {
    solid_->save(run.piece("solid", rank_, "bin"));
    law_->save(run.piece("revs", rank_, "h5"));
    nlohmann::json scene = nlohmann::json::object();
    if (envelope_) {
      envelope_->save(run.piece("envelope", rank_, "h5"));
      scene["envelope"] = envelope_->record();
    }
    if (record_) scene["w2_first"] = record_->first_vanish(comm_);
    run.checkpoint(state, scene);
  }
  // Load balance: the busiest rank's REV time since the last check against the mean; above
  // threshold the cells are repartitioned by their measured cost, through a checkpoint.
  // Returns the record of the repartition (step, imbalance, points per rank before and
  // after), or null (collective).
  nlohmann::json rebalance_if_needed(ContinuumRun& run, const fem::LoadStepState& state,
                                     double threshold) {
    const double mine = seconds() - balance_mark_;
    const auto m = dealii::Utilities::MPI::min_max_avg(mine, comm_);
    balance_mark_ = seconds();
    if (!(m.avg > 0 && m.max / m.avg > threshold)) return nullptr;
    checkpoint(run, state);
    const std::vector<std::string> s_files = run.pieces("solid", "bin", ranks_),
                                   r_files = run.pieces("revs", "h5", ranks_);
    seconds_before_ += law_->seconds();
    const std::size_t before = law_->keys().size();
    solid_.reset();
    law_.reset();
    repartition_by_cost(tria_, r_files);
    build(s_files, r_files);
    balance_mark_ = seconds_before_;
    nlohmann::json e;
    e["step"] = state.steps;
    e["imbalance"] = m.max / m.avg;
    e["points_before"] = dealii::Utilities::MPI::gather(comm_, before, 0);
    e["points_after"] = dealii::Utilities::MPI::gather(comm_, law_->keys().size(), 0);
    return e;
  }

private:
  const RevLibrary& lib_;
  const MultiscaleInput& in_;
  fem::Triangulation& tria_;
  const ContinuumModel& model_;
  double density_;
  std::function<std::size_t(const fem::QuadraturePointKey&)> group_of_;
  MPI_Comm comm_;
  unsigned rank_, ranks_;
  std::unique_ptr<coupling::RevLaw> law_;
  std::unique_ptr<fem::QuasiStaticSolid> solid_;
  double seconds_before_ = 0; // REV seconds of the laws before the last repartition
  double balance_mark_ = 0;   // the balance check's mark
  RunEnvelope* envelope_ = nullptr;
  const W2Record* record_ = nullptr;
};

// The library beside the run (REV/Envelope): for geostatic REVs the level of the slope's
// mid-height overburden; none when a resumed checkpoint holds none (collective).
std::unique_ptr<RunEnvelope> make_envelope(const MultiscaleInput& in, const RevLibrary& lib,
                                           const ContinuumRun& run, MPI_Comm comm) {
  if (!in.envelope) return nullptr;
  if (run.resumed() && !run.saved_scene().contains("envelope")) {
    if (run.root())
      std::fprintf(stderr, "multiscale: the checkpoint holds no REV envelope; the run goes on "
                           "without one\n");
    return nullptr;
  }
  const std::size_t level = lib.slope ? lib.level_at({0, 0.5 * lib.slope->height}) : 0;
  auto e = std::make_unique<RunEnvelope>(
      lib.level(level), in.settings,
      in.biaxial ? std::optional<double>(-in.pressure) : std::nullopt, comm);
  if (run.resumed())
    fem::on_every_rank(comm, [&] {
      e->load(run.saved_pieces("envelope", "h5"), run.saved_scene().at("envelope"));
    });
  return e;
}

} // namespace

int run_multiscale(const SceneParameters& prm, const RunOptions& options) {
  const MpiSession mpi;
  const MPI_Comm comm = MPI_COMM_WORLD;
  const unsigned rank = dealii::Utilities::MPI::this_mpi_process(comm);
  const unsigned ranks = dealii::Utilities::MPI::n_mpi_processes(comm);
  const bool root = rank == 0;
  const auto t0 = std::chrono::steady_clock::now();

  // ---- Input, all checked before anything runs; the folder before minutes of REV preparation.
  const MultiscaleInput in = read_multiscale_input(prm, options);
  refuse_stabilisation(prm, in.newton);
  fem::LoadStepper stepper(in.steps);
  ContinuumRun run(prm, options, comm, kMultiscaleColumns);
  if (options.check_only) return 0;

  // ---- The REV, the mesh and, for a continued run, the progress and a partition weighted by
  // the REV cost measured so far (each cell weighs its REVs' seconds), on any number of ranks.
  const std::string library = library_dir(prm);
  const std::optional<fem::SlopeGeometry> geo =
      in.biaxial ? std::nullopt : std::optional(read_slope_shape(prm));
  const RevLibrary lib = prepare_library(in, geo ? &*geo : nullptr, library, comm);
  const std::vector<dem::Simulation>& samples = lib.samples;
  const dem::Simulation& sample = samples.front();
  fem::Triangulation tria(comm);
  const ContinuumModel model = make_model(prm, in, tria, stepper);
  if (run.resumed()) {
    stepper.resume(run.saved_state());
    repartition_by_cost(tria, run.saved_pieces("revs", "h5"));
  }
  // Biaxial: no gravity, the sample is weightless (density 0). Geostatic REVs: each point's
  // level from its overburden at the first gravity factor.
  RevSolid rs(lib, in, tria, model, in.biaxial ? 0.0 : library_density(samples), lib.groups(),
              comm);
  if (run.resumed())
    rs.build(run.saved_pieces("solid", "bin"), run.saved_pieces("revs", "h5"));
  else
    rs.build({}, {});
  // Geostatic REVs carry the stress of gravity at Start, nearly: what they miss of equilibrium
  // is ramped on (a resumed or rebuilt solid reads it from the checkpoint).
  if (in.geostatic && !run.resumed())
    rs.solid().hold_imbalance(gravity_of_loading(in.loading, in.gravity, in.steps.start));
  const auto gravity_at = [&](double lv) { return gravity_of_loading(in.loading, in.gravity, lv); };
  const std::unique_ptr<RunEnvelope> envelope = make_envelope(in, lib, run, comm);
  rs.set_envelope(envelope.get());
  run.open(stepper.state().steps);
  const auto n_points = dealii::Utilities::MPI::sum(rs.law().keys().size(), comm);
  if (root)
    std::fprintf(stderr,
                 "multiscale: %s, %u Gauss points (REVs) of %zu grains on %u rank(s) x %d "
                 "thread(s); REV library of %d seeds x %zu pressure level(s) (%u prepared) in "
                 "%s\n",
                 in.biaxial ? "biaxial" : "slope", static_cast<unsigned>(n_points),
                 sample.grains.size(), ranks, in.settings.threads, in.library_seeds,
                 lib.levels.size(), lib.prepared, library.c_str());

  // ---- Outputs of a committed step: Gauss-point and mesh fields, checkpoints.
  const auto write_fields = [&](double at) {
    write_step_fields(run, rs.law(), rs.solid(), in.settings.driving.kinetic_stress,
                      stepper.state().steps, at, rank, ranks);
  };
  const auto write_checkpoint = [&] { rs.checkpoint(run, stepper.state()); };
  nlohmann::json rebalances = nlohmann::json::array();
  W2Record record(rs.law().keys().size(), in.settings.meso, in.settings.driving.kinetic_stress,
                  in.pressure_range);
  if (run.resumed() && run.saved_scene().contains("w2_first"))
    record.restore(run.saved_scene()["w2_first"]);
  rs.set_record(&record);
  const auto rebalance_if_needed = [&] {
    nlohmann::json e = rs.rebalance_if_needed(run, stepper.state(), in.rebalance_threshold);
    if (e.is_null()) return;
    record.reattach(rs.law().keys().size());
    if (root && options.progress)
      std::fprintf(stderr, "step %ld: REV time imbalance %.2f; cells repartitioned\n",
                   stepper.state().steps, e["imbalance"].get<double>());
    rebalances.push_back(std::move(e));
  };

  // ---- Load steps: solve (retried once with the perturbation tangent), cut or commit, record.
  RevCost cost;
  long retries = 0;
  double warned_outside = 0; // REVs out of their pressure range at the last warning
  bool fields_current = false, envelope_warned = false;
  long turned_back = 0; // a slope's arc-length step that turned into elastic unloading
  while (true) {
    // SIGINT / SIGTERM on any rank: every rank checkpoints and stops.
    if (run.stop_requested()) {
      if (stepper.any_converged()) write_checkpoint();
      run.finish("interrupted (checkpoint written)");
      return 3;
    }
    const auto ts = std::chrono::steady_clock::now();
    const double sec0 = rs.law().seconds();
    const long calls0 = rs.law().calls();
    const bool by_displacement = stepper.by_displacement();
    double reached = stepper.converged_level();
    if (in.geostatic) rs.solid().set_imbalance_scale(1 - stepper.ramp());
    fem::StepReport r;
    if (stepper.by_control_point()) {
      // Past the limit point (Past peak control = displacement): the crest's advance.
      r = rs.solid().solve(gravity_at, reached,
                           advance_control_point(rs.solid(), model.control, stepper));
    } else if (by_displacement && in.arc_length && !in.biaxial) {
      // The slope past its peak: the gravity factor (or angle) is the unknown of the path.
      r = rs.solid().solve(
          gravity_at, reached,
          fem::LoadArcLengthControl{stepper.displacement_step(), stepper.last_increment()});
    } else if (by_displacement && in.arc_length) {
      // The platen (boundary condition 1) moves along y by the unknown motion, -level height.
      double motion = -reached * model.height;
      fem::ArcLengthControl c;
      c.boundary = 1, c.direction = fem::Vec2({0.0, 1.0}), c.length = stepper.displacement_step();
      r = rs.solid().solve(motion, c);
      reached = -motion / model.height;
    } else if (by_displacement) {
      r = rs.solid().solve(
          gravity_at, reached,
          {model.control, in.component, in.sense * stepper.displacement_step(), {}});
    } else {
      // The ramp brings gravity on, or (geostatic REVs) their out-of-balance force.
      r = rs.solid().solve((in.geostatic ? 1.0 : stepper.ramp()) * gravity_at(stepper.level()));
    }
    if (!r.converged && !stepper.ramping() && in.retry &&
        rs.law().tangent() != coupling::TangentKind::kPerturbation) {
      if (root && options.progress)
        std::fprintf(stderr, "load %.6g: %s; retried with the perturbation tangent\n",
                     stepper.level(), r.failure.c_str());
      rs.law().set_tangent(coupling::TangentKind::kPerturbation);
      ++retries;
      continue;
    }
    rs.law().set_tangent(in.settings.tangent); // back to the scene's tangent after a retry
    if (!r.converged) {
      if (root && options.progress && !stepper.ramping())
        std::fprintf(stderr, "load %.6g: %s; the step is halved\n", stepper.level(),
                     r.failure.c_str());
      if (!stepper.failed(r.failure)) break;
      continue;
    }
    rs.solid().commit();
    const double level = by_displacement ? reached : stepper.level();
    const double step_seconds = dealii::Utilities::MPI::max(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count(), comm);

    // Point statistics of the step, summed over every rank.
    W2Sums sums = record.add_step(rs.law(), level, stepper.state().steps + 1,
                                  !stepper.ramping()); // (before converged)
    sums.sum_over_ranks(comm);
    const fem::Vec2 u_control = rs.solid().displacement_near(model.control); // collective
    const double secs = dealii::Utilities::MPI::sum(rs.law().seconds() - sec0, comm);
    const long calls = dealii::Utilities::MPI::sum(rs.law().calls() - calls0, comm);
    cost.add(secs, calls, step_seconds);
    std::optional<EnvelopeRow> erow;
    if (envelope) {
      coupling::Matrix2 run_mean;
      run_mean << sums.sigma_xx, sums.sigma_xy, sums.sigma_xy, sums.sigma_yy;
      erow = envelope->step(rs.law(), level, run_mean / sums.area);
      if (!erow && root && !envelope_warned)
        std::fprintf(stderr, "multiscale: the REV envelope stopped %s; the run goes on\n",
                     envelope->stopped().c_str());
      envelope_warned = !erow;
    }
    const double moved = in.sense * u_control[in.component];
    const bool more = stepper.converged(level, r.iterations, r.line_searches, moved,
                                        {{u_control[0], u_control[1]}});
    // Past the peak the crest moving back with W2 > 0 everywhere is elastic unloading, not a
    // snap-back (whose band goes on straining, W2 <= 0): the softening branch is lost.
    // A prescribed advance of the crest (Past peak control) reloads from there instead.
    const bool unloading = by_displacement && in.arc_length && !in.biaxial &&
                           !in.steps.control_point_past_limit && stepper.moving_back_past_peak() &&
                           !(sums.w2_macro_negative_area > 0);
    const long steps = stepper.state().steps;
    io::Row row =
        step_row(steps, level, r, sums, calls, secs, step_seconds, stepper.last_cuts(), u_control);
    fill_envelope(row, erow ? &*erow : nullptr);
    run.row(row);
    if (root) warn_pressure(sums, steps, n_points, in.pressure_range, warned_outside);
    if (root && options.progress)
      std::fprintf(stderr,
                   "step %ld  load %.5g  Newton %u%s  syy %.4g  W2 macro %.3g meso %.3g  %.2f s "
                   "(%.2f ms per REV call)\n",
                   steps, level, r.iterations, r.at_noise_floor ? " (at the noise floor)" : "",
                   sums.sigma_yy / sums.area, sums.w2_macro / sums.area, sums.w2_grain / sums.area,
                   step_seconds, calls > 0 ? 1e3 * secs / double(calls) : 0.0);
    fields_current = in.field_interval > 0 && steps % in.field_interval == 0;
    if (fields_current) write_fields(level);
    if (in.checkpoint_interval > 0 && steps % in.checkpoint_interval == 0) write_checkpoint();
    if (in.rebalance_interval > 0 && ranks > 1 && steps % in.rebalance_interval == 0)
      rebalance_if_needed();
    if (unloading) { // the status says so
      turned_back = steps;
      break;
    }
    if (!more) break;
  }
  if (stepper.any_converged()) {
    if (!fields_current) write_fields(stepper.converged_level());
    write_checkpoint();
  }

  // ---- Report.
  nlohmann::json facts;
  facts["perturbation_retries"] = retries;
  facts["path_turned_back_at_step"] =
      turned_back > 0 ? nlohmann::json(turned_back) : nlohmann::json();
  facts["gauss_points"] = n_points;
  facts["rev_grains"] = sample.grains.size();
  add_library_facts(facts, in, library, lib, points_per_level(lib, rs.law(), comm));
  facts["rev_envelope"] = envelope ? envelope->report() : nlohmann::json();
  if (root && envelope) print_envelope(facts["rev_envelope"]);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_report(prm, in, run, stepper, record, cost, rebalances, rs.seconds(), facts, comm, seconds);
  if (!stepper.any_converged()) {
    run.finish("failed: no converged step");
    return 4;
  }
  // A run that ended where Newton failed below the minimum step did not do what it was asked:
  // it says so, and --resume may go on from its last step with other Solver settings.
  if (turned_back > 0) {
    if (run.root()) std::fprintf(stderr, "multiscale: the path turned back (status)\n");
    run.finish("stopped: past the peak the path turned into elastic unloading at step " +
               std::to_string(turned_back) + " (load " + std::to_string(stepper.converged_level()) +
               "): the softening branch is lost");
    return kExitStoppedAtLimit;
  }
  if (stepper.limit_reached()) {
    char why[200];
    std::snprintf(why, sizeof why,
                  "stopped at the limit: Newton failed below the minimum step after load %.6g, "
                  "before the end",
                  stepper.converged_level());
    run.finish(why);
    return kExitStoppedAtLimit;
  }
  run.finish("completed");
  return 0;
}

} // namespace mesogran::app
