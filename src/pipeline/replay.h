// Deterministic replay of a dataset through the Estimator (the path the threaded pipeline
// of Li & Mourikis sec. 4.4 will wrap): IMU samples and camera frames are fed in stamp
// order from one thread; the estimator defers each frame until the IMU covers
// t_cam + td_hat. Records the estimate after every processed frame. The per-frame
// preparation (the image front end) may run ahead on a worker thread
// (ReplayOptions::prepare_ahead) without changing any result.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/filter/estimator.h"
#include "tdvio/io/dataset.h"

namespace tdvio {

/// The estimate after one processed frame.
struct ReplayRecord {
  int64_t t_cam_ns = 0;  ///< frame stamp
  FrameStatus status = FrameStatus::kDropped;
  EstimateSnapshot estimate;  ///< at IMU time estimate.t_ns = t_cam + td_hat
  /// The identifiability verdict when the frame was processed (Estimator::identifiability).
  Identifiability identifiability = Identifiability::kDegenerate;
};

struct ReplayResult {
  std::vector<ReplayRecord> records;  ///< processed frames once initialised, in order
  std::vector<FrameResult> frames;    ///< every frame's result, in order
  EstimatorCounters counters;
  int64_t frames_dropped_by_frontend = 0;  ///< prepare_frame refused them (see messages)
  bool stopped = false;
  std::string stop_reason;
  FilterHealth health;  ///< the filter's own verdict at the end (Estimator::health())
  /// Whether the motion revealed td, by segment (Estimator::identifiability_segments()).
  std::vector<IdentifiabilitySegment> identifiability;
  /// IdentifiabilityVerdict::td_variance_reduction at the end (nan: not known).
  double identifiability_td_variance_reduction = std::nan("");
  int64_t t0_ns = 0;    ///< the first IMU sample's stamp: times in messages are from here
  double wall_s = 0;  ///< estimator time (excludes reading the dataset)
  double data_s = 0;  ///< span covered by both the IMU and the frames
  /// The gates' probabilities the run used (map observations; MSCKF tracks), for
  /// RunWarnings: a consistent filter gates about (1 - p) of good measurements.
  double gating_probability = 0;
  double msckf_gating_probability = 0;
  /// Histogram of drop/not-initialised messages by kind (numbers shown as '#') -> count.
  std::vector<std::pair<std::string, int64_t>> frame_messages;
  /// The SLAM landmarks in the state at the end (mode slam; Estimator::landmarks()).
  std::vector<LandmarkEstimate> landmarks;
};

struct ReplayOptions {
  /// Called after every frame result (processed, dropped...) with (frames done, total).
  std::function<void(int64_t, int64_t)> on_progress;
  /// Called after every processed frame of an initialised filter (evaluation hooks).
  std::function<void(const FrameResult&, const Estimator&)> on_processed;
  /// Called on each frame before the estimator sees it (e.g. the image front end fills
  /// its features). Returning false drops the frame with the reason in *why.
  std::function<bool(CameraFrame* frame, std::string* why)> prepare_frame;
  /// 0: prepare_frame runs in the replay's thread, just before its frame. N > 0: it runs
  /// on a worker thread (frame_preparer.h) up to N frames ahead of the estimator, so the
  /// front end overlaps the filter. The results are the same frame for frame, provided
  /// prepare_frame depends only on the frames (it must not read the estimator).
  int prepare_ahead = 0;
  /// Frames and IMU samples after this IMU time are not fed (0 = all).
  int64_t end_t_ns = 0;
};

/// A frame message's kind: numbers (stamps, counts) replaced by '#', so that the summary's
/// histogram (ReplayResult::frame_messages) groups "frame IMU time 123 is before 456" with
/// its siblings.
std::string FrameMessageKind(const std::string& message);

/// Feeds `dataset` into `estimator` (already configured: landmarks, init). Stops early
/// when the estimator stops (the result says why); nothing recorded before is lost.
ReplayResult RunReplay(const Dataset& dataset, Estimator* estimator,
                       const ReplayOptions& options = {});

/// "" for a healthy run, else what went wrong and what to try: a filter that stopped, one
/// whose health monitor declared it lost without a recovery since (tdvio/filter/health.h),
/// or one that lost track (most frames after initialisation without any usable update, the
/// mark of a time offset or extrinsics too far from the initial guess).
std::string DiagnoseRun(const ReplayResult& result);

/// Signs of an inconsistent filter in a run that did finish: losses it recovered from; far more measurements failing
/// the chi-square gate than its probability implies (an optimistic noise model: IMU noise
/// densities of a sensor at rest, a pixel sigma below the detector's real error), or many
/// frames without an update. Each warning says what was seen and what to try; empty when
/// none applies.
std::vector<std::string> RunWarnings(const ReplayResult& result);

}  // namespace tdvio
