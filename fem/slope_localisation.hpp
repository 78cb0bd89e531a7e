// A softening slope past its peak (issue 19 items 3 and 4): a Drucker-Prager slope (the
// plane-strain Mohr-Coulomb match, cohesion falling linearly with the plastic shear strain) on
// a rigid base, between smooth sides, loaded by raising gravity; after a first load step the
// gravity factor is the unknown of an arc-length path (fem/solid.hpp, LoadArcLengthControl),
// so that the run follows the slope through its peak and down its softening branch. The same
// run in the classical solid (its band as narrow as the mesh lets it be) and in the local
// second-gradient solid (a band set by its modulus D), on several meshes: the peak and the
// post-peak gravity factor, and the band's width in metres, separate localisation from
// discretisation on the slope as fem/localisation.hpp does on the biaxial test.
#pragma once

#include <string>
#include <vector>

#include "fem/constitutive.hpp"
#include "fem/geometry.hpp"
#include "fem/path_checkpoint.hpp"
#include "fem/solid.hpp"

namespace mesogran::fem {

struct SlopeLocalisation {
  // 1 m, 45 degrees, a crest as wide as the slope is high, on a rigid base (cells_per_height
  // is each run's).
  SlopeGeometry geometry{1.0, 45.0, 1.0, 0.0, 0.0, 8};
  // The continuum reference's material of docs/multiscale.md (its REVs' peak angle and
  // c = p0 tan phi), softening to a third of its cohesion.
  DruckerPragerParameters material{5e7, 0.3, 58.4e3, 30.3, 30.3, 2e6, 20e3};
  double density = 2650;    // kg/m^3
  double gravity = 9.81;    // m/s^2 at factor 1
  double start = 20;        // gravity factor of the first, load-controlled step
  double length = 2e-3;     // m: arc length of a step (root-mean-square nodal displacement)
  double past_peak = 2;     // the run ends, past the peak, once the crest moved this many
                            // times its displacement at the peak
  unsigned max_steps = 300; // converged steps at most
  unsigned max_cuts = 6;    // halvings of a failing step before the run stops
  double modulus = 0;       // D of the second-gradient law, N; 0: the classical solid
  // > 0: the first state's out-of-balance force at gravity factor start (REVs prepared at an
  // estimated stress) is held and taken off in this many steps at that factor, then gravity
  // rises by first_step under load control before the arc-length path. 0: one load-controlled
  // step from rest to start.
  unsigned ramp_steps = 0;
  double first_step = 5;
  // Pa: a pressure on the free surface (crest, face, toe ground). REVs prepared at p0 carry it
  // as the multiscale slope does (Loading/Confining pressure), the confinement that gives a
  // cohesionless REV its strength at the face (the continuum reference's c = p0 tan phi).
  double surcharge = 0;
  NewtonSettings newton;
};

// A slope's band, read on cell means beyond a quarter of the height from the toe (a corner
// singularity): the cells whose mean plastic shear strain grew since the peak by more than
// half the largest such growth; their area (m^2), the band's length (the largest distance
// between two of their centres, m) and width = area / length (m), that width in cells, and
// the mean over those cells of the points' scatter about the cell mean over that mean (an
// oscillation between points of one cell the second-gradient term does not see).
struct SlopeBand {
  double area = 0, length = 0, width = 0, cells = 0, point_scatter = 0;
};

// The load's fall from the peak at which the band is also read (SlopeLocalisationRun).
constexpr double kBandFall = 0.1;

struct SlopeLocalisationRun {
  unsigned cells_per_height = 0;
  unsigned long cells = 0, dofs = 0;
  // Along the path (the first entry is the first step): gravity factor and the crest edge's
  // displacement magnitude (m).
  std::vector<double> load, crest;
  // The first limit point: the largest load before it fell by 0.1 % (0: the load never fell).
  double peak_load = 0, crest_at_peak = 0;
  double load_at_twice_peak = -1; // gravity factor where the crest moved twice its peak
                                  // displacement (-1: not reached)
  double end_crest = 0;           // crest displacement reached
  // Global vertical equilibrium at the end, a check of the solution (and that a held
  // imbalance is gone): the virtual displacement (0, y) gives int (sigma_yy - lambda_yy) =
  // -rho g lambda int y - p int y_s dx on a rigid base between smooth sides (p the surcharge,
  // y_s the surface's height; y from the base); this is the relative misfit.
  double vertical_equilibrium = -1;
  std::string stopped; // why the run stopped before past_peak ("" if it did not)
  // The band at the end, and where the load first fell kBandFall below the peak (a state
  // two meshes share; the end is not one: a path may snap back to zero load). fall_step: that
  // step's index (-1: the load never fell so far).
  SlopeBand band, band_at_fall;
  long fall_step = -1;
  // Every point at the end (all ranks): x, y (m), plastic shear strain, its growth since the
  // peak, four numbers a point; field_at_fall: the same at fall_step.
  std::vector<double> field, field_at_fall;
  // Step by step (as load): the area fraction where W2 = dsigma : deps <= 0 (2.4) and the
  // least W2 / (|dsigma| |deps|); the law's own W2 likewise (an REV's meso Weber W2, empty for
  // a law without one) and the area-mean of its points' internal kinetic energy (J, an REV's
  // fluctuating motion; empty without). The first step of the arc-length path with W2 <= 0
  // somewhere (macro, meso; -1: none): ramp and load-controlled steps are not monotonic loading.
  std::vector<double> w2_negative_fraction, w2_min_normalised;
  std::vector<double> meso_w2_negative_fraction, meso_w2_min_normalised, kinetic_mean;
  long first_w2_step = -1, first_meso_w2_step = -1;
  double first_w2_x = 0, first_w2_y = 0, first_meso_w2_x = 0, first_meso_w2_y = 0; // m
  long first_arc_step = -1;                  // index of the first arc-length step
  StepAcceptance acceptance;                 // step by step, as load (fem/solid.hpp)
  unsigned iterations = 0, failed_steps = 0; // Newton iterations of all solves; cut steps
  double seconds = 0;                        // wall time of the whole path, resumed parts summed
  bool interrupted = false;                  // stop() ended it: its checkpoint is in dir
  long resumed_at = -1;     // converged steps of the checkpoint it resumed from (-1: not resumed)
  unsigned checkpoints = 0; // written by this call
};

// Throws InputError, saying why, for a setup that cannot run: bad material parameters or no
// softening (unless point_law: the material is then not used), a first factor, first step or
// arc length that is not positive, past_peak below 1.
void check_slope_localisation(const SlopeLocalisation& setup, bool point_law = false);

// Runs the slope on setup.geometry with cells_per_height cells over its height (Q2
// displacement, 3 x 3 Gauss points in both solids); collective over MPI_COMM_WORLD. With
// checkpoints.dir, checkpoints as RunCheckpoints says; a resume throws InputError (key
// --resume) when dir has no checkpoint or one of another setup or number of ranks.
// point_law: every point's law in place of setup.material (an REV per point, its groups set;
// fresh, outliving the call): the band is then read on the shear strain.
SlopeLocalisationRun run_slope_localisation(const SlopeLocalisation& setup,
                                            unsigned cells_per_height,
                                            const RunCheckpoints& checkpoints = {},
                                            PointLaw* point_law = nullptr);

} // namespace mesogran::fem
