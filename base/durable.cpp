#include "base/durable.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <unistd.h>

#include "base/error.hpp"

namespace mesogran::io {

namespace fs = std::filesystem;

std::string os_error(int err) {
  return err ? std::strerror(err) : "unknown error";
}

namespace {
void sync_path(const std::string& path, int flags, const std::string& name) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw IoError("cannot open to sync: " + os_error(errno), name);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // Some file systems (e.g. tmpfs folders) do not sync folders: only real errors count.
  if (rc != 0 && err != EINVAL && err != EROFS)
    throw IoError("fsync failed: " + os_error(err), name);
}
} // namespace

void sync_file(const std::string& path) {
  sync_path(path, O_RDONLY, path);
}

void sync_parent(const std::string& path) {
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  sync_path(dir.string(), O_RDONLY | O_DIRECTORY, dir.string());
}

void replace_file(const std::string& path, const std::function<void(const std::string&)>& fill,
                  const std::function<void(const std::string&)>& verify) {
  const std::string tmp = path + ".tmp";
  try {
    fill(tmp);
    if (verify) verify(tmp);
    sync_file(tmp);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw IoError("cannot rename " + tmp + " over it: " + ec.message(), path);
  } catch (...) {
    std::error_code ignore;
    fs::remove(tmp, ignore);
    throw;
  }
  sync_parent(path);
}

} // namespace mesogran::io
