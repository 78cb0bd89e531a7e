// A folder of two-slot checkpoints for a followed path (fem/slope_localisation.hpp,
// RunCheckpoints): each checkpoint's pieces (every rank's files) go into the slot not named by
// the progress record, and only then does rank 0 rename a new record naming that slot, so
// that a kill during a write leaves the last whole checkpoint readable.
#pragma once

#include <mpi.h>

#include <boost/archive/binary_iarchive.hpp>
#include <boost/archive/binary_oarchive.hpp>
#include <boost/serialization/string.hpp>
#include <boost/serialization/vector.hpp>

#include <chrono>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "base/durable.hpp"
#include "base/error.hpp"
#include "fem/collective.hpp"
#include "fem/point_law.hpp"

namespace mesogran::fem {

// Checkpoints of one followed path, so that a run on a fine mesh can span sessions: every
// `every` converged steps, and when stop() says so, the solid, the point law's own states and
// the path's state go to dir (PathCheckpointFolder). A resumed run continues from dir's
// checkpoint, with the same setup and number of ranks, along the path the uninterrupted run
// would have taken.
struct RunCheckpoints {
  std::string dir;            // an existing folder for this run's files ("": no checkpoints)
  unsigned every = 10;        // converged steps between checkpoints (0: on stop only)
  bool resume = false;        // continue from dir's checkpoint
  std::function<bool()> stop; // collective; true: checkpoint and return, interrupted
  // Called on rank 0 after every converged step with a one-line summary (the step, the load,
  // the Newton iterations, the wall time so far), so that an hour-long run shows where it is.
  std::function<void(const std::string& line)> progress;
};

// A run's setup as "key=value key=value ...", what a resumed checkpoint must match: doubles
// to 17 significant digits (as printf's %.17g, so that every value is told apart), of any
// length.
class SetupFingerprint {
public:
  SetupFingerprint() { text_.precision(17); }
  // Appends key=value (a bool as 0 or 1).
  template <class T> SetupFingerprint& operator()(const char* key, const T& value) {
    if (text_.tellp() > 0) text_ << ' ';
    text_ << key << '=' << value;
    return *this;
  }
  std::string str() const { return text_.str(); }

private:
  std::ostringstream text_;
};

class PathCheckpointFolder {
public:
  // dir must exist (collective over comm only in write()).
  PathCheckpointFolder(std::string dir, MPI_Comm comm);
  // Whether dir has a progress record.
  static bool exists(const std::string& dir);
  // Writes a checkpoint after `steps` converged steps of a path whose setup reads
  // `fingerprint`: pieces(prefix) writes this rank's files, named prefix + a stem; collective.
  // Throws IoError when a write fails (the previous checkpoint then stays the newest).
  void write(long steps, const std::string& fingerprint,
             const std::function<void(const std::string& prefix)>& pieces);
  // The newest checkpoint's prefix (for the pieces of write()) and steps; throws InputError
  // (key --resume) when there is none, or it was written for another fingerprint or another
  // number of ranks.
  std::string newest(const std::string& fingerprint, long& steps) const;
  // prefix + stem + "_<r>.bin" for every rank r: the files of one piece.
  std::vector<std::string> every_rank(const std::string& prefix, const std::string& stem) const;
  // prefix + stem + "_<this rank>.bin".
  std::string this_rank(const std::string& prefix, const std::string& stem) const;
  MPI_Comm comm() const { return comm_; }

private:
  std::string progress() const { return dir_ + "/progress"; }
  std::string dir_;
  MPI_Comm comm_;
  int rank_ = 0, ranks_ = 1;
  int slot_ = -1; // slot of the newest checkpoint (-1: none yet)
};

// Writes a checkpoint after `steps` converged steps: the solid's save(), the law's save()
// (law may be null), and fields(archive) of this rank's path state (a generic lambda that
// applies `ar & x` to every value, the same for loading). Collective; throws IoError.
template <class Solid, class Fields>
void save_path(PathCheckpointFolder& folder, long steps, const std::string& fingerprint,
               const Solid& solid, const PointLaw* law, Fields&& fields) {
  folder.write(steps, fingerprint, [&](const std::string& prefix) {
    solid.save(folder.this_rank(prefix, "solid"));
    if (law) law->save(folder.this_rank(prefix, "law"));
    io::replace_file(folder.this_rank(prefix, "path"), [&](const std::string& tmp) {
      std::ofstream f(tmp, std::ios::binary);
      {
        boost::archive::binary_oarchive ar(f);
        fields(ar);
      }
      f.close();
      if (!f) throw IoError("cannot write the path's checkpoint", tmp);
    });
  });
}

// Reads the newest checkpoint of save_path into solid, law (may be null) and fields; returns
// its steps. Throws InputError (key --resume) as PathCheckpointFolder::newest and for a file
// that cannot be read.
template <class Solid, class Fields>
long load_path(const PathCheckpointFolder& folder, const std::string& fingerprint, Solid& solid,
               PointLaw* law, Fields&& fields) {
  long steps = 0;
  const std::string prefix = folder.newest(fingerprint, steps);
  solid.load(folder.every_rank(prefix, "solid"));
  // Each rank reads its own REVs and path fields: a failure there fails every rank.
  on_every_rank(folder.comm(), [&] {
    if (law) law->load(folder.every_rank(prefix, "law"));
    const std::string path = folder.this_rank(prefix, "path");
    std::ifstream f(path, std::ios::binary);
    if (!f) throw InputError("cannot read the path's checkpoint", path, 0, "--resume");
    try {
      boost::archive::binary_iarchive ar(f);
      fields(ar);
    } catch (const boost::archive::archive_exception& e) {
      throw InputError(std::string("the path's checkpoint cannot be read: ") + e.what(), path, 0,
                       "--resume");
    }
  });
  return steps;
}

// A drive's side of its checkpoints: the folder (none without RunCheckpoints::dir), the wall
// time of the whole path (the resumed parts summed, saved after the drive's own fields), and
// the stop and the schedule of RunCheckpoints.
class PathRecorder {
public:
  // fingerprint: what a resumed checkpoint must match (the run's setup).
  PathRecorder(const RunCheckpoints& ck, std::string fingerprint, MPI_Comm comm);
  // Seconds of the path so far, the parts before a resume included.
  double elapsed() const;
  // Collective: stop() of RunCheckpoints (false without one).
  bool stop() const { return ck_.stop && ck_.stop(); }
  // A checkpoint is due after this many converged steps.
  bool due(std::size_t steps) const { return folder_ && ck_.every > 0 && steps % ck_.every == 0; }
  bool resuming() const { return ck_.resume; }
  unsigned written() const { return written_; }
  // Reports converged step `steps` through RunCheckpoints::progress (rank 0; nothing without
  // one): what (the drive's load and measure), the iterations so far and the elapsed time.
  void progress(std::size_t steps, const std::string& what, unsigned iterations) const;
  // Writes a checkpoint after `steps` steps (nothing without a folder): save_path with
  // fields and the elapsed time. Collective; throws IoError.
  template <class Solid, class Fields>
  void save(std::size_t steps, const Solid& solid, const PointLaw* law, Fields&& fields) {
    if (!folder_) return;
    double t = elapsed();
    save_path(*folder_, static_cast<long>(steps), fingerprint_, solid, law, [&](auto& ar) {
      fields(ar);
      ar& t;
    });
    ++written_;
  }
  // Reads the newest checkpoint into solid, law and fields (load_path); curve is a field it
  // fills with a value per step, checked against the record's steps. Returns the steps; throws
  // InputError (key --resume).
  template <class Solid, class Fields>
  long resume(Solid& solid, PointLaw* law, Fields&& fields, const std::vector<double>& curve) {
    if (!folder_) throw InputError("a resume needs the checkpoint folder", "", 0, "--resume");
    const long steps = load_path(*folder_, fingerprint_, solid, law, [&](auto& ar) {
      fields(ar);
      ar& before_;
    });
    if (static_cast<long>(curve.size()) != steps)
      throw InputError("the path's checkpoint has " + std::to_string(curve.size()) +
                           " steps where its record says " + std::to_string(steps),
                       ck_.dir, 0, "--resume");
    return steps;
  }

private:
  RunCheckpoints ck_;
  std::string fingerprint_;
  std::unique_ptr<PathCheckpointFolder> folder_;
  double before_ = 0; // seconds of the parts before a resume
  std::chrono::steady_clock::time_point start_;
  unsigned written_ = 0;
  bool root_ = false; // rank 0 of comm: the one that reports progress
};

} // namespace mesogran::fem
