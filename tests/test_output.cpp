// Named rows: a table's writer fills its row by column name, and a row that misses a column or
// names one the table does not have is refused instead of shifting every later value.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "dem/io/output.hpp"

namespace {

TEST(NamedRow, ValuesFollowTheColumnsWhateverTheOrderOfFilling) {
  const std::vector<std::string> columns{"step", "load", "W2"};
  mesogran::io::Row r(columns);
  r["W2"] = 3.5;
  r["step"] = 1;
  r["load"] = 0.25;
  EXPECT_EQ(r.values(), (std::vector<double>{1, 0.25, 3.5}));
}

TEST(NamedRow, AnUnknownOrUnsetColumnIsRefused) {
  const std::vector<std::string> columns{"step", "load"};
  mesogran::io::Row r(columns);
  EXPECT_THROW(r["lod"], std::logic_error);
  r["step"] = 1;
  EXPECT_THROW(r.values(), std::logic_error);
}

TEST(NamedRow, ATimeSeriesWritesItsOwnRowsOnly) {
  const auto path = std::filesystem::temp_directory_path() / "mesogran_named_row.csv";
  const std::vector<std::string> columns{"step", "load"}, other{"step", "angle"};
  {
    mesogran::io::TimeSeries ts(path.string(), columns);
    mesogran::io::Row r(columns);
    r["load"] = 2;
    r["step"] = 7;
    ts.row(r);
    mesogran::io::Row wrong(other);
    wrong["step"] = 1;
    wrong["angle"] = 2;
    EXPECT_THROW(ts.row(wrong), std::logic_error);
  }
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  std::getline(in, line);
  EXPECT_EQ(header, "step,load");
  EXPECT_EQ(line, "7,2");
  std::filesystem::remove(path);
}

} // namespace
