// Meshes of the continuum scenes: a slope on an optional foundation, and a rectangle (the
// column and patch tests). Boundary ids are the same for both, so boundary conditions can be
// given by name in a scene file.
#pragma once

#include <deal.II/distributed/tria.h>
#include <deal.II/grid/tria.h>

namespace mesogran::fem {

// Boundary ids of every generated mesh.
enum BoundaryId : unsigned { kLeft = 0, kRight = 1, kBottom = 2, kSurface = 3 };

struct SlopeGeometry {
  double height = 10;          // H, m: crest above toe
  double angle_deg = 26.57;    // slope face angle to the horizontal, degrees
  double crest_width = 10;     // m, flat top behind the crest
  double toe_width = 10;       // m, flat ground in front of the toe (with a foundation only)
  double foundation_depth = 0; // m below the toe; 0: the slope stands on a rigid base
  unsigned cells_per_height = 4;
};

// Slope with its crest on the left (x = 0 at the back), toe at height 0, base at
// -foundation_depth. Left and right: kLeft, kRight; base: kBottom; crest, face and toe
// ground: kSurface. Throws InputError for an inconsistent geometry.
void make_slope(dealii::Triangulation<2>& tria, const SlopeGeometry& g);
// Abscissa of make_slope's toe (the foot of the face, at height 0), m.
double slope_toe_x(const SlopeGeometry& g);
// Height of make_slope's free surface above abscissa x (crest, face, toe ground), m.
double slope_surface(const SlopeGeometry& g, double x);

// Rectangle [0, width] x [0, height] with nx by ny cells; distortion > 0 moves the interior
// vertices at random by up to that fraction of a cell (patch tests).
void make_rectangle(dealii::Triangulation<2>& tria, double width, double height, unsigned nx,
                    unsigned ny, double distortion = 0);

// Periodic layer (an infinite slope when gravity is turned): [0, width] x [0, depth], nx by
// ny cells, its left and right sides made periodic on the distributed triangulation.
// Boundary ids: kLeft/kRight (periodic pair), kBottom, kSurface.
void make_layer(dealii::parallel::distributed::Triangulation<2>& tria, double width, double depth,
                unsigned nx, unsigned ny);

} // namespace mesogran::fem
