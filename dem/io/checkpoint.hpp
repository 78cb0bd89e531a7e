// Complete, bit-exact state of a Simulation in one HDF5 file, written atomically
// (path.tmp then rename). Restoring it and running on reproduces the uninterrupted run
// exactly with the same binary and thread count: the neighbour list and its order are saved too.
#pragma once

#include <functional>
#include <map>
#include <string>

#include "dem/io/hdf5_file.hpp"
#include "dem/simulation.hpp"

namespace mesogran::io {

// Scene-level state that must survive a restart (protocol phase, counters), by name.
using SceneState = std::map<std::string, double>;

// Saves sim and scene to path atomically (and durably: see durable.hpp); extra writes more
// state into the same file (an analysis's), so that the whole is replaced at once.
void save_checkpoint(const dem::Simulation& sim, const SceneState& scene, const std::string& path,
                     const std::function<void(H5File&)>& extra = {});
// Replaces sim and scene by the content of path; throws std::runtime_error if it is unreadable.
void load_checkpoint(const std::string& path, dem::Simulation& sim, SceneState& scene);

// Writes the complete state of sim under group root ("" for the file's top; the group root
// itself must exist), so that one file can hold many systems (the REVs of a rank).
void save_simulation(H5File& f, const std::string& root, const dem::Simulation& sim);
// Replaces sim by the system stored under root; throws std::runtime_error if it is missing.
void load_simulation(const H5File& f, const std::string& root, dem::Simulation& sim);

} // namespace mesogran::io
