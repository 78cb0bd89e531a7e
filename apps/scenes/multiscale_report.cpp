#include "apps/scenes/multiscale_report.hpp"

#include <deal.II/base/mpi.h>

#include <cmath>
#include <cstdio>

#include "apps/plots.hpp"
#include "apps/scenes/meso_detail.hpp"
#include "apps/scenes/scene_run.hpp"
#include "dem/io/output.hpp"

namespace mesogran::app {

void write_report(const SceneParameters& prm, const MultiscaleInput& in, ContinuumRun& run,
                  const fem::LoadStepper& stepper, const W2Record& record, const RevCost& cost,
                  const nlohmann::json& rebalances, double rank_seconds_here,
                  const nlohmann::json& facts, MPI_Comm comm, double seconds) {
  const auto gather = [&](const std::vector<double>& v) {
    std::vector<double> out;
    for (const auto& part : dealii::Utilities::MPI::gather(comm, v, 0))
      out.insert(out.end(), part.begin(), part.end());
    return out;
  };
  const std::vector<double> macro = gather(record.macro), meso = gather(record.meso),
                            gap = gather(record.gap), kin = gather(record.kinetic_term),
                            step_of = gather(record.step_of), sample_of = gather(record.sample_of);
  const nlohmann::json vanish = record.first_vanish(comm);
  const nlohmann::json &vanish_macro = vanish["macro"], &vanish_grain = vanish["meso_grain"],
                       &vanish_weber = vanish["meso_weber"];
  // REV time of every rank: the balance the partition achieved.
  const std::vector<double> rank_seconds =
      dealii::Utilities::MPI::gather(comm, rank_seconds_here, 0);
  if (!run.root()) return;
  const bool any = stepper.any_converged(), limit = stepper.limit_reached();
  const bool controlled = in.steps.displacement_control;
  const fem::LoadStepState& st = stepper.state();
  nlohmann::json j = facts;
  j["geometry"] = in.biaxial ? "biaxial" : "slope";
  j["loading"] = in.loading;
  j["last_converged_load"] = any ? nlohmann::json(stepper.converged_level()) : nlohmann::json();
  j["limit_reached"] = limit;
  j["why"] = stepper.why();
  j["control"] = in.arc_length ? "arc-length" : controlled ? "displacement" : "load";
  if (in.arc_length && in.biaxial && st.has_peak)
    j["largest_axial_strain"] = st.peak; // before a snap-back
  if (controlled && st.has_peak && !in.biaxial) {
    // The failure load of a path-following run: the peak of the load level.
    j["peak_load"] = st.peak;
    j["crest_displacement_at_peak"] = st.peak_displacement;
    j["crest_control_from_step"] =
        st.control_point_from > 0 ? nlohmann::json(st.control_point_from) : nlohmann::json();
  }
  j["steps"] = st.steps;
  j["cuts"] = st.cuts;
  j["rebalances"] = rebalances;
  j["ranks"] = dealii::Utilities::MPI::n_mpi_processes(comm);
  j["threads_per_rank"] = in.settings.threads;
  j["seconds"] = seconds;
  j["rev_calls"] = cost.calls;
  j["rev_seconds"] = cost.seconds;
  j["rev_seconds_per_rank"] = rank_seconds; // this session's (a resumed run starts at zero)
  j["median_step_seconds"] = median(cost.step_seconds);
  j["median_ms_per_rev_call"] = median(cost.ms_per_call);
  nlohmann::json w;
  w["first_macro_W2_nonpositive"] = vanish_macro;
  w["first_meso_W2_grain_nonpositive"] = vanish_grain;
  w["first_meso_W2_weber_nonpositive"] = vanish_weber;
  w["samples"] = macro.size();
  // Pooled over points and steps: dominated by the loading trend all REVs share, and by copies
  // of one sample; the within-step correlation over independent REVs is the one to read.
  w["correlation_macro_meso_grain"] = correlation(macro, meso);
  const IndependentCorrelation ind = within_step_correlation(macro, meso, step_of, sample_of);
  w["correlation_macro_meso_grain_independent"] =
      std::isnan(ind.r) ? nlohmann::json() : nlohmann::json(ind.r);
  w["independent_values"] = ind.values;
  w["correlation_gap_kinetic_term"] = correlation(gap, kin);
  w["note"] =
      "macro: dsigma:deps at the Gauss point (2.4); meso: loop-averaged W2 of (3.20) with the "
      "grain-averaged meso-stress (4.4); gap = macro - meso against the second-order kinetic "
      "term of (2.2) per unit REV volume, the term that separates them in (2.1)";
  j["second_order_work"] = w;
  describe_build(j);
  io::write_atomically(run.file("multiscale_report.json"), j.dump(2) + "\n");
  if (prm.get_bool("Output/Plots")) {
    const std::string unit = in.biaxial                         ? "axial strain [-]"
                             : in.loading == "gravity-rotation" ? "angle [deg]"
                                                                : "gravity factor [-]";
    draw_plots(run.dir(), run.file("timeseries.csv"), kMultiscaleColumns,
               {{"stress.png",
                 "Mean stress over the Gauss points",
                 "load",
                 {"sigma_xx", "sigma_yy"},
                 unit,
                 "stress [Pa] (tension positive)"},
                {"second_order_work.png",
                 "Macro and meso second-order work",
                 "load",
                 {"W2_macro", "W2_meso_grain", "W2_meso_weber"},
                 unit,
                 "W2 [Pa]"},
                {"cost.png", "Time per load step", "load", {"step_seconds"}, unit, "[s]"}});
  }
  if (controlled && st.has_peak && !in.biaxial)
    std::printf("multiscale: %s control, peak load %.6g at a crest displacement of %.4g m; "
                "%s\n",
                in.arc_length ? "arc-length" : "displacement", st.peak, st.peak_displacement,
                limit ? "Newton failed at the smallest step" : stepper.why().c_str());
  std::printf("multiscale: %s, last converged load %.6g after %ld steps (%ld cuts)%s; macro "
              "W2 <= 0 first at %s, meso at %s; median %.3f s per step, %.3f ms per REV call; "
              "%.1f s\n",
              in.biaxial ? "biaxial" : "slope", any ? stepper.converged_level() : std::nan(""),
              st.steps, st.cuts, limit ? ", limit reached" : "",
              vanish_macro["load"].dump().c_str(), vanish_grain["load"].dump().c_str(),
              median(cost.step_seconds), median(cost.ms_per_call), seconds);
}

} // namespace mesogran::app
