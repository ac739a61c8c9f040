// What the updates did with a frame's observations and tracks, by outcome: part of every
// frame result of the estimator (tdvio/filter/frame_result.h) and summed over a run.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace tdvio {

/// Why a triangulation was rejected (kOk when it succeeded).
enum class TriangulationStatus {
  kOk = 0,
  kTooFewObservations,     ///< fewer than min_observations views, or sizes mismatch.
  kInvalidInput,           ///< non-finite pose or coordinate.
  kTooLittleParallax,      ///< rays (nearly) parallel at the point: depth unobservable.
  kBehindCamera,           ///< depth below min_depth_m in some view.
  kNotConverged,           ///< Gauss-Newton/LM did not converge within max_iterations.
  kLargeReprojectionError  ///< some view's error exceeds max_reprojection_error.
};
constexpr int kNumTriangulationStatus = 7;

/// Short stable name of a status ("ok", "too_little_parallax", ...), for logs and counters.
const char* TriangulationStatusName(TriangulationStatus status);

/// Observation counts, by outcome.
struct ObservationCounts {
  int64_t used = 0;
  int64_t unknown_landmark = 0;  ///< feature_id not in the map
  int64_t non_finite = 0;        ///< NaN / inf pixel
  int64_t behind_camera = 0;     ///< landmark not in front of the camera (depth < min)
  int64_t gated = 0;             ///< failed the chi-square (Mahalanobis) gate
  /// Map mode: inconsistent with the pose RANSAC-PnP fits to the frame's other
  /// observations (src/update/pnp_consistency.h), removed before the update.
  int64_t pnp_outlier = 0;
  /// MSCKF: observation of an ended track that was not used (too short, triangulation
  /// failed, behind a camera, gated: FrameResult::msckf says which, per track).
  int64_t unused_track = 0;
  /// Normalised innovation squared of the used observations (each r^T S^-1 r at the gate,
  /// before the update) and their degrees of freedom: for a consistent filter the ratio is
  /// ~1 (a little less: the gate truncates the tail). filter/health.h watches it.
  double nis_used = 0.0;
  int64_t nis_dof = 0;
  int64_t rejected() const {
    return unknown_landmark + non_finite + behind_camera + gated + pnp_outlier + unused_track;
  }
  void Add(const ObservationCounts& o);
};

/// MSCKF track outcomes (Li & Mourikis 2014 sec. 5.2), per frame or summed over a run.
struct MsckfCounters {
  int64_t tracks = 0;                      ///< tracks given
  int64_t tracks_used = 0;
  int64_t too_short = 0;
  int64_t triangulation_failed = 0;        ///< sum of triangulation[] below
  /// Triangulation failures by TriangulationStatus (index = static_cast<int>(status)).
  std::array<int64_t, kNumTriangulationStatus> triangulation{};
  int64_t projection_failed = 0;
  /// Not used: the feature too nonlinear (MsckfOptions::max_feature_relative_sigma), or
  /// its second-order inflation failed (second_order_inflation: Hessian or Cholesky).
  int64_t poorly_conditioned = 0;
  int64_t gated = 0;
  /// Pure EKF-SLAM: tracks of at least min_track_length observations lost before they
  /// spanned the frames a landmark needs (slam.init_observations): not used. Not counted in
  /// tracks (nothing was tried with them); filter/health.h calls a filter starved on them.
  int64_t ended_before_init = 0;
  /// As ObservationCounts::nis_used / nis_dof, over the used tracks (after the null-space
  /// projection: 2 x views - 3 dof each).
  double nis_used = 0.0;
  int64_t nis_dof = 0;
  int64_t observations_used = 0;
  int64_t observations_without_clone = 0;  ///< stamp has no clone in the state (dropped)
  int64_t observations_undistort_failed = 0;
  int64_t observations_duplicate = 0;      ///< second observation in the same frame
  int64_t updates = 0;                     ///< EkfUpdate calls
  int64_t rows_before_compression = 0;     ///< after null-space projection
  int64_t rows_after_compression = 0;

  int64_t tracks_rejected() const {
    return too_short + triangulation_failed + projection_failed + poorly_conditioned + gated;
  }
  void Add(const MsckfCounters& o);
  /// One line "tracks=.. used=.. too_short=.. triangulation{reason=n ..} ..." for logs.
  std::string Summary() const;
};

}  // namespace tdvio
