// mesogran: DEM x FEM framework for the inertial transition of granular materials.
//
// This program runs the DEM scenes (drained biaxial test, gravity tilt test), the continuum
// slope (deal.II), the multiscale FEM x DEM model, the verification cases and the benchmark.
//
// Sample runs:
//   mesogran run                                  # default scene (small dense biaxial) -> out/
//   mesogran biaxial scenes/biaxial_S2_dense.prm --out runs/s2 --sample s2.h5
//   mesogran biaxial scenes/biaxial_loose_small.prm --set "Loading/Axial strain rate=0.05"
//   mesogran tilt scenes/tilt_rbc_small.prm --out runs/rbc  # rigid box, gravity tilted to 50 deg
//   mesogran tilt --print-parameters              # every entry, documented with its unit
//   mesogran slope --out runs/slope               # continuum slope, gravity increase to failure
//   mpirun -n 2 mesogran slope scenes/slope_strength_reduction.prm --out runs/fs
//   mesogran multiscale --out runs/ms           # 2 x 4 Q1 elements, a 400-grain REV per Gauss
//   point mpirun -n 2 mesogran multiscale scenes/multiscale_biaxial_guo_zhao.prm --out runs/gz
//   mesogran multiscale scenes/multiscale_slope.prm --threads 2
//   mesogran run scenes/tilt_pbc_dense.prm        # `run` takes the scene type from the file
//   mesogran run --resume runs/s2                 # continue after Ctrl-C / SIGTERM
//   mesogran run scenes/tilt_rbc_dense.prm --check  # validate every input, write nothing
//   mesogran --version                            # the build that makes the results
//   mesogran verify --csv verify.csv              # analytic cases a..h, error vs run time
//   mesogran verify --case d
//   mesogran bench --grains 20000 --steps 2000 --json
//   mesogran rev-study --sizes 100 200 400 800 1600 --seeds 4   # REV size study
//   mesogran localisation --cells 10 20 40     # shear band, classical vs second gradient
//   mesogran localisation --rev-scene scenes/multiscale_biaxial_guo_zhao.prm --cells 2 4
//       --moduli 0 40 --path arc-length        # the same with an REV per Gauss point
//   mesogran ensemble scenes/tilt_pbc_small.prm --seeds 5 --out runs/ens  # mean +- std
//   mesogran bench --grains 20000 --steps 2000 --threads 2 --json
//
// Exit codes (README "Exit codes"): 0 success, 1 verification failed, 2 bad input (nothing
// written or changed), 3 interrupted (checkpoint written), 4 numerical blow-up, 5 a write
// failed (disk full, size limit; the previous checkpoint is intact), 6 the preparation missed
// its targets, 7 out of memory, 8 internal error.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <map>
#include <regex>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "apps/bench.hpp"
#include "apps/build_info.hpp"
#include "apps/ensemble.hpp"
#include "apps/localisation_study.hpp"
#include "apps/mpi_session.hpp"
#include "apps/parameters.hpp"
#include "apps/rev_study.hpp"
#include "apps/scenes/biaxial.hpp"
#include "apps/scenes/meso_run.hpp"
#include "apps/scenes/multiscale.hpp"
#include "apps/scenes/scene_run.hpp"
#include "apps/scenes/slope.hpp"
#include "apps/scenes/tilt.hpp"
#include "apps/verify/verification.hpp"
#include "base/error.hpp"

using namespace mesogran;
using namespace mesogran::app;

namespace {

struct SceneKind {
  std::function<void(dealii::ParameterHandler&)> declare;
  std::function<int(const SceneParameters&, const RunOptions&)> run;
};

const std::map<std::string, SceneKind>& scene_kinds() {
  static const std::map<std::string, SceneKind> kinds = {
      {"biaxial", {declare_biaxial, run_biaxial}},
      {"tilt", {declare_tilt, run_tilt}},
      {"slope", {declare_slope, run_slope}},
      {"multiscale", {declare_multiscale, run_multiscale}}};
  return kinds;
}

// The Scene entry of a scene file (.prm "set Scene = x" or JSON "Scene": "x") and its line,
// or "" and 0.
std::pair<std::string, int> scene_of(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError("cannot open the scene file", file);
  static const std::regex prm(R"re(^\s*set\s+Scene\s*=\s*([A-Za-z_]+))re"),
      json(R"re("Scene"\s*:\s*"([A-Za-z_]+)")re");
  std::string line;
  std::smatch m;
  for (int n = 1; std::getline(in, line); ++n)
    if (std::regex_search(line, m, prm) || std::regex_search(line, m, json)) return {m[1], n};
  return {"", 0};
}

struct SceneArgs {
  std::string file, out = "out", resume, sample;
  std::vector<std::string> sets;
  bool print = false, quiet = false, overwrite = false, check = false;
  std::string threads; // parsed here, so that "abc" is an input error like any other
};

void add_scene_options(CLI::App* c, SceneArgs& a) {
  c->add_option("scene", a.file, "Scene file (.prm or .json)");
  c->add_option("--set", a.sets, "Override an entry: \"Subsection/Key=value\" (repeatable)");
  c->add_option("--out", a.out, "Output folder")->capture_default_str();
  c->add_option("--resume", a.resume, "Continue the run checkpointed in this folder");
  c->add_option("--sample", a.sample,
                "Prepared sample: loaded (preparation skipped) if the file exists, otherwise "
                "written there after the preparation");
  c->add_flag("--print-parameters", a.print,
              "Print every entry with its documentation and default");
  c->add_flag("--quiet", a.quiet, "No progress line");
  c->add_flag("--overwrite", a.overwrite,
              "Clear an earlier run in the --out folder first (refused for a folder that is not "
              "a run folder)");
  c->add_flag("--check", a.check,
              "Validate the scene, the --set entries, the --sample and the folder; write nothing");
  c->add_option("--threads", a.threads,
                "OpenMP threads (default 1; on --resume the checkpoint's count)");
}

// Ranks of the MPI job this process belongs to, read from the launcher's environment
// (MPI itself is started only by the continuum scenes).
int launcher_ranks() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"})
    if (const char* n = std::getenv(v)) return std::max(1, std::atoi(n));
  return 1;
}

// kind "": from the scene file (or the resumed run), default biaxial.
int cmd_scene(std::string kind, const SceneArgs& a) {
  std::string file = a.file;
  int scene_line = 0;
  if (!a.resume.empty()) {
    if (!file.empty()) throw InputError("give either a scene file or --resume, not both", file);
    RunDirectory::require(a.resume, FolderUse::kExtend);
    file = (std::filesystem::path(a.resume) / "parameters.prm").string();
  }
  if (!file.empty()) {
    const auto [in_file, line] = scene_of(file);
    scene_line = line;
    if (kind.empty()) kind = in_file;
    if (kind.empty()) throw InputError("the mandatory entry is missing", file, 0, "Scene");
    if (!in_file.empty() && in_file != kind)
      throw InputError("this file describes a '" + in_file + "' scene, not '" + kind + "'", file,
                       line, "Scene");
  }
  if (kind.empty()) kind = "biaxial";
  const auto it = scene_kinds().find(kind);
  if (it == scene_kinds().end())
    throw InputError("unknown scene type '" + kind + "' (biaxial, tilt, slope, multiscale)", file,
                     scene_line, "Scene");
  if ((kind == "biaxial" || kind == "tilt") && launcher_ranks() > 1)
    throw InputError("a DEM scene runs on one process (use --threads for more cores); start it "
                     "without mpirun, or run slope/multiscale under mpirun",
                     file, scene_line, "Scene");
  SceneParameters prm(it->second.declare);
  if (!file.empty()) {
    prm.parse_file(file);
    if (!a.print) prm.check_mandatory();
  }
  RunOptions opt;
  for (const auto& s : a.sets) {
    if (!a.resume.empty()) {
      const std::string path = s.substr(0, s.find('='));
      const std::string key = path.substr(0, path.find_last_not_of(" \t") + 1);
      // The run's own value again (a command repeated whole) changes nothing and is accepted;
      // an unknown key gets apply_set's error.
      std::string before;
      try {
        before = prm.get(key);
      } catch (const std::exception&) {
        prm.apply_set(s);
        throw;
      }
      prm.apply_set(s);
      const bool changed = prm.get(key) != before;
      if (changed && !may_change_on_resume(key))
        throw InputError(
            "cannot change on --resume (the run would become another experiment); "
            "only the end of the loading, the Output entries and the Newton settings (Solver, "
            "Driving/Tangent) may change",
            "--set", 0, key);
      if (changed) opt.resume_changes.push_back(key + ": " + before + " -> " + prm.get(key));
    } else {
      prm.apply_set(s);
    }
  }
  if (!a.resume.empty() && read_status(a.resume) == "completed") {
    // A completed continuum run goes on to a later end (its checkpoint holds the last
    // converged step); a DEM run's outputs were closed at its end: it is refused.
    bool later_end = false;
    for (const auto& c : opt.resume_changes)
      later_end |= c.rfind("Loading/End:", 0) == 0 || c.rfind("Loading/Max displacement:", 0) == 0;
    const bool continuum = kind == "multiscale" || kind == "slope";
    if (!continuum || !later_end) RunDirectory::require(a.resume, FolderUse::kResume);
    opt.extend = true;
  }
  if (a.print) { // the defaults, or the effective values of the file and --set
    std::cout << prm.to_prm();
    return 0;
  }
  opt.out_dir = a.out;
  opt.resume_dir = a.resume;
  opt.sample_file = a.sample;
  opt.progress = !a.quiet;
  opt.overwrite = a.overwrite;
  opt.check_only = a.check;
  if (a.overwrite && !a.resume.empty())
    throw InputError("--overwrite starts a new run; it cannot go with --resume", "--overwrite");
  if (!a.threads.empty()) {
    std::size_t used = 0;
    int n = 0;
    try {
      n = std::stoi(a.threads, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != a.threads.size() || n < 1 || n > 1024)
      throw InputError("must be a whole number from 1 to 1024, got '" + a.threads + "'",
                       "--threads");
    opt.threads = n;
  }
  const int rc = it->second.run(prm, opt);
  if (rc == 0 && a.check) std::printf("valid: %s\n", file.empty() ? "(defaults)" : file.c_str());
  return rc;
}
// mesogran analyze DIR: the run's own parameters (DIR/parameters.prm) with overrides.
int cmd_analyze(const std::string& dir, std::string out, const std::vector<std::string>& sets) {
  const std::string file = (std::filesystem::path(dir) / "parameters.prm").string();
  if (!std::filesystem::exists(file)) throw InputError("not a run folder (no parameters.prm)", dir);
  const auto [kind, line] = scene_of(file);
  const auto it = scene_kinds().find(kind);
  if (it == scene_kinds().end())
    throw InputError("unknown scene type '" + kind + "'", file, line, "Scene");
  SceneParameters prm(it->second.declare);
  prm.parse_file(file);
  for (const auto& s : sets)
    prm.apply_set(s);
  prm.apply_set("Meso analysis/Save states=0"); // reads states, never writes them
  if (out.empty()) out = (std::filesystem::path(dir) / "analysis").string();
  return analyze_saved_states(prm, dir, out);
}

int cmd_verify(const std::vector<std::string>& ids_in, const std::string& csv) {
  const MpiSession mpi; // the continuum code needs MPI and PETSc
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

// The bench subcommand; its options go to bo and json.
CLI::App* add_bench_command(CLI::App& app, BenchOptions& bo, bool& json) {
  auto* bench = app.add_subcommand("bench", "Benchmark the DEM engine on a dense S2 packing");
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
  bench
      ->add_option("--rounds", bo.rounds,
                   "With --threads > 1: runs of 1 and N threads, alternated (best of each)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  bench->add_option("--lammps", bo.lammps,
                    "Folder (new or empty): write the packing and an input running the same "
                    "steps with LAMMPS gran/hooke/history in 2D (tools/peer/lammps_bench.sh)");
  bench->add_flag("--json", json, "Print JSON (the only format for now)");
  bench->add_flag("--analysis", bo.analysis,
                  "Also time the analyses of one snapshot: contact list and grain loops");

  return bench;
}

// The ensemble subcommand; its options go to eo.
CLI::App* add_ensemble_command(CLI::App& app, EnsembleOptions& eo) {
  auto* ensemble = app.add_subcommand(
      "ensemble", "Run a scene over seeds, one process per core: mean +- standard deviation of "
                  "every summary number (OUT/ensemble.json) and the curves of all seeds");
  ensemble->add_option("scene", eo.scene, "Scene file (default: the built-in scene of --type)");
  ensemble->add_option("--type", eo.type, "Built-in scene without a file: biaxial or tilt")
      ->capture_default_str();
  ensemble->add_option("--seeds", eo.seeds, "Number of seeds")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000));
  ensemble->add_option("--first-seed", eo.first_seed, "Sample/Seed of the first run")
      ->capture_default_str();
  ensemble->add_option("--jobs", eo.jobs, "Runs at once (default: the machine's cores)")
      ->check(CLI::Range(0, 1024));
  ensemble->add_option("--out", eo.out, "Output folder")->capture_default_str();
  ensemble->add_option("--set", eo.sets, "Override an entry in every run (repeatable)");
  ensemble->add_flag("--resume", eo.resume,
                     "Continue an ensemble: completed seeds are kept, the others resumed");

  return ensemble;
}

// The rev-study subcommand; its options go to ro.
CLI::App* add_rev_study_command(CLI::App& app, RevStudyOptions& ro) {
  auto* rev_study = app.add_subcommand(
      "rev-study", "REV size study: stress scatter over seeds, error against the largest REV and "
                   "time per REV call, for 100 to 1,600 grains (JSON on stdout)");
  rev_study->add_option("--sizes", ro.sizes, "Grains per REV")->capture_default_str();
  rev_study->add_option("--seeds", ro.seeds, "Samples per size")->capture_default_str();
  rev_study->add_option("--increments", ro.increments, "Strain increments")->capture_default_str();
  rev_study->add_option("--library", ro.library, "Folder of prepared REVs");

  return rev_study;
}

// Runs body: one message and a documented exit code for every way out; a run folder whose
// status still says "running" is told why it stopped.
template <class Body> int run_reporting_errors(Body&& body) {
  auto fail = [](int code, const std::string& kind, const std::string& what) {
    std::fprintf(stderr, "%s: %s\n", kind.c_str(), what.c_str());
    const std::string dir = unfinished_run();
    if (!dir.empty()) {
      try {
        RunDirectory::mark_failed(dir, kind + ": " + what);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "(the status of %s could not be written either: %s)\n", dir.c_str(),
                     e.what());
      }
    }
    return code;
  };
  try {
    return body();
  } catch (const InputError& e) {
    return fail(2, "input error", e.where());
  } catch (const NumericalError& e) {
    return fail(4, "numerical error", e.what());
  } catch (const IoError& e) {
    return fail(5, "write error", e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    return fail(5, "file system error", e.what());
  } catch (const PreparationError& e) {
    return fail(6, "preparation failed", e.what());
  } catch (const std::bad_alloc&) {
    return fail(7, "out of memory", "the scene needs more memory than this machine gives");
  } catch (const std::length_error& e) {
    return fail(7, "out of memory", std::string("an array would be too large: ") + e.what());
  } catch (const dealii::ExceptionBase& e) {
    return fail(8, "internal error (deal.II)", e.what());
  } catch (const std::exception& e) {
    return fail(8, "internal error", e.what());
  }
}

} // namespace

int main(int argc, char** argv) {
#ifdef __GLIBC__
  // The meso-analysis builds and frees arrays of a few MB at every snapshot. glibc would give
  // them back to the kernel and fault them in again next time (3-4 ms a snapshot at 20,000
  // grains): keep them in the heap instead.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
  CLI::App app{"mesogran: DEM x FEM framework for the inertial transition of granular materials"};
  app.require_subcommand(1);

  SceneArgs run_args, biaxial_args, tilt_args, slope_args, multiscale_args;
  auto* run = app.add_subcommand(
      "run", "Run a scene file of any type (default: the built-in small dense biaxial test)");
  add_scene_options(run, run_args);
  auto* biaxial = app.add_subcommand(
      "biaxial", "Drained biaxial test (thesis 4.1): preparation, then constant axial strain rate");
  add_scene_options(biaxial, biaxial_args);
  auto* tilt = app.add_subcommand(
      "tilt", "Gravity tilt test (thesis 5.1), rigid box (rbc) or periodic in x (pbc)");
  add_scene_options(tilt, tilt_args);
  auto* slope = app.add_subcommand(
      "slope", "Continuum slope (deal.II, plane strain): gravity increase, gravity rotation or "
               "strength reduction to failure; runs under mpirun -n N");
  add_scene_options(slope, slope_args);
  auto* multiscale = app.add_subcommand(
      "multiscale", "FEM x DEM: a periodic DEM sample (REV) at every Gauss point of a biaxial "
                    "sample or a slope, macro vs meso second-order work; runs under mpirun -n N");
  add_scene_options(multiscale, multiscale_args);

  auto* verify =
      app.add_subcommand("verify", "Run the verification cases and print error against run time");
  std::vector<std::string> cases;
  std::string csv;
  verify->add_option("--case", cases, "Case id a..i (repeatable; default all)");
  verify->add_option("--csv", csv, "Also write the table as CSV");

  BenchOptions bo;
  bool json = false;
  auto* bench = add_bench_command(app, bo, json);
  EnsembleOptions eo;
  auto* ensemble = add_ensemble_command(app, eo);
  RevStudyOptions ro;
  auto* rev_study = add_rev_study_command(app, ro);
  LocalisationOptions lo;
  auto* localisation = add_localisation_command(app, lo);

  auto* analyze = app.add_subcommand(
      "analyze", "Meso-analysis of a finished run from the states it saved (Meso analysis/Save "
                 "states = K): meso.csv, bursts, maps and lifespans in DIR/analysis");
  std::string analyze_dir, analyze_out;
  std::vector<std::string> analyze_sets;
  analyze->add_option("dir", analyze_dir, "Run folder")->required();
  analyze->add_option("--out", analyze_out, "Output folder (default DIR/analysis)");
  analyze->add_option("--set", analyze_sets,
                      "Override an entry of the run, e.g. \"Meso analysis/Burst threshold=10\"");

  app.set_version_flag("--version", build_line());
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e); // prints the message and the usage hint
    return 2;
  }
  return run_reporting_errors([&]() -> int {
    if (*run) return cmd_scene("", run_args);
    if (*biaxial) return cmd_scene("biaxial", biaxial_args);
    if (*tilt) return cmd_scene("tilt", tilt_args);
    if (*slope) return cmd_scene("slope", slope_args);
    if (*multiscale) return cmd_scene("multiscale", multiscale_args);
    if (*verify) return cmd_verify(cases, csv);
    if (*analyze) return cmd_analyze(analyze_dir, analyze_out, analyze_sets);
    if (*ensemble) return run_ensemble(eo);
    if (*rev_study) {
      if (ro.seeds < 2 || ro.sizes.empty() || ro.increments < 1)
        throw InputError("--seeds must be >= 2, --increments >= 1, --sizes not empty", "rev-study");
      for (long n : ro.sizes)
        if (n < 20)
          throw InputError("every REV size must be >= 20 grains", "rev-study", 0, "--sizes");
      std::cout << run_rev_study(ro);
      return 0;
    }
    if (*localisation) {
      if (lo.cells.empty() || lo.moduli.empty())
        throw InputError("--cells and --moduli need at least one value", "localisation");
      for (double D : lo.moduli)
        if (!(D >= 0))
          throw InputError("every modulus must be >= 0", "localisation", 0, "--moduli");
      const StudyOutput out = run_localisation_study(lo);
      std::cout << out.json;
      return out.exit_code;
    }
    if (*bench) {
      if (bo.grains <= 0 || bo.steps <= 0 || bo.threads <= 0)
        throw InputError("--grains, --steps and --threads must be positive", "bench");
      std::cout << run_bench(bo);
      return 0;
    }
    return 0;
  });
}
