// Durable file replacement: write to path.tmp, flush and fsync, check, rename over path, fsync
// the folder. A failure throws IoError naming the file and the OS error, removes the .tmp and
// leaves the previous file intact.
#pragma once

#include <functional>
#include <string>

namespace mesogran::io {

// fsync of a file that is closed (by path); throws IoError.
void sync_file(const std::string& path);
// fsync of the folder holding path, so that a rename survives a power cut; throws IoError.
void sync_parent(const std::string& path);
// Writes fill(tmp) (which creates tmp and throws on failure), runs verify(tmp) if given, fsyncs
// tmp, renames it over path and fsyncs the folder; on any failure the .tmp is removed and the
// exception rethrown (IoError for the sync and the rename).
void replace_file(const std::string& path, const std::function<void(const std::string&)>& fill,
                  const std::function<void(const std::string&)>& verify = {});
// "Cannot write ...: <strerror(errno)>" for the errno of the last failed call.
std::string os_error(int err);

} // namespace mesogran::io
