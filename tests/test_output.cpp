// Named rows: a table's writer fills its row by column name, and a row that misses a column or
// names one the table does not have is refused instead of shifting every later value; a
// reader takes its columns by name too.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "base/error.hpp"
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

TEST(CsvTable, ColumnsAreReadByNameAndATornRowIsLeftOut) {
  const auto path = std::filesystem::temp_directory_path() / "mesogran_csv_table.csv";
  {
    std::ofstream out(path);
    out << "step,phase,angle\n1,0,0.5\n2,3,1e-316\n3,3,2.5\n4,3\n";
  }
  const mesogran::io::CsvTable t(path.string());
  EXPECT_EQ(t.size(), 3u); // the last line has two fields of three
  EXPECT_EQ(t.column("step"), (std::vector<double>{1, 2, 3}));
  const mesogran::io::CsvTable tilt = t.where("phase", 3);
  ASSERT_EQ(tilt.size(), 2u);
  EXPECT_GT(tilt.at(0, "angle"), 0.0); // a subnormal value is read, not refused
  EXPECT_EQ(tilt.at(1, "angle"), 2.5);
  EXPECT_THROW(t.column("angel"), std::logic_error);
  std::filesystem::remove(path);
  EXPECT_THROW(mesogran::io::CsvTable(path.string()), mesogran::IoError);
}

} // namespace
