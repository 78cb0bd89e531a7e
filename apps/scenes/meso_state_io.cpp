// The meso recorder's state in a checkpoint (group /meso): every tracker, history and counter
// as one archive, and the DEM states the pending increment and the map interval start from,
// from which their loops are computed again on resume (the loops are a function of the state).
#include "analysis/bursts.hpp"
#include "analysis/evolution.hpp"
#include "apps/scenes/meso_detail.hpp"
#include "apps/scenes/meso_run.hpp"
#include "base/error.hpp"
#include "dem/contacts.hpp"
#include "dem/io/archive.hpp"
#include "dem/io/checkpoint.hpp"

namespace mesogran::analysis {
void visit(io::Archive& a, Burst& b) {
  a(b.id, b.onset_step, b.peak_step, b.end_step, b.onset_time, b.peak_time, b.end_time);
  a(b.onset_loading, b.peak_loading, b.end_loading, b.peak_energy, b.max_grains, b.lo, b.hi);
  a(b.path, b.last, b.last_lo, b.last_hi, b.last_centroid, b.missed, b.scale);
}
void visit(io::Archive& a, MesoSet& s) {
  a(s.keys);
}
} // namespace mesogran::analysis

namespace mesogran::app {

template <class Ar> void MesoRecorder::visit_state(Ar& a) {
  a(pending_due_, ek_window_sum_, ek_window_n_, rows_, detector_, headers_, history_records_);
  a(w2_rows_, pdf_rows_, provisional_, interval_, warned_interval_);
  a(mean_diameter_, extras_, prev_set_, lapse_ids_, saving_, grains_);
  a(next_w2_map_, map_weight_, map_ek_sum_, map_n_, map_done_, map_end_loading_);
  a(loading_per_step_, *life_, first_loading_, last_loading_, fields_count_);
}

void MesoRecorder::save_state(io::H5File& f) {
  if (!enabled_) return;
  fields_count_ = fields_ ? fields_->count() : 0;
  io::Archive a;
  visit_state(a);
  f.group("/meso");
  f.write_bytes("/meso/state", a.bytes());
  // A state is in the checkpoint when its group is; the loading it was taken at beside it.
  auto sim_group = [&](const char* name, const dem::Simulation& s) {
    const std::string g = std::string("/meso/") + name;
    f.group(g);
    io::save_simulation(f, g, s);
  };
  if (pending_) {
    sim_group("pending", *pending_sim_);
    f.write("/meso/pending_loading", std::vector<double>{pending_->loading});
  }
  if (map_start_) {
    sim_group("map_start", *map_start_sim_);
    f.write("/meso/map_start_loading", std::vector<double>{map_start_->loading});
  }
  if (map_end_) sim_group("map_end", *map_end_);
}

void MesoRecorder::restore_state(const std::string& checkpoint) {
  try {
    const io::H5File f(checkpoint, io::H5File::Mode::kRead);
    if (!f.exists("/meso/state"))
      throw InputError("the checkpoint has no meso-analysis state (a run written before it was "
                       "checkpointed, or with the analysis off): resume it with "
                       "\"Meso analysis/Enabled=false\" in a copy, or start again",
                       checkpoint, 0, "--resume");
    io::Archive a(f.read_bytes("/meso/state"));
    visit_state(a);
    if (!a.at_end()) throw std::runtime_error("the meso state has trailing bytes");
    // Before named records: the flags of pending, map_start, map_end and the loadings of the
    // first two, in that order.
    const bool legacy = f.exists("/meso/flags");
    const std::vector<double> old_flags =
        legacy ? f.read_doubles("/meso/flags") : std::vector<double>{};
    auto saved = [&](const char* name, std::size_t k) {
      return legacy ? old_flags.at(k) > 0 : f.exists(std::string("/meso/") + name);
    };
    auto loading_of = [&](const char* name, std::size_t k) {
      if (legacy) return f.read_doubles("/meso/loadings").at(k);
      return f.read_doubles(std::string("/meso/") + name + "_loading").at(0);
    };
    auto state_of = [&](const char* name, double loading, std::unique_ptr<dem::Simulation>& keep) {
      keep = std::make_unique<dem::Simulation>();
      io::load_simulation(f, std::string("/meso/") + name, *keep);
      const dem::ContactList c = dem::active_contacts(*keep);
      return std::make_unique<analysis::MesoState>(analysis::meso_state(*keep, c, loading));
    };
    if (saved("pending", 0)) pending_ = state_of("pending", loading_of("pending", 0), pending_sim_);
    if (saved("map_start", 1))
      map_start_ = state_of("map_start", loading_of("map_start", 1), map_start_sim_);
    if (saved("map_end", 2)) {
      map_end_ = std::make_unique<dem::Simulation>();
      io::load_simulation(f, "/meso/map_end", *map_end_);
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(std::string("the meso-analysis state cannot be read: ") + e.what(), checkpoint,
                     0, "--resume");
  }
}

} // namespace mesogran::app
