#include "fem/geometry.hpp"

#include "base/error.hpp"

#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_tools.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace mesogran::fem {

namespace {

// x1 < x0: no right boundary (a slope on a rigid base ends at its toe).
void label_boundaries(dealii::Triangulation<2>& tria, double x0, double x1, double y0,
                      double scale) {
  const double tol = 1e-9 * scale;
  for (const auto& cell : tria.active_cell_iterators())
    for (const auto& face : cell->face_iterators()) {
      if (!face->at_boundary()) continue;
      const dealii::Point<2> c = face->center();
      if (std::fabs(c[0] - x0) < tol)
        face->set_boundary_id(kLeft);
      else if (x1 > x0 && std::fabs(c[0] - x1) < tol)
        face->set_boundary_id(kRight);
      else if (std::fabs(c[1] - y0) < tol)
        face->set_boundary_id(kBottom);
      else
        face->set_boundary_id(kSurface);
    }
}

std::vector<double> steps(double length, unsigned n) {
  return std::vector<double>(n, length / n);
}

} // namespace

double slope_surface(const SlopeGeometry& g, double x) {
  const double tan_a = std::tan(g.angle_deg * M_PI / 180.0);
  return std::clamp(g.height - (x - g.crest_width) * tan_a, 0.0, g.height);
}

double slope_toe_x(const SlopeGeometry& g) {
  return g.crest_width + g.height / std::tan(g.angle_deg * M_PI / 180.0);
}

void make_slope(dealii::Triangulation<2>& tria, const SlopeGeometry& g) {
  if (!(g.height > 0)) throw InputError("slope height must be positive");
  if (!(g.angle_deg > 0 && g.angle_deg < 90))
    throw InputError("slope angle must lie in (0, 90) degrees");
  if (!(g.crest_width >= 0) || !(g.toe_width >= 0) || !(g.foundation_depth >= 0))
    throw InputError("crest width, toe width and foundation depth must be >= 0");
  if (g.cells_per_height < 1) throw InputError("cells per height must be >= 1");
  if (g.foundation_depth == 0 && g.toe_width > 0)
    throw InputError(
        "a toe width needs a foundation (foundation depth > 0): without one the ground in "
        "front of the toe has no thickness");
  const double run = g.height / std::tan(g.angle_deg * M_PI / 180.0); // horizontal extent
  const double base = slope_toe_x(g);                                 // crest_width + run
  const double h = g.height / g.cells_per_height;                     // target cell size
  const auto n_of = [h](double length) {
    return std::max(1u, static_cast<unsigned>(std::lround(length / h)));
  };
  const unsigned nx = n_of(base), ny = g.cells_per_height;
  // The body above the toe: a rectangle whose right side is sheared into the slope face.
  dealii::Triangulation<2> body;
  dealii::GridGenerator::subdivided_hyper_rectangle(body, {steps(base, nx), steps(g.height, ny)},
                                                    dealii::Point<2>(0, 0),
                                                    dealii::Point<2>(base, g.height));
  dealii::GridTools::transform(
      [&](const dealii::Point<2>& p) {
        const double width = g.crest_width + (g.height - p[1]) / g.height * run;
        return dealii::Point<2>(p[0] / base * width, p[1]);
      },
      body);
  if (g.foundation_depth == 0) {
    tria.copy_triangulation(body);
    label_boundaries(tria, 0, -1, 0, base);
    return;
  }
  // The foundation: the same columns under the body, then the toe ground.
  std::vector<double> dx = steps(base, nx);
  if (g.toe_width > 0) {
    const std::vector<double> toe = steps(g.toe_width, n_of(g.toe_width));
    dx.insert(dx.end(), toe.begin(), toe.end());
  }
  dealii::Triangulation<2> foundation;
  dealii::GridGenerator::subdivided_hyper_rectangle(
      foundation, {dx, steps(g.foundation_depth, n_of(g.foundation_depth))},
      dealii::Point<2>(0, -g.foundation_depth), dealii::Point<2>(base + g.toe_width, 0));
  dealii::Triangulation<2> merged;
  dealii::GridGenerator::merge_triangulations(body, foundation, merged);
  tria.copy_triangulation(merged);
  label_boundaries(tria, 0, base + g.toe_width, -g.foundation_depth, base + g.toe_width);
}

void make_rectangle(dealii::Triangulation<2>& tria, double width, double height, unsigned nx,
                    unsigned ny, double distortion) {
  dealii::Triangulation<2> serial;
  dealii::GridGenerator::subdivided_hyper_rectangle(serial, {nx, ny}, dealii::Point<2>(0, 0),
                                                    dealii::Point<2>(width, height));
  if (distortion > 0) dealii::GridTools::distort_random(distortion, serial, true, 12345);
  tria.copy_triangulation(serial);
  label_boundaries(tria, 0, width, 0, width + height);
}

void make_layer(dealii::parallel::distributed::Triangulation<2>& tria, double width, double depth,
                unsigned nx, unsigned ny) {
  if (!(width > 0) || !(depth > 0)) throw InputError("layer size must be positive");
  if (nx < 2) throw InputError("a periodic layer needs at least 2 cells across");
  make_rectangle(tria, width, depth, nx, ny);
  std::vector<dealii::GridTools::PeriodicFacePair<
      dealii::parallel::distributed::Triangulation<2>::cell_iterator>>
      pairs;
  dealii::GridTools::collect_periodic_faces(tria, kLeft, kRight, 0, pairs);
  tria.add_periodicity(pairs);
}

} // namespace mesogran::fem
