// `mesogran bench`: speed and memory of the DEM engine on a dense confined quasi-2D
// packing with the thesis S2 parameters, printed as JSON.
#pragma once

#include <string>

namespace mesogran::app {

struct BenchOptions {
  long grains = 20000;
  long steps = 2000;
  std::uint64_t seed = 1;
  int threads = 1;       // OpenMP threads of the timed steps
  double skin = 0.2;     // Verlet skin, fraction of the smallest radius
  std::string sample;    // checkpoint of the prepared packing: loaded if it exists, else written
  bool analysis = false; // also time the analyses of one snapshot (contact list, grain loops)
  int rounds = 3;        // with threads > 1: alternate 1 and N threads this often, keep the best
  std::string lammps;    // folder: also write the packing and an input for LAMMPS there
};

// Prepares the packing (not timed), runs the steps without I/O; returns the JSON text. With
// threads > 1 the same steps also run on one thread, alternately, for the parallel efficiency.
std::string run_bench(const BenchOptions& options);

} // namespace mesogran::app
