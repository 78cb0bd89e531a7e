#include "dem/io/hdf5_file.hpp"

#include <hdf5.h>

#include <cerrno>
#include <mutex>
#include <stdexcept>

#include "base/error.hpp"
#include "base/durable.hpp"

namespace mesogran::io {

namespace {
std::string os_reason(int err) {
  // HDF5 does not always leave the OS error in errno: name it only when it is one of a write.
  if (err == EFBIG || err == ENOSPC || err == EIO || err == EDQUOT || err == EACCES ||
      err == EROFS || err == EPERM)
    return os_error(err);
  return "disk full, file size limit or I/O error";
}
// The Debian HDF5 is built without its thread-safe option, and the meso-analysis worker
// writes loop fields while the main thread writes snapshots: two calls into the library at
// once crashed a run (a segfault in libhdf5). Every call is made under this lock.
std::recursive_mutex& library() {
  static std::recursive_mutex m;
  return m;
}
using Lock = std::lock_guard<std::recursive_mutex>;

hid_t fid(long long id) {
  return static_cast<hid_t>(id);
}

void check(herr_t status, const std::string& what, const std::string& file) {
  if (status < 0) throw std::runtime_error("HDF5: cannot " + what + " in " + file);
}

template <class T>
void write_array(hid_t file, const std::string& path, const std::vector<T>& v, std::size_t cols,
                 hid_t type, const std::string& fname) {
  const Lock lock(library());
  const hsize_t dims[2] = {cols ? v.size() / cols : 0, cols};
  const hid_t space = H5Screate_simple(cols == 1 ? 1 : 2, dims, nullptr);
  // No modification times: the same state gives the same bytes (resume tests compare files).
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_obj_track_times(dcpl, false);
  const hid_t set = H5Dcreate2(file, path.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  if (set < 0) {
    H5Sclose(space);
    throw IoError("HDF5 cannot create the dataset " + path + " (" + os_reason(errno) + ")", fname);
  }
  herr_t st = v.empty() ? 0 : H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  const int err = errno;
  if (H5Dclose(set) < 0) st = -1;
  H5Sclose(space);
  if (st < 0)
    throw IoError("HDF5 cannot write the dataset " + path + " (" + os_reason(err) + ")", fname);
}

template <class T>
std::vector<T> read_array(hid_t file, const std::string& path, hid_t type,
                          const std::string& fname) {
  const Lock lock(library());
  const hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (set < 0) throw std::runtime_error("HDF5: dataset " + path + " missing in " + fname);
  const hid_t space = H5Dget_space(set);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  std::vector<T> v(static_cast<std::size_t>(n));
  herr_t st = n > 0 ? H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) : 0;
  H5Sclose(space);
  H5Dclose(set);
  check(st, "read " + path, fname);
  return v;
}

} // namespace

H5File::H5File(const std::string& path, Mode mode) : path_(path) {
  const Lock lock(library());
  // A file whose close failed (disk full) stays in HDF5's list; closing it again at exit
  // crashes the library (seen with HDF5 1.10): the OS closes it instead.
  static const bool once = [] { return H5dont_atexit() >= 0; }();
  (void)once;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); // errors are reported by exceptions
  const hid_t id = mode == Mode::kCreate
                       ? H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)
                       : H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id < 0) {
    if (mode == Mode::kCreate)
      throw IoError("HDF5 cannot create the file (" + os_reason(errno) + ")", path);
    throw std::runtime_error("HDF5: cannot open " + path + " (missing, or not an HDF5 file)");
  }
  id_ = id;
}

H5File::~H5File() {
  const Lock lock(library());
  if (id_ >= 0) H5Fclose(fid(id_));
}

void H5File::close() {
  const Lock lock(library());
  if (id_ < 0) return;
  errno = 0;
  const herr_t flushed = H5Fflush(fid(id_), H5F_SCOPE_LOCAL);
  const int err = errno;
  const herr_t closed = H5Fclose(fid(id_));
  id_ = -1;
  if (flushed < 0 || closed < 0)
    throw IoError("HDF5 could not write the file out (" + os_reason(err) + ")", path_);
}

void H5File::group(const std::string& p) {
  const Lock lock(library());
  const hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_obj_track_times(gcpl, false);
  const hid_t g = H5Gcreate2(fid(id_), p.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  if (g < 0)
    throw IoError("HDF5 cannot create the group " + p + " (" + os_reason(errno) + ")", path_);
  H5Gclose(g);
}

void H5File::write(const std::string& p, const std::vector<double>& v, std::size_t cols) {
  write_array(fid(id_), p, v, cols, H5T_NATIVE_DOUBLE, path_);
}
void H5File::write(const std::string& p, const std::vector<std::int64_t>& v, std::size_t cols) {
  write_array(fid(id_), p, v, cols, H5T_NATIVE_INT64, path_);
}
void H5File::write_scalar(const std::string& p, double v) {
  write(p, std::vector<double>{v});
}

void H5File::write_string(const std::string& p, const std::string& s) {
  std::vector<std::int64_t> bytes(s.begin(), s.end());
  write(p, bytes);
}

void H5File::write_bytes(const std::string& p, const std::string& bytes) {
  std::vector<std::uint8_t> v(bytes.begin(), bytes.end());
  write_array(fid(id_), p, v, 1, H5T_NATIVE_UINT8, path_);
}

std::string H5File::read_bytes(const std::string& p) const {
  const auto v = read_array<std::uint8_t>(fid(id_), p, H5T_NATIVE_UINT8, path_);
  return std::string(v.begin(), v.end());
}

std::string H5File::read_string(const std::string& p) const {
  const auto bytes = read_ints(p);
  return std::string(bytes.begin(), bytes.end());
}

std::vector<double> H5File::read_doubles(const std::string& p) const {
  return read_array<double>(fid(id_), p, H5T_NATIVE_DOUBLE, path_);
}
std::vector<std::int64_t> H5File::read_ints(const std::string& p) const {
  return read_array<std::int64_t>(fid(id_), p, H5T_NATIVE_INT64, path_);
}
double H5File::read_scalar(const std::string& p) const {
  const auto v = read_doubles(p);
  if (v.size() != 1) throw std::runtime_error("HDF5: " + p + " is not a scalar in " + path_);
  return v[0];
}
bool H5File::exists(const std::string& p) const {
  const Lock lock(library());
  return H5Lexists(fid(id_), p.c_str(), H5P_DEFAULT) > 0;
}

} // namespace mesogran::io
