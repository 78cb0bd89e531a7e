// Macro measures of a granular layer under gravity with a free surface (thesis §5.2):
// packing height, inertial number (2.5, 5.1, 5.2) and the phi_80 porosity (5.4).
#pragma once

#include "dem/simulation.hpp"

namespace mesogran::analysis {

struct FreeSurface {
  double bottom = 0;    // m, y of the bottom wall
  double fixed_top = 0; // m, highest top of the grains fixed to the bottom (bottom if none)
  double height = 0;    // m, mean height of the free surface above the bottom
  double v_surface = 0; // m/s, mean speed of the grains at the free surface
  double v_bottom = 0;  // m/s, mean speed of the free grains of the bottom layer
};

// Surface = highest grain top in each column of width 2 Dmax across x0..x1; surface grains
// reach within one mean diameter of it, bottom grains lie within one mean diameter above
// the fixed ones (or the wall). Speeds are |v|.
FreeSurface free_surface(const dem::Simulation& sim, double bottom, double x0, double x1);

struct InertialNumber {
  double pressure = 0;   // Pa, (5.1): (1 - porosity) rho g H / 2
  double shear_rate = 0; // 1/s, (5.2): (v_surface - v_bottom) / H
  double value = 0;      // (2.5): shear_rate d / sqrt(P / rho)
};
// Inertial number of the layer from its free surface, porosity, grain density rho, gravity
// magnitude g and mean diameter d.
InertialNumber slope_inertial_number(const FreeSurface& s, double porosity, double rho, double g,
                                     double d);

// (5.4): 1 - (area of the grains inside [x0, x1] x [bottom, bottom + fraction H]) / that area,
// with exact disc-strip intersections (segments cut by the two horizontal lines).
double strip_porosity(const dem::Simulation& sim, double x0, double x1, double bottom, double top);

// Area of the part of a disc of radius r centred at height yc that lies below height y.
double disc_area_below(double r, double yc, double y);

} // namespace mesogran::analysis
