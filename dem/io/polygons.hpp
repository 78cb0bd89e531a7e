// Series of polygon meshes with per-polygon fields (grain loops for ParaView): one HDF5 file
// per call in DIR/NAME/NAME_NNNNNN.h5, indexed by DIR/NAME.xdmf (a temporal collection of
// Mixed-topology grids). Knows polygons, not loops: dem/io stays below the analysis.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mesogran::io {

// Polygon p has vertices first[p] .. first[p + 1] of x, y (m; first.back() of each, which need
// not live in std::vector); fields hold one value each.
struct PolygonMesh {
  const std::vector<std::uint32_t>& first;
  const double* x;
  const double* y;
};
using NamedField = std::pair<std::string, std::vector<double>>;

class PolygonSeries {
public:
  // resume: index the first `keep` files a previous run left in DIR/NAME (a resumed run
  // appends to them; later ones are written again).
  PolygonSeries(std::string dir, std::string name, bool resume,
                std::size_t keep = static_cast<std::size_t>(-1));
  // Writes one file (atomically) and rewrites the index; returns the file's path.
  std::string write(double time, double loading, const PolygonMesh& mesh,
                    const std::vector<NamedField>& fields);
  std::size_t count() const { return entries_.size(); }

private:
  struct Entry {
    std::string file;
    double time;
    std::size_t polygons, vertices, connectivity;
    std::vector<std::string> fields;
  };
  void write_index() const;
  std::string dir_, name_;
  std::vector<Entry> entries_;
};

} // namespace mesogran::io
