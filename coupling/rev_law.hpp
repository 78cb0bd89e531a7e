// The REV as a constitutive law of the continuum model (issue 6, item 2): one DEM sample per
// locally owned Gauss point, committed and trial states as in-memory copies, all points of a
// Newton iteration run side by side on threads, the cost of every point measured, and the
// meso-analysis of every REV at every committed step.
#pragma once

#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "analysis/meso.hpp"
#include "coupling/rev.hpp"
#include "coupling/rev_meso.hpp"
#include "fem/point_law.hpp"

namespace mesogran::coupling {

enum class TangentKind {
  kContact,        // sum_c (kn n(x)l(x)n(x)l + kt t(x)l(x)t(x)l) / V
  kContactSliding, // the same without kt at sliding contacts
  kPerturbation    // finite differences: three more REV runs per point and iteration
};

struct RevLawSettings {
  RevDriving driving;
  TangentKind tangent = TangentKind::kContact;
  double perturbation = -2e-5; // strain of the perturbation tangent
  int threads = 1;             // OpenMP threads over the points of this rank
  // The full displacement-gradient increment (spin included) into the REV, as Guo & Zhao's
  // FEMxDEM; false: its symmetric part, the small strain.
  bool full_gradient = false;
  bool meso = true; // meso-analysis of every REV at every committed step
  MesoSettings meso_settings;
};

// What a point did in its last committed step.
struct RevPointStep {
  fem::Tensor2 increment; // strain of the step, tension positive
  // The displacement-gradient increment the REV received (its symmetric part under
  // small-strain kinematics), extension positive.
  Matrix2 gradient = Matrix2::Zero();
  double w2_macro = 0; // dsigma : deps at the Gauss point, Pa (the same for the REV's cell)
  // w2_macro / (|dsigma| |deps|), Frobenius norms of the in-plane tensors: the cosine of the
  // angle between stress and strain increments, so that steps of any size compare (NaN: a
  // zero increment).
  double w2_normalised = std::nan("");
  double w2_scale = std::nan(""); // |dsigma| |deps|, Pa: normalises the meso W2 the same way
  RevMeso meso;
  double seconds = 0; // REV wall time of the step's calls (Newton and line search), s
  long calls = 0;     // REV runs in the step (zero increments excluded)
  long dem_steps = 0;
  bool steady = true; // every relaxation of the step met its criterion
};

class RevLaw final : public fem::PointLaw {
public:
  // sample: the prepared periodic REV copied to every point.
  RevLaw(const dem::Simulation& sample, RevLawSettings settings);
  // samples: a library; each point gets the one draw_sample picks for its cell id and index.
  RevLaw(std::vector<dem::Simulation> samples, RevLawSettings settings);

  // The library in groups of per_group consecutive samples (a pressure level each): a point
  // draws within the group group_of gives for its key (by position: the same on any
  // partition). Call before attach; without it, one group of every sample.
  void set_groups(std::size_t per_group,
                  std::function<std::size_t(const fem::QuadraturePointKey&)> group_of);
  std::vector<fem::MaterialState> attach(const std::vector<fem::QuadraturePointKey>& keys) override;
  // The committed states are the REVs' own: the solver's copies are not read.
  void update_points(const std::vector<fem::MaterialState>& committed,
                     const std::vector<fem::Tensor2>& increments,
                     std::vector<fem::MaterialResponse>& responses) override;
  void commit_points(const std::vector<fem::Tensor2>& increments,
                     const std::vector<double>& w2) override;
  void revert_points() override;
  bool wants_gradients() const override { return settings_.full_gradient; }
  void set_gradients(const std::vector<dealii::Tensor<2, 2>>& g) override { gradients_ = g; }
  fem::Tensor4 elastic_tangent() const override { return elastic_; }
  // The tangent of the following updates (a scene may retry a failed step with another).
  void set_tangent(TangentKind kind) { settings_.tangent = kind; }
  TangentKind tangent() const { return settings_.tangent; }
  std::string name() const override { return "DEM REV"; }

  // Per attached point, in attach order (reference positions and weights: the draw's).
  const std::vector<fem::QuadraturePointKey>& keys() const { return keys_; }
  // The same on the committed configuration (moved under updated Lagrangian): the weights of
  // the area means of Cauchy stress.
  const std::vector<fem::QuadraturePointKey>& current_keys() const {
    return current_.empty() ? keys_ : current_;
  }
  void set_configuration(const std::vector<fem::QuadraturePointKey>& current) override {
    current_ = current;
  }
  const std::vector<Rev>& committed() const { return committed_; }
  // Library sample each point was drawn from, in attach order.
  const std::vector<unsigned>& sample_index() const { return sample_index_; }
  std::size_t library_size() const { return samples_.size(); }
  // Mean pressure p = -(sigma_xx + sigma_yy) / 2 of point p's library sample at rest, Pa.
  double preparation_pressure(std::size_t p) const { return sample_pressure_[sample_index_[p]]; }
  // Volume (cell area x thickness) of the library sample of point p when prepared, m^3.
  double initial_volume(std::size_t p) const {
    const dem::Simulation& s = samples_[sample_index_[p]];
    return s.cell.area() * s.thickness;
  }
  const std::vector<RevPointStep>& last_step() const { return last_; }
  // Total strain of each point (sum of committed increments), tension positive.
  const std::vector<fem::Tensor2>& strain() const { return strain_; }
  // Wall time spent in each point's REV since attach, s (the cell weights of a rebalance).
  const std::vector<double>& cost() const { return cost_; }

  // Every committed REV of this rank, with its point key, strain and cost, into one HDF5 file.
  void save(const std::string& path) const override;
  // Replaces the committed REVs by those of save() in any of paths (the files of every rank
  // that wrote them); points are matched by cell id and index, so the partition may differ.
  void load(const std::vector<std::string>& paths) override;
  // The Weber meso W2 (3.20) of each point's last step over its |dsigma| |deps| (as the
  // multiscale scene's W2_meso_weber_normalised); false without the meso analysis.
  bool internal_w2(std::vector<double>& normalised) const override;
  // Each REV's kinetic energy at the end of its last step and the share of its grains in
  // burst clusters (RevMeso); false without the meso analysis.
  bool internal_kinetics(std::vector<double>& kinetic,
                         std::vector<double>& burst_share) const override;
  // Cost (s) of every cell in the files of save(), by cell id: the weights of a repartition.
  static std::map<std::string, double> saved_cell_costs(const std::vector<std::string>& paths);

  // Time and count of point calls since attach (zero increments excluded).
  double seconds() const { return seconds_; }
  long calls() const { return calls_; }

private:
  fem::MaterialResponse response(const Rev& rev) const;
  // Tangent at rest, loops and kinetic energy of point p's committed REV (a step starts there).
  void rebase(std::size_t p);

  std::vector<dem::Simulation> samples_;
  RevLawSettings settings_;
  bool sliding_ = false; // the committed tangent omits kt at sliding contacts (contact-sliding)
  fem::Tensor4 elastic_;
  std::vector<fem::QuadraturePointKey> keys_, current_;
  std::vector<unsigned> sample_index_;
  std::vector<double> sample_pressure_; // of each library sample at rest, Pa
  std::size_t per_group_ = 0;           // 0: one group
  std::function<std::size_t(const fem::QuadraturePointKey&)> group_of_;
  std::vector<Rev> committed_, trial_;
  std::vector<fem::Tensor4> committed_tangent_;
  std::vector<analysis::MesoState> meso_start_;
  std::vector<double> kinetic_start_;
  std::vector<RevPointStep> step_, last_;
  std::vector<fem::Tensor2> strain_;
  std::vector<dealii::Tensor<2, 2>> gradients_; // of the next update_points (full_gradient)
  std::vector<double> cost_;
  double seconds_ = 0;
  long calls_ = 0;
};

// Plane-strain embedding of a 2D REV stress and tangent in the FE's 3D tensors.
fem::Tensor2 embed_stress(const Matrix2& s);
fem::Tensor4 embed_tangent(const Tangent3& m);
// In-plane part of a 3D strain.
Matrix2 in_plane(const fem::Tensor2& e);

} // namespace mesogran::coupling
