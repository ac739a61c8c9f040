// The streaming estimator's input queues (tdvio/pipeline/streaming_estimator.h): a bounded
// IMU queue whose producers block while it is full, and a bounded frame queue that drops its
// oldest frame when full (or blocks, FramePolicy::kBlock). Inputs are checked here, on the
// producer's thread, before they are queued (order within their stream, duplicate stamps,
// non-finite values) and counted by cause. The one consumer (the filter thread) takes them in
// stamp order: a frame is handed out once the IMU received has reached its stamp t_cam (or the
// input has ended), after the IMU samples stamped at or before it, which is the order of the
// deterministic replay; IMU samples more than `lead_ns` beyond the newest frame's stamp are
// held back (the Estimator keeps a bounded IMU history before it is initialised, which an IMU
// stream far ahead of the frames would outrun), unless the IMU queue is full (a camera that
// stopped must not stop the IMU). Thread-safe; the threads belong to the StreamingEstimator.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <vector>

#include "tdvio/core/types.h"
#include "tdvio/pipeline/streaming_estimator.h"

namespace tdvio {

using StreamClock = std::chrono::steady_clock;

struct TimedImu {
  ImuSample sample;
  StreamClock::time_point arrival;
};
struct TimedFrame {
  CameraFrame frame;
  StreamClock::time_point arrival;
};

enum class InputVerdict { kAccepted, kOutOfOrder, kDuplicate, kNonFinite, kNotRunning };

/// The inbox's part of StreamingStatus (its fields of the same names).
struct InboxCounters {
  int64_t imu_accepted = 0, frames_accepted = 0;
  int64_t imu_rejected_out_of_order = 0, imu_rejected_duplicate = 0;
  int64_t imu_rejected_non_finite = 0, imu_rejected_not_running = 0;
  int64_t frames_rejected_out_of_order = 0, frames_rejected_duplicate = 0;
  int64_t frames_rejected_non_finite = 0, frames_rejected_not_running = 0;
  int64_t imu_gaps = 0;
  int64_t frames_dropped_queue_full = 0;
  int64_t imu_discarded_on_stop = 0, frames_discarded_on_stop = 0;
  std::size_t imu_depth = 0, frame_depth = 0;
};

class StreamInbox {
 public:
  /// Capacities >= 1 (0 is taken as 1); gap_ns: the IMU gap that is counted; lead_ns: how far
  /// the IMU handed out may run ahead of the newest frame's stamp.
  StreamInbox(std::size_t imu_capacity, std::size_t frame_capacity, FramePolicy policy,
              int64_t gap_ns, int64_t lead_ns);

  /// Starts taking inputs (the stamps of the previous stretch are kept: order is checked
  /// across a Close() and Open()).
  void Open();
  /// No more inputs: producers waiting for room return kNotRunning. discard: what is queued
  /// is thrown away (counted); else the consumer takes it, frames no longer waiting for IMU.
  void Close(bool discard);
  /// The IMU stream has ended (a draining stop): IMU samples are refused (not running), every
  /// IMU sample queued may go and every frame is ready; frames are still taken until Close().
  void EndImu();
  /// Closed, empty, stamps and counters forgotten.
  void Clear();

  /// Blocks while the IMU queue is full (and open).
  InputVerdict PushImu(const ImuSample& sample, StreamClock::time_point arrival);
  /// Drops the oldest queued frame when full (kDropOldest), or blocks (kBlock).
  InputVerdict PushFrame(CameraFrame frame, StreamClock::time_point arrival);

  /// What the consumer feeds next, in stamp order: the IMU samples up to the first frame and
  /// that frame when it is ready, else the IMU samples not held back. end: closed and empty.
  struct Batch {
    std::vector<TimedImu> imu;
    std::optional<TimedFrame> frame;
    bool end = false;
  };
  /// Blocks until there is a batch or the end.
  Batch Take();

  InboxCounters counters() const;

 private:
  // mutex_ held:
  bool HeadFrameReady() const;
  bool ImuToHandOut() const;  // the oldest IMU sample may go (not held back)

  const std::size_t imu_capacity_, frame_capacity_;
  const FramePolicy policy_;
  const int64_t gap_ns_, lead_ns_;
  mutable std::mutex mutex_;
  std::condition_variable work_, room_;
  std::deque<TimedImu> imu_;
  std::deque<TimedFrame> frames_;
  bool open_ = false;
  bool imu_ended_ = false;
  bool have_imu_ = false, have_frame_ = false;
  int64_t last_imu_t_ns_ = 0, last_frame_t_ns_ = 0;
  InboxCounters c_;
};

}  // namespace tdvio
