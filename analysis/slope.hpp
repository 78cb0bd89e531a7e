// Macro measures of a granular layer under gravity with a free surface (thesis §5.2):
// packing height, inertial number (2.5, 5.1, 5.2) and the phi_80 porosity (5.4).
#pragma once

#include <vector>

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

// One layer of a depth profile (thesis Fig. 5.4): grains whose centre lies in [y0, y1).
struct DepthBin {
  double y0 = 0, y1 = 0; // m, the layer's bounds
  double depth = 0;      // m, mid-layer depth below the free surface
  int grains = 0;        // free grains (not fixed to the bottom) with their centre in the layer
  double speed = 0;      // m/s, their mean |v|
  double vx = 0;         // m/s, their mean velocity along the box (down the slope when > 0)
  double porosity = 0;   // (5.4) over the layer
  double pressure = 0;   // Pa, rho g times the solid fraction integrated from the surface down
  double shear_rate = 0; // 1/s, |d speed / d y| by differences between neighbouring layers
  double inertial = 0;   // (2.5): shear_rate d / sqrt(pressure / rho)
};
// Depth profile (Fig. 5.4) of n equal layers from s.fixed_top to the free surface across
// [x0, x1]: the local forms of (5.1), (5.2) and (2.5), with the speed of (5.2).
std::vector<DepthBin> depth_profile(const dem::Simulation& sim, const FreeSurface& s, double x0,
                                    double x1, int n, double rho, double g, double d);

// Area of the part of a disc of radius r centred at height yc that lies below height y.
double disc_area_below(double r, double yc, double y);

// The inertial transition angle (§5.2.1: the end of the quasi-static regime, I > threshold):
// the first row angle theta where I is above the threshold and the rows in [theta, theta +
// window] have a median above it, so that a slip that settles again is not taken for it; NaN
// if none (or if the rows end before a full window). Rows in increasing angle.
double transition_angle(const std::vector<double>& angle, const std::vector<double>& inertial,
                        double threshold, double window);

// The largest median of the inertial number over 1-degree bands of angle in [0, up_to): the
// quasi-static level the transition stands out from (NaN without rows there).
double quasi_static_inertial(const std::vector<double>& angle, const std::vector<double>& inertial,
                             double up_to);

} // namespace mesogran::analysis
