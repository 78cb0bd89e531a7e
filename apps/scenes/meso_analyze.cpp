#include "apps/scenes/meso_run.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dem/io/checkpoint.hpp"

// Offline meso-analysis (mesogran analyze DIR): the pairs of states a run saved, through the
// same recorder as in situ.
namespace mesogran::app {

void MesoRecorder::analyze_pair(dem::Simulation& a, double loading, double loading_per_step,
                                const dem::Simulation& b) {
  if (!enabled_) return;
  offline_ = true;
  capture(a, loading, loading_per_step);
  extras_.increment_steps = static_cast<double>(b.step - a.step); // the increment the run saved
  complete(b);
}

int analyze_saved_states(const SceneParameters& prm, const std::string& dir,
                         const std::string& out) {
  namespace fs = std::filesystem;
  std::vector<std::string> pairs;
  if (fs::is_directory(fs::path(dir) / "meso_states"))
    for (const auto& e : fs::directory_iterator(fs::path(dir) / "meso_states")) {
      const std::string name = e.path().filename().string();
      if (name.size() > 5 && name.compare(name.size() - 5, 5, "_a.h5") == 0)
        pairs.push_back(e.path().string());
    }
  if (pairs.empty())
    throw InputError("no saved states in " + (fs::path(dir) / "meso_states").string() +
                         " (run the scene with Meso analysis/Save states = K)",
                     (fs::path(dir) / "parameters.prm").string(), 0, "Meso analysis/Save states");
  std::sort(pairs.begin(), pairs.end());
  if (fs::exists(out) && fs::equivalent(dir, out))
    throw InputError("the output folder must not be the run folder (its results would be "
                     "overwritten)",
                     out, 0, "--out");
  fs::create_directories(out);
  MesoRecorder rec(prm);
  rec.open(out, false);
  if (!rec.enabled())
    throw InputError("the meso-analysis is disabled", (fs::path(dir) / "parameters.prm").string(),
                     0, "Meso analysis/Enabled");
  dem::Simulation b;
  for (const std::string& pa : pairs) {
    const std::string pb = pa.substr(0, pa.size() - 5) + "_b.h5";
    dem::Simulation a;
    io::SceneState sa, sb;
    try {
      io::load_checkpoint(pa, a, sa);
      io::load_checkpoint(pb, b, sb);
    } catch (const std::exception& e) {
      throw InputError(std::string("cannot read a saved state: ") + e.what(), pa);
    }
    if (!sa.count("loading") || !sa.count("loading_per_step"))
      throw InputError("not a state saved by the meso-analysis (no loading)", pa);
    rec.analyze_pair(a, sa["loading"], sa["loading_per_step"], b);
  }
  rec.finish(b);
  std::fprintf(stderr, "analysed %zu saved snapshots of %s; outputs in %s\n", pairs.size(),
               dir.c_str(), out.c_str());
  return 0;
}

} // namespace mesogran::app
