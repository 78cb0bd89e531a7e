// Run outputs: HDF5 snapshots with an XDMF index for ParaView, timeseries CSV, atomic files.
#pragma once

#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "dem/simulation.hpp"

namespace mesogran::io {

// Writes text to path through path.tmp, fsync and a rename, so a reader never sees half a file
// and a failed write (IoError) leaves the previous file intact.
void write_atomically(const std::string& path, const std::string& text);
// Creates (truncates) path with text, checking every write; throws IoError.
void write_all(const std::string& path, const std::string& text);
// Rewrites the CSV file path with its header and the rows (numbered from 0) that keep accepts:
// a resumed run cuts its tables back to its checkpoint.
void keep_csv_rows(const std::string& path,
                   const std::function<bool(long row, const std::string& line)>& keep);

// An XDMF DataItem of rows x cols values (cols = 1: a vector) of type ("Int", "Float"), stored
// as dataset path of the HDF5 file (relative to the XDMF index).
std::string xdmf_data_item(const std::string& file, const std::string& path, std::size_t rows,
                           std::size_t cols, const char* type);

// Contacts of the current state, recomputed from positions and stored tangential state.
struct ContactTable {
  std::vector<std::int64_t> i, j; // grain indices in the snapshot's order
  std::vector<double> fn, ft;     // N
  std::vector<double> xc, yc;     // contact point, m
  std::vector<double> bx, by;     // branch vector x_j - x_i (periodic image), m
};
ContactTable contact_table(const dem::Simulation& sim);

// One snapshot per call in DIR/snapshots/snap_NNNNNN.h5, indexed by DIR/snapshots.xdmf
// (a temporal collection of grains as points, contacts and walls as lines).
class SnapshotSeries {
public:
  explicit SnapshotSeries(std::string dir);
  // Writes the current state; returns the snapshot file path.
  std::string write(const dem::Simulation& sim);
  std::size_t count() const { return entries_.size(); }
  // Re-indexes the first count snapshots already in DIR (a resumed run); later files are dropped.
  void resume(std::size_t count);

private:
  struct Entry {
    std::string file;
    double time;
    std::size_t grains, contacts, walls;
  };
  void write_index() const;
  std::string dir_;
  std::vector<Entry> entries_;
};

// Timeseries CSV with one header line (synced at creation); each row is one checked write, so
// a killed run keeps its rows and a full disk throws IoError instead of losing them silently.
// One row of a table, filled by column name, so that a writer and its header cannot drift
// apart: an unknown name, or a column left unset when the row is written, is a logic_error.
class Row {
public:
  explicit Row(const std::vector<std::string>& columns);
  double& operator[](const std::string& column);
  const std::vector<std::string>& columns() const { return *columns_; }
  // The values in column order; throws std::logic_error naming a column never set.
  const std::vector<double>& values() const;

private:
  const std::vector<std::string>* columns_;
  std::vector<double> values_;
  std::vector<bool> set_;
};

// A table of numbers written by a run (one header line), read back by column name, so that a
// reader cannot pick a column by a position its writer has since moved. A row with another
// number of fields than the header (a line torn by a kill) is left out.
class CsvTable {
public:
  // Reads path; throws IoError if it cannot be opened or has no header.
  explicit CsvTable(const std::string& path);
  std::size_t size() const { return rows_.size(); }
  bool empty() const { return rows_.empty(); }
  const std::vector<std::string>& columns() const { return columns_; }
  // The position of column; throws std::logic_error naming it and the file.
  std::size_t index(const std::string& column) const;
  // Row k's value in column.
  double at(std::size_t k, const std::string& column) const { return rows_.at(k)[index(column)]; }
  // The column's values in row order.
  std::vector<double> column(const std::string& name) const;
  // The rows whose column equals value.
  CsvTable where(const std::string& column, double value) const;

private:
  CsvTable() = default;
  std::string path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

// The header line of columns (no newline).
std::string csv_header(const std::vector<std::string>& columns);

class TimeSeries {
public:
  TimeSeries(const std::string& path, const std::vector<std::string>& columns, bool append = false);
  ~TimeSeries();
  TimeSeries(const TimeSeries&) = delete;
  TimeSeries& operator=(const TimeSeries&) = delete;
  // Appends one row; values must match the columns; throws IoError.
  void row(const std::vector<double>& values);
  // Appends a named row (built on this series' columns()); throws as the other and for an
  // unset column.
  void row(const Row& r);
  const std::vector<std::string>& columns() const { return columns_; }

private:
  void put(const std::string& text);
  std::string path_;
  int fd_ = -1;
  std::vector<std::string> columns_;
};

// An append-only file of binary records (each: its length, then its bytes), one checked
// write() per record, so a killed process leaves whole records only (a torn last one is
// ignored by read and cut by keep).
class RecordLog {
public:
  // Creates (truncates) path, or appends to it.
  RecordLog(const std::string& path, bool append);
  ~RecordLog();
  RecordLog(const RecordLog&) = delete;
  RecordLog& operator=(const RecordLog&) = delete;
  // Appends one record; throws IoError (the file is cut back to its last whole record).
  void append(const std::string& bytes);
  long records() const { return records_; }
  // Calls each(bytes) for every whole record of path, in order; returns their number.
  static long read(const std::string& path, const std::function<void(std::string&&)>& each);
  // Cuts path to its first n whole records (a resume); throws IoError.
  static void keep(const std::string& path, long n);

private:
  std::string path_;
  int fd_ = -1;
  long records_ = 0;
};

} // namespace mesogran::io
