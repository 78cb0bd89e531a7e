// The REV scene of `mesogran localisation --rev-scene`: a multiscale scene file whose REV
// library becomes the first-gradient law of the study (one REV per Gauss point), for the
// biaxial test (apps/localisation_study.cpp) and the slope (apps/slope_localisation_study.cpp).
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <string>

#include "apps/localisation_study.hpp"
#include "apps/parameters.hpp"
#include "apps/scenes/multiscale_input.hpp"
#include "apps/scenes/multiscale_library.hpp"
#include "coupling/rev_law.hpp"

namespace mesogran::app {

// The scene, what the study takes from it, and (after prepare) its library.
struct RevScene {
  std::unique_ptr<SceneParameters> prm;
  MultiscaleInput in;
  RevLibrary lib; // groups() points into it: a RevScene stays where it is made
  std::string dir;
};

// Reads o.rev_scene with o.rev_sets applied; null without --rev-scene. Throws InputError
// (file, line and key) for a scene that is not of Geometry/Type geometry or is updated
// Lagrangian (the study is small strain), and for --rev-set without --rev-scene.
std::unique_ptr<RevScene> read_rev_scene(const LocalisationOptions& o, const std::string& geometry);
// Prepares (or reads) the library: isotropic, or for a slope with geostatic REVs the levels of
// the slope geo (collective).
void prepare_rev_library(RevScene& r, const fem::SlopeGeometry* geo);
// A fresh law for one run: every Gauss point draws its REV from the library, within its level
// for geostatic REVs.
std::unique_ptr<coupling::RevLaw> make_rev_law(const RevScene& r);
// The library's elastic shear modulus C_xyxy (the G of l = sqrt(D / G)), Pa.
double rev_shear_modulus(const RevScene& r);
// Each REV's mean pressure at the end of a run over its preparation pressure, over every rank:
// least, largest and how many lie outside [1 / range, range] (REV/Pressure range), with a
// warning on standard error (rank 0) when any does: such REVs answer far from the state they
// were prepared in. Collective.
nlohmann::json rev_pressure_report(const coupling::RevLaw& law, double range,
                                   const std::string& run);
// The entries of the study's setup JSON that say which REVs ran: the scene, its overrides, the
// library's scatter at rest (level by level) and the Newton tolerances.
nlohmann::json rev_setup_json(const LocalisationOptions& o, const RevScene& r);

} // namespace mesogran::app
