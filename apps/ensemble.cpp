#include "apps/ensemble.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "apps/plots.hpp"
#include "apps/run_directory.hpp"
#include "base/error.hpp"
#include "dem/io/output.hpp"

namespace mesogran::app {

namespace fs = std::filesystem;
using nlohmann::json;

Scatter scatter(const std::vector<double>& v) {
  Scatter s;
  s.n = v.size();
  if (v.empty()) return s;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  for (double x : v)
    s.mean += x;
  s.mean /= static_cast<double>(v.size());
  double ss = 0;
  for (double x : v)
    ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  return s;
}

namespace {

// The numbers of a summary, nested keys joined by '/'; the build block is not a result.
void flatten(const json& j, const std::string& prefix, std::map<std::string, double>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "/" + it.key();
    if (key == "build") continue;
    if (it->is_object())
      flatten(*it, key, out);
    else if (it->is_number())
      out[key] = it->get<double>();
  }
}

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw IoError("cannot find this program's path (/proc/self/exe)", "/proc/self/exe");
  return p.string();
}

// Starts one seed's run with its output in log; returns the child's pid.
pid_t spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const auto& a : args)
    argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw IoError("cannot start a process for the seed", log);
  if (pid == 0) {
    if (!std::freopen(log.c_str(), "w", stdout) || !std::freopen(log.c_str(), "a", stderr))
      _exit(5);
    setenv("OMP_NUM_THREADS", "1", 1);
    execv(argv[0], argv.data());
    _exit(8);
  }
  return pid;
}

// Header columns of a CSV file (empty if it cannot be read).
std::vector<std::string> csv_header(const std::string& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::string> cols;
  if (!std::getline(in, line)) return cols;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');)
    cols.push_back(c);
  return cols;
}

// The curves of every seed on one plot: q/p against axial strain (biaxial), the inertial
// number against the slope angle (tilt).
void draw_overlay(const std::string& out, const std::string& scene,
                  const std::vector<std::pair<long, std::string>>& runs) {
  const bool tilt = scene == "tilt";
  const std::string x = tilt ? "slope_angle_deg" : "axial_strain";
  const std::string png = plot_png(out, "ensemble_overlay.png"); // its script in plots/source
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1000,700\nset output '" << png << "'\n"
     << "set datafile separator ','\nset grid\nset key left top\n"
     << "set title '"
     << (tilt ? "Inertial number (5.1) against the slope angle, every seed"
              : "q/p against axial strain, every seed")
     << "'\nset xlabel '" << (tilt ? "slope angle [deg]" : "axial strain [-]") << "'\n"
     << "set ylabel '" << (tilt ? "I [-]" : "q/p [-]") << "'\n";
  if (tilt) gp << "set logscale y\n";
  std::vector<std::string> series;
  for (const auto& [seed, dir] : runs) {
    const std::string csv = dir + "/timeseries.csv";
    const auto cols = csv_header(csv);
    const auto col = [&](const std::string& name) {
      const auto it = std::find(cols.begin(), cols.end(), name);
      return it == cols.end() ? 0L : static_cast<long>(it - cols.begin()) + 1;
    };
    const long cx = col(x), cph = col("phase"), cy = col(tilt ? "inertial_number" : "q"),
               cp = col("p");
    if (!cx || !cph || !cy || (!tilt && !cp)) continue;
    std::ostringstream s; // rows of the loading phase only (1: biaxial test, 3: tilt)
    s << "'" << csv << "' every ::1 using " << cx << ":(";
    if (tilt)
      s << "$" << cph << "==3 ? $" << cy << " : 1/0";
    else
      s << "$" << cph << "==1 && $" << cp << ">0 ? $" << cy << "/$" << cp << " : 1/0";
    s << ") with lines title 'seed " << seed << "'";
    series.push_back(s.str());
  }
  if (series.empty()) return;
  gp << "plot ";
  for (std::size_t k = 0; k < series.size(); ++k)
    gp << (k ? ", \\\n     " : "") << series[k];
  gp << "\n";
  const std::string script = plot_source(out, "ensemble_overlay.gp");
  io::write_atomically(script, gp.str());
  run_gnuplot(script);
}

} // namespace

int run_ensemble(const EnsembleOptions& o) {
  if (o.seeds < 2) throw InputError("an ensemble needs at least 2 seeds", "--seeds");
  if (o.scene.empty() && o.type != "biaxial" && o.type != "tilt")
    throw InputError("the built-in scenes with a seed are biaxial and tilt", "--type");
  if (!o.scene.empty() && !fs::exists(o.scene))
    throw InputError("cannot open the scene file", o.scene);
  // A folder is never silently reused: an earlier ensemble continues only with --resume.
  if (fs::exists(o.out) && !fs::is_empty(o.out) && !o.resume)
    throw InputError("the folder exists and is not empty (continue it with --resume)", o.out, 0,
                     "--out");
  fs::create_directories(o.out);
  const int jobs =
      o.jobs > 0 ? o.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const std::string exe = self_exe();
  const auto t0 = std::chrono::steady_clock::now();

  struct Seed {
    long seed;
    std::string dir;
    int rc = -1;
  };
  std::vector<Seed> all;
  for (int k = 0; k < o.seeds; ++k) {
    const long s = o.first_seed + k;
    all.push_back({s, o.out + "/seed_" + std::to_string(s)});
  }
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0;
  const auto start_next = [&]() {
    Seed& sd = all[next++];
    const std::string status = read_status(sd.dir);
    if (status == "completed") {
      sd.rc = 0;
      return;
    }
    std::vector<std::string> args = {exe, o.scene.empty() ? o.type : "run"};
    if (fs::exists(sd.dir + "/checkpoint.h5") && o.resume) {
      args.insert(args.end(), {"--resume", sd.dir});
    } else {
      if (!o.scene.empty()) args.push_back(o.scene);
      args.insert(args.end(), {"--out", sd.dir, "--set", "Sample/Seed=" + std::to_string(sd.seed)});
      if (fs::exists(sd.dir)) args.push_back("--overwrite"); // a seed that had not started
      for (const auto& s : o.sets)
        args.insert(args.end(), {"--set", s});
    }
    args.insert(args.end(), {"--quiet", "--threads", "1"});
    running[spawn(args, sd.dir + ".log")] = next - 1;
    std::printf("seed %ld: started (%s.log)\n", sd.seed, sd.dir.c_str());
    std::fflush(stdout);
  };
  while (next < all.size() || !running.empty()) {
    while (next < all.size() && static_cast<int>(running.size()) < jobs)
      start_next();
    if (running.empty()) continue;
    int wstatus = 0;
    const pid_t pid = waitpid(-1, &wstatus, 0);
    if (pid < 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    Seed& sd = all[it->second];
    sd.rc = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
    running.erase(it);
    std::printf("seed %ld: exit %d (%s)\n", sd.seed, sd.rc, read_status(sd.dir).c_str());
    std::fflush(stdout);
  }

  // Statistics over the seeds whose run completed and says it is valid.
  json runs = json::array();
  std::map<std::string, std::vector<double>> values;
  std::vector<std::pair<long, std::string>> done;
  std::string scene;
  std::size_t used = 0;
  for (const Seed& sd : all) {
    json r = {{"seed", sd.seed},
              {"folder", sd.dir},
              {"exit_code", sd.rc},
              {"status", read_status(sd.dir)}};
    std::ifstream in(sd.dir + "/summary.json");
    json summary;
    bool valid = false;
    if (sd.rc == 0 && in) {
      try {
        in >> summary;
        valid = summary.value("valid", false);
      } catch (const std::exception&) {
        valid = false;
      }
    }
    r["valid"] = valid;
    runs.push_back(r);
    if (!valid) continue;
    ++used;
    scene = summary.value("scene", scene);
    std::map<std::string, double> flat;
    flatten(summary, "", flat);
    for (const auto& [k, v] : flat)
      values[k].push_back(v);
    done.emplace_back(sd.seed, sd.dir);
  }
  json stats = json::object();
  std::ostringstream csv;
  csv << "key,n,mean,std,min,max\n";
  csv.precision(10);
  for (const auto& [k, v] : values) {
    // n < valid_runs: some seeds have no such number (a tilt without transition gives null).
    const Scatter s = scatter(v);
    stats[k] = {{"mean", s.mean}, {"std", s.std}, {"min", s.min},
                {"max", s.max},   {"n", s.n},     {"values", v}};
    csv << k << "," << s.n << "," << s.mean << "," << s.std << "," << s.min << "," << s.max << "\n";
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const bool complete = used == all.size();
  json e = {{"scene", scene},       {"scene_file", o.scene},
            {"seeds", o.seeds},     {"first_seed", o.first_seed},
            {"jobs", jobs},         {"sets", o.sets},
            {"valid_runs", used},   {"complete", complete},
            {"wall_seconds", wall}, {"runs", runs},
            {"stats", stats}};
  io::write_atomically(o.out + "/ensemble.json", e.dump(2) + "\n");
  io::write_atomically(o.out + "/ensemble_runs.csv", csv.str());
  if (!done.empty()) draw_overlay(o.out, scene, done);
  for (const char* k :
       {"prepared_porosity", "peak_stress_ratio", "axial_strain_at_peak", "critical_stress_ratio",
        "critical_porosity", "transition_angle_deg", "porosity_phi80_start", "wall_seconds"})
    if (stats.contains(k))
      std::printf("%-28s %.6g +- %.2g (n = %zu)\n", k, stats[k]["mean"].get<double>(),
                  stats[k]["std"].get<double>(), stats[k]["n"].get<std::size_t>());
  std::printf("%zu of %d seeds valid; %s/ensemble.json (%.0f s)\n", used, o.seeds, o.out.c_str(),
              wall);
  // The first failed seed's exit code (README "Exit codes"); 1 if runs ended but are invalid.
  for (const Seed& sd : all)
    if (sd.rc != 0) return sd.rc;
  return complete ? 0 : 1;
}

} // namespace mesogran::app
