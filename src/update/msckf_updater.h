// MSCKF updater (Li & Mourikis 2014 sec. 5.2 on Mourikis & Roumeliotis 2007): features
// tracked over the clone window are triangulated from the clone poses and the current
// extrinsics, linearised wrt the clones [dθ_G, dp_G_I] and the extrinsics [dφ_C, dp_C_I]
// (FEJ for the clone blocks), projected onto the left null space of their feature
// Jacobian, gated (Mahalanobis, chi-square), stacked, QR-compressed and handed to
// StateHelper::EkfUpdate. Math and the observability argument: docs/math/msckf.md.
//
// td has no column here: each clone was augmented at t_cam + td_hat with
// d clone / d td = [R_G_I w_I; v_G_I] (eq. 37, StateHelper::AugmentClone), so td is updated
// through its cross-covariance with the clones. A td column would double count.
//
// Residuals are in raw (distorted) pixels, r = uv_measured - Project(p_C), with R = σ_px² I.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/update/update_counters.h"
#include "tdvio/update/update_options.h"
#include "camera/camera_model.h"
#include "state/state.h"
#include "update/msckf_linearization.h"
#include "update/msckf_tracks.h"

namespace tdvio {

/// Iterated EKF update (MsckfUpdater::Update; docs/math/msckf.md, "Iterated update").
struct MsckfIterationOptions {
  int max_iterations = 1;              ///< linearisations at most; 1 = plain EKF update
  double min_correction_sigma = 0.0;   ///< iterate only if the plain correction is this large
  double tolerance_sigma = 1e-3;       ///< converged when the step is below (prior sigmas)
  /// If re-linearising once changes the correction by less than this (prior sigmas), the
  /// update is linear enough: the plain (FEJ) update is kept. 0: always iterate.
  double linear_tolerance_sigma = 0.0;
  /// With jacobians = kOc: the re-linearisations (iterations after the first) are
  /// observability-constrained to the first-estimate gauge as well. False: they are taken
  /// at the current iterate unconstrained, which annihilates the gauge AT the iterate; use
  /// that when the first estimates are re-anchored to the result right after
  /// (msckf_mode.cpp: until the window has been full once).
  bool constrain_iterations = true;
  /// Step control: when an iterate leaves fewer than half the tracks of the previous one
  /// usable, the step is halved (towards the previous iterate) up to this many times in a
  /// row, each a linearisation of its own (within max_iterations).
  int max_step_halvings = 4;
  std::string validate() const;        ///< "" or the reason
};

/// Result of one Update call.
struct MsckfUpdateResult {
  MsckfCounters counts;   ///< of this call only
  bool updated = false;   ///< EkfUpdate was called
  int rows = 0;           ///< rows handed to EkfUpdate (after compression)
  double chi2 = 0.0;      ///< r^T S^-1 r of that update
  int iterations = 0;     ///< linearisations done (1: plain EKF; see Update)
  /// Largest component of the last iterate step |dx_{i+1} - dx_i| / sigma_prior (0 if one
  /// iteration); small = the iterated update converged.
  double last_step = 0.0;
  int step_halvings = 0;  ///< linearisations discarded by the step control (see Update)
  /// Linearisations done in all (iterations, the linearity check, halved steps): the cost.
  int linearisations = 0;
};

class MsckfUpdater {
 public:
  /// Throws InputError if options.validate() or the intrinsics are invalid.
  MsckfUpdater(const MsckfOptions& options, const CameraIntrinsics& intrinsics);

  /// Uses the tracks for one EKF update of `state` (clones must hold the observed frames;
  /// observations of frames without a clone are dropped and counted). The caller then
  /// discards these tracks. Throws FilterError (from StateHelper::EkfUpdate; the state is
  /// then unchanged) if the update would break the covariance.
  ///
  /// iteration.max_iterations > 1: iterated EKF (Gauss-Newton on the prior + all tracks;
  /// docs/math/msckf.md, "Iterated update"): at iterate x_i the tracks are re-triangulated,
  /// re-linearised at the current clone values (no FEJ after the first pass), projected and
  /// gated against the prior with the residual r(x_i) + H_i (x_i - x0), and
  /// x_{i+1} = x0 [+] K_i (r(x_i) + H_i (x_i - x0)); with jacobians = kOc the later
  /// linearisations are observability-constrained as well. Only if the plain correction is at
  /// least min_correction_sigma prior sigmas in some component (else the plain FEJ update);
  /// kept as well if the first re-linearisation moves it by less than linear_tolerance_sigma;
  /// stops when the step is below tolerance_sigma prior sigmas or after max_iterations
  /// linearisations; the state
  /// and P are then set by one EkfUpdate from the prior with the last linearisation (P from
  /// the last H). The counts are those of the last linearisation. Throws InputError if
  /// iteration.validate() fails.
  MsckfUpdateResult Update(State* state, const std::vector<MsckfTrack>& tracks,
                           const MsckfIterationOptions& iteration = MsckfIterationOptions());

  /// Triangulates and linearises one track (no null-space projection, no gate; with kOc the
  /// returned [H_x | H_f] is the OC one); the building block of Update, public for tests. Counts observation-level drops in *counts if given.
  MsckfTrackStatus Linearize(const State& state, const MsckfTrack& track,
                             MsckfFeatureSystem* system,
                             TriangulationStatus* triangulation_status = nullptr,
                             MsckfCounters* counts = nullptr) const;

  /// Chi-square threshold for `dof` at options().gating_probability (cached).
  double GateThreshold(int dof);

  /// Totals over all Update calls.
  const MsckfCounters& counters() const { return total_; }
  const MsckfOptions& options() const { return options_; }
  const CameraModel& camera() const { return camera_; }

 private:
  struct Stacked;
  /// Linearise, project, gate (residual offset by H e on the involved variables if e is
  /// given; e has the state dimension) and stack the tracks; counts into *counts.
  void BuildStacked(const State& state, const std::vector<MsckfTrack>& tracks,
                    MsckfJacobians jacobians,
                    const Eigen::VectorXd* e, MsckfCounters* counts, Stacked* out);

  MsckfOptions options_;
  CameraModel camera_;
  MsckfCounters total_;
  std::vector<double> chi2_cache_;  ///< by dof; 0 = not computed yet
};

}  // namespace tdvio
