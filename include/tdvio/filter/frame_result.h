// The estimator's report on each frame, and its counters over a run.
#pragma once

#include <cstdint>
#include <string>

#include "tdvio/update/update_counters.h"

namespace tdvio {

enum class FrameStatus {
  kUpdated,         ///< propagated and updated with >= 1 observation
  kInitialized,     ///< this frame initialised the filter (no update with it)
  kNoUpdate,        ///< propagated, but no observation survived (see rejected counts)
  /// propagated; its observations are held for a later update that uses them together with
  /// the next frames' (the map mode's first window: update.first_window_s)
  kHeld,
  kNotInitialized,  ///< could not initialise yet (e.g. too few observations for PnP)
  kDeferred,        ///< waiting for IMU up to t_cam + td_hat; result comes later
  kDropped,         ///< not processed: out of order, behind the state, pending overflow,
                    ///< or an IMU gap over its interval (see message)
  kStopped,         ///< the filter has stopped (see Estimator::stop_reason())
};
std::string FrameStatusName(FrameStatus s);
/// The filter reached the frame's IMU time: initialised, updated, held or without update.
bool IsProcessed(FrameStatus s);

struct FrameResult {
  int64_t t_cam_ns = 0;        ///< frame stamp (camera clock)
  int64_t t_imu_ns = 0;        ///< IMU time it was processed at, t_cam + td_hat
  FrameStatus status = FrameStatus::kDropped;
  ObservationCounts observations;
  MsckfCounters msckf;         ///< MSCKF mode: the tracks that ended with this frame
  /// MSCKF mode: linearisations of this frame's update (1: plain EKF; more: iterated, or the
  /// linearity check of a large correction; 0: no update).
  int linearisations = 0;
  /// The frame's update would have broken the covariance (innovation covariance not positive
  /// definite, or P indefinite after it): rejected, the state unchanged (see message).
  bool update_rejected = false;
  /// Wall time of the mode's work on this frame (map: linearise + update; MSCKF: clone,
  /// tracks, update, marginalisation), excluding propagation. 0 when not processed.
  double update_wall_ms = 0.0;
  /// The same work's CPU time on the calling thread (CLOCK_THREAD_CPUTIME_ID): what one core
  /// spends, insensitive to other processes' load. 0 when not processed.
  double update_cpu_ms = 0.0;
  std::string message;         ///< why, for kDropped / kNotInitialized / kStopped
};

struct EstimatorCounters {
  int64_t imu_accepted = 0;
  int64_t imu_rejected_out_of_order = 0;  ///< t_ns <= previous sample's
  int64_t imu_rejected_non_finite = 0;
  int64_t imu_gaps = 0;                   ///< accepted samples > max_imu_gap_s after the previous
  int64_t frames_received = 0;
  int64_t frames_used = 0;                ///< kUpdated
  int64_t frames_no_update = 0;
  int64_t frames_held = 0;                ///< kHeld (their observations used later)
  int64_t updates_rejected = 0;           ///< FrameResult::update_rejected
  int64_t frames_dropped = 0;
  int64_t frames_not_initialized = 0;
  ObservationCounts observations;
  MsckfCounters msckf;                    ///< MSCKF mode: track totals
};

}  // namespace tdvio
