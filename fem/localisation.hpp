// Shear banding in a plane-strain biaxial test (issue 19 item 3): a softening Drucker-Prager
// solid (the plane-strain Mohr-Coulomb match, cohesion falling linearly with the plastic shear
// strain) under a confining pressure, compressed by a smooth top platen. A weakened square at
// the bottom-left corner (its cohesion reduced by an initial plastic strain, sized in metres,
// the same on every mesh) seeds one band. The classical solid's band is as narrow as the mesh
// lets it be, so its softening branch falls ever more steeply as the cells shrink; the local
// second-gradient solid's band keeps a width set by its modulus D. A run reports the
// load-displacement curve and the band's width in metres, so that one table separates
// localisation from discretisation.
#pragma once

#include <string>
#include <vector>

#include "fem/band_profile.hpp"
#include "fem/constitutive.hpp"
#include "fem/path_checkpoint.hpp"
#include "fem/point_law.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem {

struct BiaxialLocalisation {
  double width = 1, height = 2; // m
  DruckerPragerParameters material{40e6, 0.3, 50e3, 30.0, 10.0, 0.5e6, 5e3};
  double confining = 100e3;   // Pa, on the sides and as the initial isotropic stress
  double axial_strain = 0.04; // top displacement at the end over the height
  unsigned steps = 80;        // equal displacement increments (cut in two on a failure)
  double weak_size = 0.1;     // m, side of the weakened square at the bottom-left corner
  double weak_cohesion = 0.9; // its cohesion over c (by an initial plastic strain)
  double modulus = 0;         // D of the second-gradient law, N; 0: the classical solid
  unsigned max_cuts = 6;      // halvings of a failing increment before the run stops
  // Path following (issue 19 item 4; dissipation control in the classical solid only, arc
  // length in both): once the stress-strain slope of a
  // displacement step falls below switch_slope of the first step's (near the peak), each step
  // dissipates a prescribed plastic work and the platen's motion is an unknown, so the run
  // follows a snap-back. A run ends at axial_strain, or stops after max_steps steps.
  bool dissipation_control = false;
  // The same switch, then arc-length control instead (fem/solid.hpp, ArcLengthControl): each
  // step as long, in root-mean-square nodal displacement, as the last displacement step.
  bool arc_length = false;
  double switch_slope = 0.2;
  unsigned max_steps = 400;
  // W2 is also read over windows of this much platen travel over the height (0: one
  // displacement step, axial_strain / steps), so that the short steps of path following are
  // read at the resolution of the displacement steps (fem/localisation_work.hpp).
  double w2_window = 0;
  NewtonSettings newton; // of both solids (with REVs: a looser tolerance, their noise)
};

struct LocalisationRun {
  unsigned cells_x = 0, cells_y = 0;
  unsigned long dofs = 0;
  std::vector<double> strain, stress; // axial strain (top displacement / height) and axial
                                      // stress (top force / width, compression positive, Pa)
  double peak_stress = 0, peak_strain = 0;
  double stress_at_twice_peak = -1; // Pa at twice the peak strain (-1: not reached)
  double end_strain = 0;            // strain reached (axial_strain unless the run stopped)
  std::string stopped;              // why it stopped early ("" if it did not)
  // The band: its width (m) normal to it, over which the plastic shear strain grown since the
  // peak exceeds half its largest value (the median over the rows of cells it crosses), that
  // width in cells, its angle to the horizontal (degrees) and the rows measured.
  double band_width = 0, band_cells = 0, band_angle_deg = 0;
  unsigned band_rows = 0;
  // The same field read across the band (fem/band_profile.hpp), not thrown by a hot spot where
  // the band meets a platen corner (an REV band's): its line, width (-1: none) and peak.
  ProfileBand profile;
  // Every point at the end (all ranks): x, y (m), plastic shear strain, its growth since the
  // peak, four numbers a point.
  std::vector<double> field;
  // Step by step, as strain's entries after the first (fem/solid.hpp).
  StepAcceptance acceptance;
  unsigned iterations = 0, failed_steps = 0; // Newton iterations of all solves; cut steps
  double seconds = 0;                        // wall time of the whole path, resumed parts summed
  bool interrupted = false;                  // checkpoints.stop ended it: its checkpoint is written
  long resumed_at = -1;     // converged steps of the checkpoint it resumed from (-1: not resumed)
  unsigned checkpoints = 0; // written by this call
  // Along the path, beside strain and stress (the first entry is the initial state): the plastic
  // work of each step (J/m), and the second-order work W2 = dsigma : deps of its points (2.4),
  // normalised by |dsigma| |deps|: the area fraction where it is <= 0 and its minimum.
  std::vector<double> dissipation, w2_negative_fraction, w2_min_normalised;
  long first_controlled_step = -1; // index of the first dissipation-controlled step (-1: none)
  // The largest fall of the axial strain below its running maximum after the peak (> 0: the
  // path snapped back, the platen moving back while the band slid on).
  double snap_back = 0;
  // The first step with a point of W2 < 0: its strain and stress, where that point is, and
  // its distance from the band's centre line at the end (m; -1 when no band was measured).
  long first_w2_step = -1;
  double first_w2_strain = 0, first_w2_stress = 0, first_w2_band_distance = -1;
  double first_w2_x = 0, first_w2_y = 0;
  double first_w2_profile_distance = -1; // from the profile's line (-1: no band across)
  // The area share of the sample as close to that line: a random place's chance (-1: no band).
  double first_w2_share_as_close = -1;
  // The point law's own W2 of each step (PointLaw::internal_w2: an REV's Weber meso W2,
  // (3.20)), normalised by the point's |dsigma| |deps|: the area fraction where it is <= 0
  // and its minimum (empty: the law has none), and the first step with a point below 0
  // (-1: none), that point and its distance from the profile's line (-1: no band across).
  // Per step only: over the short arc-length steps it carries the grains' fluctuation.
  std::vector<double> meso_w2_negative_fraction, meso_w2_min_normalised;
  long first_meso_w2_step = -1;
  double first_meso_w2_x = 0, first_meso_w2_y = 0, first_meso_w2_distance = -1;
  double first_meso_w2_share_as_close = -1;
  // The law's internal motion per step (PointLaw::internal_kinetics: an REV's kinetic energy
  // and grain bursts; empty: the law has none; the first entry is the initial state), read at
  // the end of the path from every point's history: the area fraction of points with a burst
  // and the area-mean kinetic energy (J); against the band (empty: no band) the share of the burst
  // area inside half its width of the line (-1: no burst; random places give band_area_share) and
  // the mean kinetic energy inside over outside.
  std::vector<double> burst_area_fraction, kinetic_mean, burst_in_band, kinetic_band_ratio;
  // Every point's (all ranks) x, y (m) and weight (m^2), then its kinetic energy (J) and burst
  // share at each step from the first: 3 + 2 x steps numbers a point (empty: no such law).
  std::vector<double> kinetics_points;
  // W2 over windows of the platen's travel (BiaxialLocalisation::w2_window): each window's
  // last step (an index of strain), its area fraction with W2 <= 0 and its least normalised W2.
  std::vector<long> window_step;
  std::vector<double> window_negative_fraction, window_min_normalised;
  // The first window with a point of W2 < 0 (an index of window_step; -1: none), that point,
  // its distance from the profile's line and the area share as close to it (-1: no band); the
  // sample's area share within half the band's width of its line (band_area_share: what
  // random places would give; -1: no band).
  long first_window_w2 = -1;
  double first_window_w2_x = 0, first_window_w2_y = 0;
  double first_window_w2_distance = -1, first_window_w2_share_as_close = -1;
  double band_area_share = -1;
  // Every window's points with W2 <= 0 (x, y, weight; window after window, so many a window)
  // and the share of each window's W2 <= 0 area within half the band's width of its line
  // (-1: no such point; empty: no band), against band_area_share.
  std::vector<double> window_negative;
  std::vector<unsigned> window_negative_points;
  std::vector<double> window_negative_in_band;
  // The band's centre line, x = band_x + band_slope (y - band_y) (m).
  double band_x = 0, band_y = 0, band_slope = 0;
};

// Throws InputError, saying why, for a setup that cannot run on nx cells across: a height not
// a whole number of cells, a weak zone without softening, bad material parameters.
void check_biaxial_localisation(const BiaxialLocalisation& setup, unsigned nx);

// Runs the test on nx x (nx * height / width) cells (Q2 displacement, 3 x 3 Gauss points in
// both solids); collective over MPI_COMM_WORLD. Throws InputError as check_biaxial_localisation.
// point_law (optional; it must outlive the call and be fresh: it is attached to the run's
// points): the first-gradient law instead of setup.material's, e.g. an REV per Gauss point.
// Its points start from its own states, the band is read on the shear strain eps_1 - eps_2
// grown since the peak (the field's "plastic" columns), W2 on the strain increments, and the
// plastic work is 0 (not known); no weak zone, no dissipation control. With checkpoints.dir,
// checkpoints as RunCheckpoints (fem/path_checkpoint.hpp) says, the point law's own states
// (an REV's) in them; a resume throws InputError (key --resume) when dir has no checkpoint or
// one of another setup, law or number of ranks.
LocalisationRun run_biaxial_localisation(const BiaxialLocalisation& setup, unsigned nx,
                                         PointLaw* point_law = nullptr,
                                         const RunCheckpoints& checkpoints = {});

// Axial stress of Mohr-Coulomb's plane-strain collapse at cohesion c, Pa (compression
// positive): the residual plateau of a fully softened band when c = c_r.
double mohr_coulomb_axial_stress(const BiaxialLocalisation& setup, double cohesion);

} // namespace mesogran::fem
