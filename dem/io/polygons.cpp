#include "dem/io/polygons.hpp"

#include <filesystem>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "base/durable.hpp"
#include "dem/io/hdf5_file.hpp"
#include "dem/io/output.hpp"

namespace mesogran::io {

namespace fs = std::filesystem;

namespace {
constexpr std::int64_t kXdmfPolygon = 3; // XDMF Mixed topology cell type of a polygon
}

PolygonSeries::PolygonSeries(std::string dir, std::string name, bool resume, std::size_t keep)
    : dir_(std::move(dir)), name_(std::move(name)) {
  fs::create_directories(fs::path(dir_) / name_);
  if (!resume) return;
  for (std::size_t k = 0; k < keep; ++k) {
    std::ostringstream rel;
    rel << name_ << "/" << name_ << "_" << std::setw(6) << std::setfill('0') << k << ".h5";
    if (!fs::exists(fs::path(dir_) / rel.str())) break;
    H5File f((fs::path(dir_) / rel.str()).string(), H5File::Mode::kRead);
    Entry e{rel.str(),
            f.read_scalar("/time"),
            f.read_ints("/polygons/first").size() - 1,
            f.read_doubles("/polygons/position").size() / 3,
            f.read_ints("/polygons/connectivity").size(),
            {}};
    std::istringstream names(f.read_string("/field_names"));
    for (std::string n; std::getline(names, n, ',');)
      e.fields.push_back(n);
    entries_.push_back(std::move(e));
  }
}

std::string PolygonSeries::write(double time, double loading, const PolygonMesh& m,
                                 const std::vector<NamedField>& fields) {
  const std::size_t np = m.first.size() - 1, nv = m.first.back();
  for (const auto& [name, v] : fields)
    if (v.size() != np) throw std::logic_error("polygon field " + name + " has a wrong size");
  std::ostringstream rel;
  rel << name_ << "/" << name_ << "_" << std::setw(6) << std::setfill('0') << entries_.size()
      << ".h5";
  const std::string path = (fs::path(dir_) / rel.str()).string();
  std::vector<double> xyz(3 * nv, 0.0);
  for (std::size_t v = 0; v < nv; ++v)
    xyz[3 * v] = m.x[v], xyz[3 * v + 1] = m.y[v];
  // Mixed topology: per polygon its type, its vertex count, then its vertices.
  std::vector<std::int64_t> conn, first(m.first.begin(), m.first.end());
  conn.reserve(2 * np + nv);
  for (std::size_t p = 0; p < np; ++p) {
    conn.push_back(kXdmfPolygon);
    conn.push_back(m.first[p + 1] - m.first[p]);
    for (std::uint32_t v = m.first[p]; v < m.first[p + 1]; ++v)
      conn.push_back(v);
  }
  Entry e{rel.str(), time, np, nv, conn.size(), {}};
  replace_file(path, [&](const std::string& tmp) {
    H5File f(tmp, H5File::Mode::kCreate);
    f.write_scalar("/time", time);
    f.write_scalar("/loading", loading);
    f.group("/polygons");
    f.write("/polygons/position", xyz, 3);
    f.write("/polygons/first", first);
    f.write("/polygons/connectivity", conn);
    f.group("/fields");
    std::string names;
    for (const auto& [name, v] : fields) {
      f.write("/fields/" + name, v);
      e.fields.push_back(name);
      names += (names.empty() ? "" : ",") + name;
    }
    f.write_string("/field_names", names);
    f.close();
  });
  entries_.push_back(std::move(e));
  write_index();
  return path;
}

void PolygonSeries::write_index() const {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
    << "<Grid Name=\"" << name_ << "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const Entry& e : entries_) {
    auto item = [&](const std::string& path, std::size_t rows, std::size_t cols, const char* type) {
      return xdmf_data_item(e.file, path, rows, cols, type);
    };
    x << std::setprecision(17) << "<Grid Name=\"" << name_ << "\">\n<Time Value=\"" << e.time
      << "\"/>\n<Topology TopologyType=\"Mixed\" NumberOfElements=\"" << e.polygons << "\">"
      << item("/polygons/connectivity", e.connectivity, 1, "Int") << "</Topology>\n"
      << "<Geometry GeometryType=\"XYZ\">" << item("/polygons/position", e.vertices, 3, "Float")
      << "</Geometry>\n";
    for (const std::string& f : e.fields)
      x << "<Attribute Name=\"" << f << "\" Center=\"Cell\">"
        << item("/fields/" + f, e.polygons, 1, "Float") << "</Attribute>\n";
    x << "</Grid>\n";
  }
  x << "</Grid>\n</Domain>\n</Xdmf>\n";
  write_atomically((fs::path(dir_) / (name_ + ".xdmf")).string(), x.str());
}

} // namespace mesogran::io
