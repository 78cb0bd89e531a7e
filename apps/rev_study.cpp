#include "apps/rev_study.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "coupling/rev.hpp"
#include "coupling/rev_library.hpp"

namespace mesogran::app {

std::string run_rev_study(const RevStudyOptions& o) {
  const std::string library = o.library.empty() ? coupling::default_library_dir() : o.library;
  coupling::RevDriving driving;
  driving.relax_max_steps = o.relax_steps;
  coupling::Matrix2 de;
  de << o.lateral, 0, 0, o.axial;
  struct Row {
    long grains;
    double q_mean, q_scatter, p_mean, p_scatter, ms_per_call, prep_seconds;
    double q1_mean, q1_scatter; // after the first increment: nearly elastic
    std::vector<double> q, q1;
  };
  std::vector<Row> rows;
  for (long n : o.sizes) {
    Row row{n, 0, 0, 0, 0, 0, 0, 0, 0, {}, {}};
    std::vector<double> ps;
    double seconds = 0;
    long calls = 0;
    for (int s = 1; s <= o.seeds; ++s) {
      coupling::RevSampleSpec spec = coupling::guo_zhao_spec();
      spec.grains = n;
      spec.seed = static_cast<std::uint64_t>(s);
      const auto t0 = std::chrono::steady_clock::now();
      coupling::Rev rev(coupling::load_or_prepare(spec, library));
      row.prep_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (int k = 0; k < o.increments; ++k) {
        seconds += rev.deform(de, driving).seconds;
        ++calls;
        if (k == 0) {
          const coupling::Matrix2 s1 = rev.stress(true);
          row.q1.push_back(std::fabs(s1(1, 1) - s1(0, 0)));
        }
      }
      const coupling::Matrix2 st = -rev.stress(true);  // compression positive, as in the thesis
      row.q.push_back(std::fabs(st(1, 1) - st(0, 0))); // (3.1)
      ps.push_back(0.5 * (st(0, 0) + st(1, 1)));       // (3.2)
    }
    const auto stats = [](const std::vector<double>& v, double& mean, double& scatter) {
      mean = 0;
      for (double x : v)
        mean += x / static_cast<double>(v.size());
      double var = 0;
      for (double x : v)
        var +=
            (x - mean) * (x - mean) / static_cast<double>(std::max<std::size_t>(1, v.size() - 1));
      scatter = std::sqrt(var) / mean;
    };
    stats(row.q, row.q_mean, row.q_scatter);
    stats(row.q1, row.q1_mean, row.q1_scatter);
    stats(ps, row.p_mean, row.p_scatter);
    row.ms_per_call = 1e3 * seconds / static_cast<double>(calls);
    rows.push_back(row);
  }
  const double reference = rows.back().q_mean, reference1 = rows.back().q1_mean;
  nlohmann::json j;
  j["path"] = {{"increments", o.increments},
               {"eps_xx", o.lateral},
               {"eps_yy", o.axial},
               {"hold_steps", o.relax_steps},
               {"seeds", o.seeds}};
  std::fprintf(stderr, "%8s %12s %10s %12s | %12s %10s %12s %10s | %12s %10s\n", "grains",
               "q1 [Pa]", "scatter", "error", "q [Pa]", "scatter", "error", "p [Pa]", "ms per call",
               "prep [s]");
  for (const Row& r : rows) {
    const double error = std::fabs(r.q_mean - reference) / reference;
    const double error1 = std::fabs(r.q1_mean - reference1) / reference1;
    std::fprintf(stderr,
                 "%8ld %12.1f %9.2f%% %11.2f%% | %12.1f %9.2f%% %11.2f%% %10.1f | %12.2f %10.1f\n",
                 r.grains, r.q1_mean, 100 * r.q1_scatter, 100 * error1, r.q_mean, 100 * r.q_scatter,
                 100 * error, r.p_mean, r.ms_per_call, r.prep_seconds);
    j["sizes"].push_back({{"grains", r.grains},
                          {"q_mean", r.q_mean},
                          {"q_scatter", r.q_scatter},
                          {"q_error_vs_largest", error},
                          {"p_mean", r.p_mean},
                          {"p_scatter", r.p_scatter},
                          {"ms_per_call", r.ms_per_call},
                          {"preparation_seconds", r.prep_seconds},
                          {"q_per_seed", r.q},
                          {"q_first_mean", r.q1_mean},
                          {"q_first_scatter", r.q1_scatter},
                          {"q_first_error_vs_largest", error1}});
  }
  return j.dump(2) + "\n";
}

} // namespace mesogran::app
