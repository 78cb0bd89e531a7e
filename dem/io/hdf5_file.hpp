// Thin RAII layer over the HDF5 C API: one file, groups by path, whole-array datasets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mesogran::io {

class H5File {
public:
  enum class Mode { kCreate, kRead };
  // Opens (kRead) or truncates/creates (kCreate) path; throws std::runtime_error naming it
  // (IoError for kCreate).
  H5File(const std::string& path, Mode mode);
  // Closes without a check (an exception is already on its way): call close() to commit.
  ~H5File();
  // Flushes and closes; throws IoError when HDF5 could not write the file out.
  void close();
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;

  // Creates the group at path (parents must exist), e.g. "/grains".
  void group(const std::string& path);
  // Writes a dataset of rows x cols values (cols = 1: a vector); throws IoError.
  void write(const std::string& path, const std::vector<double>& v, std::size_t cols = 1);
  void write(const std::string& path, const std::vector<std::int64_t>& v, std::size_t cols = 1);
  void write_scalar(const std::string& path, double v);
  void write_string(const std::string& path, const std::string& s);
  // Bytes as an 8-bit dataset (archives).
  void write_bytes(const std::string& path, const std::string& bytes);
  std::string read_bytes(const std::string& path) const;
  // Reads a whole dataset; throws if it is missing.
  std::vector<double> read_doubles(const std::string& path) const;
  std::vector<std::int64_t> read_ints(const std::string& path) const;
  double read_scalar(const std::string& path) const;
  std::string read_string(const std::string& path) const; // as write_string stored it
  bool exists(const std::string& path) const;
  const std::string& path() const { return path_; }

private:
  std::string path_;
  long long id_ = -1;
};

} // namespace mesogran::io
