// HDF5 from two threads at once (the meso-analysis worker writes loop fields while the main
// thread writes snapshots). The Debian library is not thread-safe: without io's lock this
// crashes or corrupts a file within a few hundred files.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "dem/io/hdf5_file.hpp"

namespace io = mesogran::io;

namespace {
// Writes files dir/t_k.h5 with groups and datasets, reads each back; returns the mismatches.
int write_and_read(const std::string& dir, int t, int files) {
  int bad = 0;
  for (int k = 0; k < files; ++k) {
    const std::string path = dir + "/" + std::to_string(t) + "_" + std::to_string(k) + ".h5";
    std::vector<double> v(2000);
    for (std::size_t i = 0; i < v.size(); ++i)
      v[i] = t * 1e6 + k * 1e3 + static_cast<double>(i);
    {
      io::H5File f(path, io::H5File::Mode::kCreate);
      f.group("/g");
      f.write("/g/v", v, 2);
      f.write_string("/g/s", "thread " + std::to_string(t));
      f.close();
    }
    const io::H5File f(path, io::H5File::Mode::kRead);
    if (f.read_doubles("/g/v") != v || f.read_string("/g/s") != "thread " + std::to_string(t))
      ++bad;
  }
  return bad;
}
} // namespace

TEST(Hdf5, TwoThreadsWriteAndReadAtOnce) {
  const std::string dir = ::testing::TempDir() + "/mesogran_h5_threads";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  int bad[2] = {0, 0};
  std::thread other([&] { bad[1] = write_and_read(dir, 1, 300); });
  bad[0] = write_and_read(dir, 0, 300);
  other.join();
  EXPECT_EQ(bad[0], 0);
  EXPECT_EQ(bad[1], 0);
  std::filesystem::remove_all(dir);
}
