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

#include "tdvio/camera/camera_model.h"
#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator_options.h"  // MsckfJacobians
#include "tdvio/state/state.h"
#include "tdvio/update/triangulation.h"

namespace tdvio {

/// One observation of a track: the frame's camera stamp (the clone key) and the raw pixel.
struct MsckfObservation {
  int64_t t_cam_ns = 0;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
};

/// A feature track over the clone window (observations in any order; one per frame).
struct MsckfTrack {
  int64_t feature_id = 0;
  std::vector<MsckfObservation> observations;
};

struct MsckfOptions {
  double pixel_sigma_px = 1.0;       ///< isotropic pixel noise of each coordinate
  double gating_probability = 0.95;  ///< chi-square gate per feature (dof 2M-3), in (0, 1)
  bool enable_gating = true;
  int min_track_length = 3;          ///< observations with a clone; >= 2
  /// Linearisation of the clone blocks and H_f (fej and oc need the clones' first
  /// estimates to be the values the propagation's FEJ Phi transports, see msckf_mode.cpp).
  MsckfJacobians jacobians = MsckfJacobians::kOc;
  double min_depth_m = 0.05;         ///< prediction in front of each camera (linearisation)
  /// Passed to StateHelper::EkfUpdate (full Cholesky of P after the update). Off by default:
  /// right after AugmentClone P is exactly singular (the new clone is a linear function of
  /// the IMU pose and td), and a full Cholesky may then fail on rounding alone; EkfUpdate
  /// still checks the diagonal.
  bool check_covariance_pd = false;
  /// Triangulation inside the MSCKF. Its reprojection threshold is looser than the
  /// standalone default (0.03 normalised, ~14 px at f = 460 px): outliers are left to the
  /// chi-square gate, which knows P (td included). Measured on the OpenVINS corridor run:
  /// from a 100 ms initial td error it converges with 0.03 and diverges with 0.01.
  TriangulationOptions triangulation = [] {
    TriangulationOptions t;
    t.max_reprojection_error = 0.03;
    return t;
  }();

  /// "" when valid, else the reason (names the option).
  std::string validate() const;
};

/// What became of one track.
enum class MsckfTrackStatus {
  kUsed = 0,
  kTooShort,             ///< fewer than min_track_length usable observations
  kTriangulationFailed,  ///< see MsckfCounters::triangulation for the reason
  kProjectionFailed,     ///< the triangulated point is not in front of some clone's camera
  kGated,                ///< failed the chi-square gate
};
const char* MsckfTrackStatusName(MsckfTrackStatus status);

struct MsckfCounters {
  int64_t tracks = 0;                      ///< tracks given
  int64_t tracks_used = 0;
  int64_t too_short = 0;
  int64_t triangulation_failed = 0;        ///< sum of triangulation[] below
  /// Triangulation failures by TriangulationStatus (index = static_cast<int>(status)).
  std::array<int64_t, kNumTriangulationStatus> triangulation{};
  int64_t projection_failed = 0;
  int64_t gated = 0;
  int64_t observations_used = 0;
  int64_t observations_without_clone = 0;  ///< stamp has no clone in the state (dropped)
  int64_t observations_undistort_failed = 0;
  int64_t observations_duplicate = 0;      ///< second observation in the same frame
  int64_t updates = 0;                     ///< EkfUpdate calls
  int64_t rows_before_compression = 0;     ///< after null-space projection
  int64_t rows_after_compression = 0;

  int64_t tracks_rejected() const {
    return too_short + triangulation_failed + projection_failed + gated;
  }
  void Add(const MsckfCounters& o);
  /// One line "tracks=.. used=.. too_short=.. triangulation{reason=n ..} ..." for logs.
  std::string Summary() const;
};

/// Linearised system of one track before the null-space projection:
/// r ≈ H_x dx + H_f dp_f + n, rows 2 per observation (in clone_keys order).
/// Columns of H_x: [dθ_G, dp_G_I] of clone clone_keys[k] at 6k, then (if with_extrinsics)
/// [dφ_C, dp_C_I] at 6 * clone_keys.size().
struct MsckfFeatureSystem {
  int64_t feature_id = 0;
  std::vector<int64_t> clone_keys;
  bool with_extrinsics = false;
  Eigen::Vector3d p_G_f = Eigen::Vector3d::Zero();
  Eigen::MatrixXd H_x;
  Eigen::MatrixXd H_f;
  Eigen::VectorXd r;
};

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

/// Observability constraint (docs/math/msckf.md, "Observability-constrained Jacobians";
/// Hesch et al. 2014, per track): [H_x | H_f] of one track (MsckfFeatureSystem layout:
/// clone columns at 6k, extrinsics if with_extrinsics, then the feature) is replaced in
/// place by H* = H - H N (N^T N)^-1 N^T, the minimal (Frobenius) change with H* N = 0, N the
/// 4 gauge directions: translation ([0; I] per clone, I for the feature) and yaw about G's
/// z ([e_z; e_z x p_fej[k]] per clone, e_z x p_G_f for the feature); extrinsic rows of N
/// are 0, so those columns are unchanged. Throws InputError on a size mismatch.
void ApplyObservabilityConstraint(const std::vector<Eigen::Vector3d>& p_G_I_fej,
                                  bool with_extrinsics, const Eigen::Vector3d& p_G_f,
                                  Eigen::MatrixXd* H_x, Eigen::MatrixXd* H_f);

/// Predicted raw pixel of p_G_f seen from the camera of IMU pose (R_G_I, p_G_I) with
/// extrinsics (R_C_I, p_C_I): p_C = R_C_I R_G_I^T (p_G_f - p_G_I) + p_C_I (eq. 23).
/// Optional Jacobians in the error convention of docs/math/msckf.md (eq. 26 for IMU-pose
/// clones): wrt [dθ_G, dp_G_I] of the pose, [dφ_C, dp_C_I] of the extrinsics, dp_G_f.
/// False (outputs undefined) if the point is not at least min_depth_m in front.
bool PredictPixel(const CameraModel& camera, const Eigen::Matrix3d& R_G_I,
                  const Eigen::Vector3d& p_G_I, const Eigen::Matrix3d& R_C_I,
                  const Eigen::Vector3d& p_C_I, const Eigen::Vector3d& p_G_f,
                  Eigen::Vector2d* uv_px, Eigen::Matrix<double, 2, 6>* duv_dpose = nullptr,
                  Eigen::Matrix<double, 2, 6>* duv_dextrinsics = nullptr,
                  Eigen::Matrix<double, 2, 3>* duv_dpf = nullptr, double min_depth_m = 1e-3);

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
  MsckfTrackStatus LinearizeImpl(const State& state, const MsckfTrack& track,
                                 MsckfJacobians jacobians,
                                 MsckfFeatureSystem* system,
                                 TriangulationStatus* triangulation_status,
                                 MsckfCounters* counts) const;

  MsckfOptions options_;
  CameraModel camera_;
  MsckfCounters total_;
  std::vector<double> chi2_cache_;  ///< by dof; 0 = not computed yet
};

/// Feature tracks over the clone window, kept for the Estimator (docs/math/msckf.md,
/// "Integration"): after augmenting the clone of a frame, AddFrame() extends the tracks with
/// its observations and returns those that end with it — tracks not observed in this frame
/// (lost) and tracks that reached max_track_length (their feature starts a new track at its
/// next observation) — for MsckfUpdater::Update. RemoveFrame() forgets the observations of
/// a marginalised clone.
class MsckfTrackCollector {
 public:
  /// Throws InputError if max_track_length < 2.
  explicit MsckfTrackCollector(int max_track_length);

  std::vector<MsckfTrack> AddFrame(int64_t t_cam_ns,
                                   const std::vector<FeatureObservation>& features);
  void RemoveFrame(int64_t t_cam_ns);
  /// Ends (removes and returns) the live tracks with at least min_observations observations,
  /// as if they had reached max_track_length (the msckf mode's first update, when it spans
  /// fewer clones than the window: msckf.first_update_clones).
  std::vector<MsckfTrack> EndTracksWithAtLeast(int min_observations);
  /// Live tracks.
  size_t size() const { return tracks_.size(); }
  int max_track_length() const { return max_track_length_; }

 private:
  int max_track_length_;
  std::map<int64_t, MsckfTrack> tracks_;  ///< by feature id
};

}  // namespace tdvio
