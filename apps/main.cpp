// mesogran: DEM x FEM framework for the inertial transition of granular materials.
//
// This program runs the DEM scenes, the verification cases and the benchmark.
//
// Sample runs:
//   mesogran run                                  # default scene (400-grain compression) -> out/
//   mesogran run scenes/compression.prm --out runs/c1 --set "Loading/Axial strain rate=0.05"
//   mesogran run --print-parameters               # every entry, documented with its unit
//   mesogran run --resume runs/c1                 # continue after Ctrl-C / SIGTERM
//   mesogran verify --csv verify.csv              # analytic cases a..h, error vs run time
//   mesogran verify --case d
//   mesogran bench --grains 20000 --steps 2000 --json
//   mesogran bench --grains 20000 --steps 2000 --threads 2 --json
//
// Exit codes: 0 success, 1 verification failed, 2 bad input, 3 interrupted (checkpoint
// written), 4 numerical blow-up.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "apps/bench.hpp"
#include "apps/parameters.hpp"
#include "apps/scenes/compression.hpp"
#include "apps/verify/verification.hpp"
#include "dem/error.hpp"

using namespace mesogran;
using namespace mesogran::app;

namespace {

int cmd_run(const std::string& scene_file, const std::vector<std::string>& sets,
            const std::string& out, const std::string& resume, bool print, bool quiet,
            int threads) {
  SceneParameters prm(declare_compression);
  if (print) {
    std::cout << prm.to_prm();
    return 0;
  }
  std::string file = scene_file;
  if (!resume.empty()) {
    if (!file.empty()) throw InputError("give either a scene file or --resume, not both", file);
    file = (std::filesystem::path(resume) / "parameters.prm").string();
  }
  if (!file.empty()) {
    prm.parse_file(file);
    prm.check_mandatory();
  }
  for (const auto& s : sets)
    prm.apply_set(s);
  RunOptions opt;
  opt.out_dir = out;
  opt.resume_dir = resume;
  opt.progress = !quiet;
  if (threads < 0) throw InputError("--threads must be positive", "--threads");
  opt.threads = threads;
  return run_compression(prm, opt);
}

int cmd_verify(const std::vector<std::string>& ids_in, const std::string& csv) {
  std::vector<std::string> ids = ids_in;
  if (ids.empty())
    for (const auto& c : verification_cases())
      ids.push_back(c.first);
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    if (!out) throw InputError("cannot write the CSV file", csv);
    out << "case,quantity,resolution,measured,exact,relative_error,seconds\n";
  }
  int failed = 0;
  std::printf("%-4s %-46s %-24s %14s %14s %10s %8s\n", "case", "quantity", "resolution", "measured",
              "exact", "rel.err", "seconds");
  for (const auto& id : ids) {
    const VerifyResult r = run_verification(id);
    for (const auto& row : r.rows) {
      std::printf("%-4s %-46s %-24s %14.7g %14.7g %10.3e %8.3f\n", row.case_id.c_str(),
                  row.quantity.c_str(), row.resolution.c_str(), row.measured, row.exact,
                  row.rel_error, row.seconds);
      if (out)
        out << row.case_id << ",\"" << row.quantity << "\"," << row.resolution << ","
            << row.measured << "," << row.exact << "," << row.rel_error << "," << row.seconds
            << "\n";
    }
    std::printf("==> case %s %s: %s\n\n", id.c_str(), r.passed ? "PASSED" : "FAILED",
                r.verdict.c_str());
    failed += r.passed ? 0 : 1;
  }
  std::printf("%zu passed, %d failed\n", ids.size() - static_cast<std::size_t>(failed), failed);
  return failed ? 1 : 0;
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"mesogran: DEM x FEM framework for the inertial transition of granular materials"};
  app.require_subcommand(1);

  auto* run = app.add_subcommand("run", "Run a scene (default: the built-in compression scene)");
  std::string scene, out = "out", resume;
  std::vector<std::string> sets;
  bool print = false, quiet = false;
  run->add_option("scene", scene, "Scene file (.prm or .json)");
  run->add_option("--set", sets, "Override an entry: \"Subsection/Key=value\" (repeatable)");
  run->add_option("--out", out, "Output folder")->capture_default_str();
  run->add_option("--resume", resume, "Continue the run checkpointed in this folder");
  run->add_flag("--print-parameters", print,
                "Print every entry with its documentation and default");
  run->add_flag("--quiet", quiet, "No progress line");
  int run_threads = 0;
  run->add_option("--threads", run_threads,
                  "OpenMP threads (default 1; on --resume the checkpoint's count)");

  auto* verify =
      app.add_subcommand("verify", "Run the verification cases and print error against run time");
  std::vector<std::string> cases;
  std::string csv;
  verify->add_option("--case", cases, "Case id a..h (repeatable; default all)");
  verify->add_option("--csv", csv, "Also write the table as CSV");

  auto* bench = app.add_subcommand("bench", "Benchmark the DEM engine on a dense S2 packing");
  BenchOptions bo;
  bool json = false;
  bench->add_option("--grains", bo.grains, "Number of grains")->capture_default_str();
  bench->add_option("--steps", bo.steps, "Timed steps")->capture_default_str();
  bench->add_option("--seed", bo.seed, "Random seed of the packing")->capture_default_str();
  bench->add_option("--threads", bo.threads, "OpenMP threads of the timed steps")
      ->capture_default_str();
  bench->add_option("--skin", bo.skin, "Verlet skin, fraction of the smallest radius")
      ->capture_default_str();
  bench->add_option(
      "--sample", bo.sample,
      "Prepared packing: loaded if the file exists, otherwise prepared and saved there");
  bench->add_flag("--json", json, "Print JSON (the only format for now)");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*run) return cmd_run(scene, sets, out, resume, print, quiet, run_threads);
    if (*verify) return cmd_verify(cases, csv);
    if (*bench) {
      if (bo.grains <= 0 || bo.steps <= 0 || bo.threads <= 0)
        throw InputError("--grains, --steps and --threads must be positive", "bench");
      std::cout << run_bench(bo);
      return 0;
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "input error: %s\n", e.where().c_str());
    return 2;
  } catch (const NumericalError& e) {
    std::fprintf(stderr, "numerical error: %s\n", e.what());
    return 4;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "input error: %s\n", e.what());
    return 2;
  }
  return 0;
}
