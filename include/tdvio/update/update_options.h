// Options of the measurement updates (Li & Mourikis 2014 sec. 4.3 and 5.2): the map-based
// update and its PnP outlier check (YAML section `update:`), and the MSCKF updater with its
// triangulation (inside the `msckf:` section of tdvio/filter/msckf_options.h).
#pragma once

#include <string>

#include "tdvio/core/options_table.h"

namespace tdvio {

/// Outlier check of a frame's observations of known landmarks by RANSAC-PnP, independent of
/// the filter's prior (src/update/pnp_consistency.h; docs/math/map_update.md). YAML
/// `update.pnp:`. The pixel sigma is the update's.
struct PnpConsistencyOptions {
  /// An observation is an outlier when its reprojection error under the pose fitted to the
  /// RANSAC inliers is outside this quantile of its predicted (noise + pose) covariance.
  double probability = 0.999;
  /// Fewer observations than this: no check (all kept).
  int min_observations = 6;
  /// RANSAC: confidence and iteration cap.
  double confidence = 0.999;
  int max_iterations = 200;
  /// No decision when fewer than this fraction are inliers (all kept: the frame is not
  /// explained by one pose, e.g. wrong landmark ids, and the gate decides).
  double min_inlier_fraction = 0.5;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("probability", s.probability, OptionRange::Probability(),
            "quantile of the reprojection error under the RANSAC pose beyond which an "
            "observation is an outlier");
    t.Field("min_observations", s.min_observations, OptionRange::AtLeast(4),
            "fewer observations in a frame: no check");
    t.Field("confidence", s.confidence, OptionRange::Probability(), "RANSAC confidence");
    t.Field("max_iterations", s.max_iterations, OptionRange::AtLeast(1), "RANSAC iterations");
    t.Field("min_inlier_fraction", s.min_inlier_fraction, OptionRange::ProbabilityOrOne(),
            "fewer inliers than this fraction: no decision (all kept)");
  }
  std::string validate() const;  ///< "" when valid, else the reason
};

/// Map-based update (known landmarks, e.g. an AprilGrid board). YAML section `update:`.
struct MapUpdaterOptions {
  /// Isotropic pixel noise of each coordinate; also the MSCKF's unless msckf.pixel_sigma_px.
  double pixel_sigma_px = 1.0;
  double timestamp_jitter_sigma_s = 0.0;  ///< eq. 32; 0 disables
  double gating_probability = 0.99;       ///< per observation, chi2 with 2 dof; 1 disables
  double min_depth_m = 0.05;              ///< landmarks nearer the camera are not used
  /// Check the whole covariance by Cholesky after each map update (else only its diagonal).
  bool check_covariance_pd = true;
  /// Iterated update (docs/math/map_update.md, "Iterated update"): while the state's
  /// uncertainty spreads the predicted pixels by more than iterate_min_spread pixel sigmas
  /// (the first updates), up to `iterations` linearisations (Gauss-Newton, td moved along
  /// the IMU data); 1: always the plain EKF update.
  int iterations = 10;
  double iterate_min_spread = 1.0;
  /// The first update waits until the frames span this long and then uses them all, each at
  /// its own time (one frame alone does not tell td from the initial pose); 0: the first
  /// frame updates alone.
  double first_window_s = 1.0;
  /// The first window's earlier frames carry the IMU noise between their times and the
  /// state's (docs/math/map_update.md, "Process noise in the first window"); false: their
  /// poses are taken as exact functions of the state's (the model before session 10).
  bool first_window_process_noise = true;
  /// While the state's spread makes the gate wide, observations inconsistent with the
  /// frame's RANSAC-PnP pose are removed before the update.
  PnpConsistencyOptions pnp;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("pixel_sigma_px", s.pixel_sigma_px, OptionRange::Positive(),
            "pixel noise per coordinate [px] (the MSCKF's too, unless msckf.pixel_sigma_px)");
    t.Field("timestamp_jitter_sigma_s", s.timestamp_jitter_sigma_s, OptionRange::NonNegative(),
            "per-frame timestamp jitter, eq. 32 [s]; 0: off");
    t.Field("gating_probability", s.gating_probability, OptionRange::ProbabilityOrOne(),
            "chi-square gate per observation (2 dof); 1: off");
    t.Field("min_depth_m", s.min_depth_m, OptionRange::Positive(),
            "landmarks nearer the camera are not used [m]");
    t.Field("check_covariance_pd", s.check_covariance_pd, OptionRange::Any(),
            "full Cholesky check of the covariance after each map update");
    t.Field("iterations", s.iterations, OptionRange::Closed(1, 50),
            "linearisations of an iterated update at most; 1: plain EKF updates");
    t.Field("iterate_min_spread", s.iterate_min_spread, OptionRange::NonNegative(),
            "iterate while the state spreads predictions by more than this many pixel sigmas");
    t.Field("first_window_s", s.first_window_s, OptionRange::NonNegative(),
            "the first update waits for this span of frames and uses them all [s]; 0: off");
    t.Field("first_window_process_noise", s.first_window_process_noise, OptionRange::Any(),
            "the first window's frames carry the IMU noise between their times and the state's");
    t.Section("pnp", s.pnp);
  }
  std::string validate() const;  ///< "" when valid, else the reason
};

/// Triangulation of a feature from the clone window (src/update/triangulation.h).
struct TriangulationOptions {
  int min_observations = 2;
  /// Smallest accepted angle between any two rays at the triangulated point.
  double min_parallax_rad = 0.005;  // ~0.29 deg
  /// Smallest accepted depth of the point along the optical axis of every view.
  double min_depth_m = 0.05;
  /// Largest accepted depth; farther points carry almost no translation information.
  double max_depth_m = 500.0;
  int max_iterations = 20;
  /// Converged when the parameter step norm falls below this (inverse-depth units).
  double step_tolerance = 1e-9;
  /// Largest accepted per-view reprojection error, in normalised image units (divide
  /// pixels by the focal length: 3 px at f = 460 px is 0.0065).
  double max_reprojection_error = 0.01;
  double initial_lambda = 1e-3;  ///< Levenberg-Marquardt damping start.

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("min_observations", s.min_observations, OptionRange::AtLeast(2), "views needed");
    t.Angle("min_parallax_deg", s.min_parallax_rad, OptionRange{0.0, 180.0, false, true},
            "smallest angle between two rays at the point [deg]");
    t.Field("min_depth_m", s.min_depth_m, OptionRange::Positive(),
            "smallest depth in every view [m]");
    t.Field("max_depth_m", s.max_depth_m, OptionRange::Positive(), "largest depth [m]");
    t.Require(s.max_depth_m > s.min_depth_m, "max_depth_m", "be > min_depth_m");
    t.Field("max_iterations", s.max_iterations, OptionRange::AtLeast(1),
            "Levenberg-Marquardt iterations");
    t.Field("step_tolerance", s.step_tolerance, OptionRange::Positive(),
            "converged below this step (inverse-depth units)");
    t.Field("max_reprojection_error", s.max_reprojection_error, OptionRange::Positive(),
            "largest error in any view (normalised image units: px / focal)");
    t.Field("initial_lambda", s.initial_lambda, OptionRange::NonNegative(),
            "Levenberg-Marquardt damping start");
  }
  std::string validate() const;  ///< "" when valid, else the reason
};

/// Where the clone blocks and H_f of a track are linearised (docs/math/msckf.md,
/// "First-estimate Jacobians" and "Observability-constrained Jacobians").
enum class MsckfJacobians {
  kFej = 0,  ///< at the clones' first estimates (FEJ): exact gauge, stale H_f if clones move
  kCurrent,  ///< at the current estimates: H_f matches the triangulation, gauge leaks
  /// At the current estimates, then per track the minimal change of [H_x | H_f] that
  /// annihilates the gauge (global yaw + translation) built from the clones' first
  /// estimates: H* = H - H N (N^T N)^-1 N^T (Hesch et al. 2014 OC-EKF).
  kOc,
};
inline constexpr OptionChoice<MsckfJacobians> kMsckfJacobiansChoices[] = {
    {MsckfJacobians::kFej, "fej"}, {MsckfJacobians::kCurrent, "current"},
    {MsckfJacobians::kOc, "oc"}};
inline const char* MsckfJacobiansName(MsckfJacobians j) {
  return ChoiceName(kMsckfJacobiansChoices, j);
}

/// The MSCKF updater (src/update/msckf_updater.h). In the estimator its fields sit in the
/// `msckf:` section (tdvio/filter/msckf_options.h), with these defaults overridden there.
struct MsckfOptions {
  /// Isotropic pixel noise of each coordinate (the estimator sets it from msckf.pixel_sigma_px
  /// or update.pixel_sigma_px).
  double pixel_sigma_px = 1.0;
  double gating_probability = 0.95;  ///< chi-square gate per feature (dof 2M-3), in (0, 1)
  bool enable_gating = true;         ///< (tests) false: no gate
  int min_track_length = 3;          ///< observations with a clone; >= 2
  /// Linearity test of a track's feature (docs/math/msckf.md, "Low-parallax tracks"): a
  /// track whose triangulated feature has a pixel-noise sigma (its largest axis,
  /// sigma_px / sqrt(lambda_min(H_f^T H_f))) above this fraction of its distance to the
  /// newest camera is not used, once td's sigma is at or below feature_test_max_td_sigma_s
  /// (the first window, td still far off, needs those tracks). 0: off.
  double max_feature_relative_sigma = 0.0;
  /// td's sigma [s] at or below which max_feature_relative_sigma applies; 0: always.
  double feature_test_max_td_sigma_s = 1e-3;
  /// R of a track inflated by the second-order rest of its feature's error
  /// (docs/math/msckf.md, "Low-parallax tracks"): sigma^2 I + scale * S, S the covariance
  /// of 1/2 dp_f^T (d^2 uv / dp_f^2) dp_f with dp_f ~ N(0, sigma^2 (H_f^T H_f)^-1); the track
  /// is whitened by it before the null-space projection. 0: off.
  double second_order_inflation = 0.0;
  /// Linearisation of the clone blocks and H_f (fej and oc need the clones' first
  /// estimates to be the values the propagation's FEJ Phi transports, see msckf_mode.cpp).
  MsckfJacobians jacobians = MsckfJacobians::kOc;
  /// Passed to StateHelper::EkfUpdate (full test of P after the update). Off by default:
  /// right after AugmentClone P is exactly singular (the new clone is a linear function of
  /// the IMU pose and td); the tolerant test (state/covariance_check.h) accepts that, at a
  /// cost. EkfUpdate always checks the diagonal.
  bool check_covariance_pd = false;
  /// Triangulation inside the MSCKF; its min_depth_m is also the depth a predicted point
  /// must have in front of every clone's camera. The reprojection threshold is looser than
  /// the standalone default (0.03 normalised, ~14 px at f = 460 px): outliers are left to
  /// the chi-square gate, which knows P (td included). Measured on the OpenVINS corridor run:
  /// from a 100 ms initial td error it converges with 0.03 and diverges with 0.01.
  TriangulationOptions triangulation = [] {
    TriangulationOptions t;
    t.max_reprojection_error = 0.03;
    return t;
  }();

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("gating_probability", s.gating_probability, OptionRange::Probability(),
            "chi-square gate per track (dof 2M - 3)");
    t.Field("min_track_length", s.min_track_length, OptionRange::AtLeast(2),
            "observations with a clone a track needs");
    t.Field("max_feature_relative_sigma", s.max_feature_relative_sigma,
            OptionRange::NonNegative(),
            "a track whose feature's pixel-noise sigma exceeds this fraction of its distance "
            "is not used (once td has settled); 0: off");
    t.Field("feature_test_max_td_sigma_s", s.feature_test_max_td_sigma_s,
            OptionRange::NonNegative(),
            "td sigma [s] at or below which max_feature_relative_sigma applies; 0: always");
    t.Field("second_order_inflation", s.second_order_inflation, OptionRange::NonNegative(),
            "scale of the feature's second-order rest added to a track's R; 0: off");
    t.Choice("jacobians", s.jacobians, kMsckfJacobiansChoices,
             "fej: at the first estimates; current; oc: current, observability-constrained");
    t.Field("check_covariance_pd", s.check_covariance_pd, OptionRange::Any(),
            "full positive-semi-definiteness test of P after updates (see full_check_interval)");
    t.Section("triangulation", s.triangulation);
  }
  /// "" when valid, else the reason (names the option).
  std::string validate() const;
};

}  // namespace tdvio
