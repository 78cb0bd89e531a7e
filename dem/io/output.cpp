#include "dem/io/output.hpp"

#include <algorithm>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "base/error.hpp"
#include "dem/contacts.hpp"
#include "base/durable.hpp"
#include "dem/io/hdf5_file.hpp"

namespace mesogran::io {

namespace fs = std::filesystem;

namespace {
// Writes text to fd; returns the bytes written, with err = 0 when all were (else errno).
std::size_t write_fd(int fd, const std::string& text, int& err) {
  std::size_t done = 0;
  err = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : ENOSPC;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  return done;
}
} // namespace

void write_all(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError("cannot create: " + os_error(errno), path);
  int err = 0;
  const std::size_t done = write_fd(fd, text, err);
  if (err) {
    ::close(fd);
    throw IoError("write failed after " + std::to_string(done) + " of " +
                      std::to_string(text.size()) + " bytes: " + os_error(err),
                  path);
  }
  if (::close(fd) != 0) throw IoError("close failed: " + os_error(errno), path);
}

void keep_csv_rows(const std::string& path,
                   const std::function<bool(long row, const std::string& line)>& keep) {
  std::ifstream in(path);
  std::string line, out;
  for (long row = -1; std::getline(in, line); ++row)
    if (row < 0 || keep(row, line)) out += line + "\n";
  in.close();
  write_atomically(path, out);
}

void write_atomically(const std::string& path, const std::string& text) {
  auto verify = [&](const std::string& tmp) { // what is on disk is what was meant
    std::error_code ec;
    const auto size = fs::file_size(tmp, ec);
    if (ec || size != text.size())
      throw IoError("the new file reads back " + std::to_string(ec ? 0 : size) + " of " +
                        std::to_string(text.size()) + " bytes",
                    path);
  };
  replace_file(
      path, [&](const std::string& tmp) { write_all(tmp, text); }, verify);
}

ContactTable contact_table(const dem::Simulation& sim) {
  const dem::ContactList c = dem::active_contacts(sim);
  const auto& g = sim.grains;
  ContactTable t;
  for (std::size_t k = 0; k < c.size(); ++k) {
    if (c.j[k] < 0) continue; // grain-grain contacts only; walls have their own group
    const std::size_t i = c.i[k];
    const double l = c.ai[k] + c.aj[k]; // branch length |x_j - x_i|
    t.i.push_back(static_cast<std::int64_t>(i));
    t.j.push_back(c.j[k]);
    t.fn.push_back(c.fn[k]);
    t.ft.push_back(c.ft[k]);
    t.xc.push_back(g.x[i] + c.ai[k] * c.nx[k]);
    t.yc.push_back(g.y[i] + c.ai[k] * c.ny[k]);
    t.bx.push_back(l * c.nx[k]);
    t.by.push_back(l * c.ny[k]);
  }
  return t;
}

SnapshotSeries::SnapshotSeries(std::string dir) : dir_(std::move(dir)) {
  fs::create_directories(fs::path(dir_) / "snapshots");
}

std::string SnapshotSeries::write(const dem::Simulation& sim) {
  std::ostringstream name;
  name << "snapshots/snap_" << std::setw(6) << std::setfill('0') << entries_.size() << ".h5";
  const std::string rel = name.str(), path = (fs::path(dir_) / rel).string();
  const auto& g = sim.grains;
  const ContactTable c = contact_table(sim);
  replace_file(path, [&](const std::string& tmp) {
    H5File f(tmp, H5File::Mode::kCreate);
    f.write_scalar("/time", sim.time);
    f.write_scalar("/step", static_cast<double>(sim.step));
    f.group("/grains");
    std::vector<double> xyz(3 * g.size());
    for (std::size_t i = 0; i < g.size(); ++i) {
      xyz[3 * i] = g.x[i];
      xyz[3 * i + 1] = g.y[i];
      xyz[3 * i + 2] = 0.0;
    }
    f.write("/grains/position", xyz, 3);
    // Explicit connectivity: ParaView's XDMF reader builds cells only from it.
    std::vector<std::int64_t> ids(g.size());
    for (std::size_t i = 0; i < ids.size(); ++i)
      ids[i] = static_cast<std::int64_t>(i);
    f.write("/grains/connectivity", ids);
    f.write("/grains/radius", g.r);
    f.write("/grains/vx", g.vx);
    f.write("/grains/vy", g.vy);
    f.write("/grains/spin", g.w);
    f.write("/grains/theta", g.theta);
    f.write("/grains/id", g.id);
    std::vector<double> ek(g.size());
    for (std::size_t i = 0; i < g.size(); ++i)
      ek[i] =
          0.5 * g.m[i] * (g.vx[i] * g.vx[i] + g.vy[i] * g.vy[i]) + 0.5 * g.J[i] * g.w[i] * g.w[i];
    f.write("/grains/kinetic_energy", ek);
    f.group("/contacts");
    f.write("/contacts/i", c.i);
    f.write("/contacts/j", c.j);
    f.write("/contacts/normal_force", c.fn);
    f.write("/contacts/tangential_force", c.ft);
    std::vector<double> seg(6 * c.i.size()), cp(3 * c.i.size());
    for (std::size_t k = 0; k < c.i.size(); ++k) {
      const auto i = static_cast<std::size_t>(c.i[k]);
      seg[6 * k] = g.x[i];
      seg[6 * k + 1] = g.y[i];
      seg[6 * k + 3] = g.x[i] + c.bx[k];
      seg[6 * k + 4] = g.y[i] + c.by[k];
      cp[3 * k] = c.xc[k];
      cp[3 * k + 1] = c.yc[k];
    }
    f.write("/contacts/segment", seg, 3);
    std::vector<std::int64_t> ends(2 * c.i.size());
    for (std::size_t k = 0; k < ends.size(); ++k)
      ends[k] = static_cast<std::int64_t>(k);
    f.write("/contacts/connectivity", ends, 2);
    f.write("/contacts/point", cp, 3);
    f.group("/walls");
    std::vector<double> wpos, wforce, wstress, wseg;
    for (const auto& w : sim.walls) {
      wpos.push_back(w.position);
      wforce.push_back(w.force_normal);
      wstress.push_back(w.stress);
      double a0 = 0, a1 = sim.extent(1 - w.axis);
      for (const auto& o : sim.walls)
        if (o.axis != w.axis && o.side > 0) a0 = o.position, a1 = a0 + sim.extent(1 - w.axis);
      const double p0[3] = {w.axis == 0 ? w.position : a0, w.axis == 0 ? a0 : w.position, 0};
      const double p1[3] = {w.axis == 0 ? w.position : a1, w.axis == 0 ? a1 : w.position, 0};
      wseg.insert(wseg.end(), p0, p0 + 3);
      wseg.insert(wseg.end(), p1, p1 + 3);
    }
    f.write("/walls/position", wpos);
    f.write("/walls/normal_force", wforce);
    f.write("/walls/stress", wstress);
    f.write("/walls/segment", wseg, 3);
    std::vector<std::int64_t> wends(2 * sim.walls.size());
    for (std::size_t k = 0; k < wends.size(); ++k)
      wends[k] = static_cast<std::int64_t>(k);
    f.write("/walls/connectivity", wends, 2);
    f.group("/cell");
    f.write(
        "/cell/h",
        std::vector<double>{sim.cell.h(0, 0), sim.cell.h(0, 1), sim.cell.h(1, 0), sim.cell.h(1, 1)},
        2);
    f.write(
        "/cell/L",
        std::vector<double>{sim.cell.L(0, 0), sim.cell.L(0, 1), sim.cell.L(1, 0), sim.cell.L(1, 1)},
        2);
    f.write("/cell/origin", std::vector<double>{sim.cell.origin.x(), sim.cell.origin.y()});
    f.close();
  });
  entries_.push_back({rel, sim.time, g.size(), c.i.size(), sim.walls.size()});
  write_index();
  return path;
}

void SnapshotSeries::resume(std::size_t count) {
  entries_.clear();
  for (std::size_t k = 0; k < count; ++k) {
    std::ostringstream name;
    name << "snapshots/snap_" << std::setw(6) << std::setfill('0') << k << ".h5";
    H5File f((fs::path(dir_) / name.str()).string(), H5File::Mode::kRead);
    entries_.push_back({name.str(), f.read_scalar("/time"), f.read_doubles("/grains/radius").size(),
                        f.read_ints("/contacts/i").size(),
                        f.read_doubles("/walls/position").size()});
  }
  if (count > 0) write_index();
}

std::string xdmf_data_item(const std::string& file, const std::string& path, std::size_t rows,
                           std::size_t cols, const char* type) {
  std::ostringstream s;
  s << "<DataItem Dimensions=\"" << rows;
  if (cols > 1) s << " " << cols;
  s << "\" NumberType=\"" << type << "\" Precision=\"8\" Format=\"HDF\">" << file << ":" << path
    << "</DataItem>";
  return s.str();
}

void SnapshotSeries::write_index() const {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
    << "<Grid Name=\"run\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const Entry& e : entries_) {
    x << std::setprecision(17)
      << "<Grid Name=\"t\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "<Time Value=\"" << e.time << "\"/>\n";
    auto item = [&](const std::string& path, std::size_t rows, std::size_t cols, const char* type) {
      return xdmf_data_item(e.file, path, rows, cols, type);
    };
    auto topology = [&](const char* type, int nodes, std::size_t elements,
                        const std::string& path) {
      std::ostringstream s;
      s << "<Topology TopologyType=\"" << type << "\" NodesPerElement=\"" << nodes
        << "\" NumberOfElements=\"" << elements << "\">"
        << item(path, elements, static_cast<std::size_t>(nodes), "Int") << "</Topology>\n";
      return s.str();
    };
    x << "<Grid Name=\"grains\">" << topology("Polyvertex", 1, e.grains, "/grains/connectivity")
      << "<Geometry GeometryType=\"XYZ\">" << item("/grains/position", e.grains, 3, "Float")
      << "</Geometry>\n";
    for (const char* a : {"radius", "vx", "vy", "spin", "kinetic_energy"})
      x << "<Attribute Name=\"" << a << "\" Center=\"Node\">"
        << item(std::string("/grains/") + a, e.grains, 1, "Float") << "</Attribute>\n";
    x << "<Attribute Name=\"id\" Center=\"Node\">" << item("/grains/id", e.grains, 1, "Int")
      << "</Attribute>\n</Grid>\n";
    if (e.contacts > 0) {
      x << "<Grid Name=\"contacts\">"
        << topology("Polyline", 2, e.contacts, "/contacts/connectivity")
        << "<Geometry GeometryType=\"XYZ\">"
        << item("/contacts/segment", 2 * e.contacts, 3, "Float") << "</Geometry>\n";
      for (const char* a : {"normal_force", "tangential_force"})
        x << "<Attribute Name=\"" << a << "\" Center=\"Cell\">"
          << item(std::string("/contacts/") + a, e.contacts, 1, "Float") << "</Attribute>\n";
      x << "</Grid>\n";
    }
    if (e.walls > 0)
      x << "<Grid Name=\"walls\">" << topology("Polyline", 2, e.walls, "/walls/connectivity")
        << "<Geometry GeometryType=\"XYZ\">" << item("/walls/segment", 2 * e.walls, 3, "Float")
        << "</Geometry>\n<Attribute Name=\"stress\" Center=\"Cell\">"
        << item("/walls/stress", e.walls, 1, "Float") << "</Attribute>\n</Grid>\n";
    x << "</Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  write_atomically((fs::path(dir_) / "snapshots.xdmf").string(), x.str());
}

TimeSeries::TimeSeries(const std::string& path, const std::vector<std::string>& columns,
                       bool append)
    : path_(path), columns_(columns) {
  const bool fresh = !append || !fs::exists(path);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (fresh ? O_TRUNC : O_APPEND), 0644);
  if (fd_ < 0) throw IoError("cannot open for writing: " + os_error(errno), path);
  if (fresh) {
    std::string header;
    for (std::size_t k = 0; k < columns.size(); ++k)
      header += (k ? "," : "") + columns[k];
    put(header + "\n");
    // The header is on disk before any row: a kill in the first second still leaves it.
    if (::fsync(fd_) != 0 && errno != EINVAL)
      throw IoError("fsync failed: " + os_error(errno), path_);
  }
}

TimeSeries::~TimeSeries() {
  if (fd_ >= 0) ::close(fd_);
}

void TimeSeries::put(const std::string& text) {
  int err = 0;
  const std::size_t done = write_fd(fd_, text, err);
  if (!err) return;
  // A half row would be read as data: cut the file back to its last whole row.
  const off_t end = ::lseek(fd_, 0, SEEK_END);
  if (done > 0 && end >= static_cast<off_t>(done) &&
      ::ftruncate(fd_, end - static_cast<off_t>(done)) != 0)
    throw IoError("cannot append a row (" + os_error(err) + ") nor cut the half row", path_);
  throw IoError("cannot append a row: " + os_error(err), path_);
}

Row::Row(const std::vector<std::string>& columns)
    : columns_(&columns), values_(columns.size(), 0.0), set_(columns.size(), false) {}

double& Row::operator[](const std::string& column) {
  const auto it = std::find(columns_->begin(), columns_->end(), column);
  if (it == columns_->end()) throw std::logic_error("no column '" + column + "' in this table");
  const auto k = static_cast<std::size_t>(it - columns_->begin());
  set_[k] = true;
  return values_[k];
}

const std::vector<double>& Row::values() const {
  for (std::size_t k = 0; k < set_.size(); ++k)
    if (!set_[k]) throw std::logic_error("column '" + (*columns_)[k] + "' of a row was not set");
  return values_;
}

CsvTable::CsvTable(const std::string& path) : path_(path) {
  std::ifstream in(path);
  std::string line;
  if (!in || !std::getline(in, line)) throw IoError("cannot read the table", path);
  auto split = [](const std::string& l, auto&& each) {
    std::size_t a = 0;
    while (a <= l.size()) {
      const std::size_t b = std::min(l.find(',', a), l.size());
      each(l.substr(a, b - a));
      a = b + 1;
    }
  };
  split(line, [&](std::string f) { columns_.push_back(std::move(f)); });
  while (std::getline(in, line)) {
    std::vector<double> r;
    r.reserve(columns_.size());
    // strtod: a subnormal value (1e-316) is a value, where stod throws.
    split(line, [&](const std::string& f) { r.push_back(std::strtod(f.c_str(), nullptr)); });
    if (r.size() == columns_.size()) rows_.push_back(std::move(r));
  }
}

std::size_t CsvTable::index(const std::string& column) const {
  const auto it = std::find(columns_.begin(), columns_.end(), column);
  if (it == columns_.end()) throw std::logic_error("no column '" + column + "' in " + path_);
  return static_cast<std::size_t>(it - columns_.begin());
}

std::vector<double> CsvTable::column(const std::string& name) const {
  const std::size_t k = index(name);
  std::vector<double> v;
  v.reserve(rows_.size());
  for (const auto& r : rows_)
    v.push_back(r[k]);
  return v;
}

CsvTable CsvTable::where(const std::string& column, double value) const {
  const std::size_t k = index(column);
  CsvTable t;
  t.path_ = path_;
  t.columns_ = columns_;
  for (const auto& r : rows_)
    if (r[k] == value) t.rows_.push_back(r);
  return t;
}

std::string csv_header(const std::vector<std::string>& columns) {
  std::string h;
  for (std::size_t k = 0; k < columns.size(); ++k)
    h += (k ? "," : "") + columns[k];
  return h;
}

void TimeSeries::row(const Row& r) {
  if (r.columns() != columns_) throw std::logic_error("a row of another table");
  row(r.values());
}

void TimeSeries::row(const std::vector<double>& values) {
  if (values.size() != columns_.size())
    throw std::logic_error("timeseries row does not match its header");
  std::ostringstream os;
  os << std::setprecision(10);
  for (std::size_t k = 0; k < values.size(); ++k)
    os << (k ? "," : "") << values[k];
  os << "\n";
  // One write() per row: the kernel holds it, so a killed process keeps every row it wrote.
  put(os.str());
}

RecordLog::RecordLog(const std::string& path, bool append) : path_(path) {
  if (append && fs::exists(path)) records_ = read(path, [](std::string&&) {});
  if (append) keep(path, records_); // a torn last record goes before anything is appended
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC), 0644);
  if (fd_ < 0) throw IoError("cannot open for writing: " + os_error(errno), path);
}

RecordLog::~RecordLog() {
  if (fd_ >= 0) ::close(fd_);
}

void RecordLog::append(const std::string& bytes) {
  const std::uint64_t n = bytes.size();
  std::string rec(reinterpret_cast<const char*>(&n), sizeof n);
  rec += bytes;
  int err = 0;
  const std::size_t done = write_fd(fd_, rec, err);
  if (err) {
    const off_t end = ::lseek(fd_, 0, SEEK_END);
    if (done > 0 && end >= static_cast<off_t>(done))
      (void)::ftruncate(fd_, end - static_cast<off_t>(done));
    throw IoError("cannot append a record: " + os_error(err), path_);
  }
  ++records_;
}

long RecordLog::read(const std::string& path, const std::function<void(std::string&&)>& each) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open for reading", path);
  long count = 0;
  for (;;) {
    std::uint64_t n = 0;
    if (!in.read(reinterpret_cast<char*>(&n), sizeof n)) break;
    std::string bytes(static_cast<std::size_t>(n), '\0');
    if (!in.read(bytes.data(), static_cast<std::streamsize>(n))) break; // torn: ignored
    each(std::move(bytes));
    ++count;
  }
  return count;
}

void RecordLog::keep(const std::string& path, long n) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open for reading", path);
  const std::uint64_t size = fs::file_size(path);
  std::uint64_t end = 0;
  for (long k = 0; k < n; ++k) {
    std::uint64_t len = 0;
    if (!in.read(reinterpret_cast<char*>(&len), sizeof len)) break;
    if (end + sizeof len + len > size) break; // torn
    end += sizeof len + len;
    in.seekg(static_cast<std::streamoff>(end));
  }
  in.close();
  std::error_code ec;
  fs::resize_file(path, end, ec);
  if (ec) throw IoError("cannot cut to " + std::to_string(n) + " records: " + ec.message(), path);
}

} // namespace mesogran::io
