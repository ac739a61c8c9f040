// LcmNode: the live node of tdvio over LCM, a thin producer/consumer on the streaming
// estimator (tdvio/pipeline/streaming_estimator.h), with no estimator logic of its own:
//   in:  IMU samples, images or pre-tracked features (lcm/*.lcm, checked decoding:
//        lcm/messages.h; a bad message is counted by cause and skipped),
//   out: the camera-rate estimate of every frame, the IMU-rate state after every accepted
//        IMU sample, and a status message every status_period_s.
//
// Threads: Run() is the handler thread (the caller's): it handles the LCM messages one at a
// time, feeds the estimator, and publishes everything; the estimator's own filter and
// front-end threads do the work. No other thread; nothing detached.
//
// Shutdown: when `stop_requested` returns true, Run() stops taking input, lets the estimator
// finish what is queued (StopMode::kDrain), publishes the last outputs and a final status,
// and flushes (lcm/flush.h: a marker on a private channel, waited for until it comes back
// through the provider, at most flush_timeout_s) before its lcm_t is destroyed.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "lcm/messages.h"
#include "lcm/node_options.h"
#include "tdvio/pipeline/streaming_estimator.h"

namespace tdvio {

/// What the node itself counted (the estimator's counters are in its StreamingStatus).
struct LcmNodeCounters {
  int64_t imu_received = 0, images_received = 0, features_received = 0;
  DecodeCounters decode;  ///< messages skipped by decoding, by cause (all input channels)
  int64_t estimates_published = 0;  ///< estimate_t messages (one per camera-rate output)
  int64_t imu_rate_published = 0;   ///< imu_rate_t messages (one per accepted IMU sample)
  int64_t imu_rate_valid = 0;       ///< of those, with a valid state
  int64_t status_published = 0;
  int64_t publish_failures = 0;     ///< lcm publish() returned an error
  /// Largest wall-clock gap between two consecutive IMU-rate messages [ms].
  double imu_rate_max_gap_ms = 0;
  /// The shutdown flush: the marker came back (false: timed out, or not yet flushed).
  bool flushed = false;
  double flush_ms = 0;
  int64_t lcm_errors = 0;  ///< handleTimeout() failed (the provider lost its connection)
};

class LcmNode {
 public:
  /// Opens LCM at `url` (InputError naming it when LCM cannot be created). `estimator`:
  /// configured (landmarks, front end, init), not running; the node starts and stops it and
  /// must not outlive it.
  LcmNode(const std::string& url, const LcmNodeOptions& options, StreamingEstimator* estimator);
  ~LcmNode();
  LcmNode(const LcmNode&) = delete;
  LcmNode& operator=(const LcmNode&) = delete;

  /// Subscribes, starts the estimator and handles messages on the calling thread until
  /// stop_requested() (polled every few ms) returns true; then the shutdown above.
  /// `on_ready` is called once subscribed and started.
  void Run(const std::function<bool()>& stop_requested,
           const std::function<void()>& on_ready = {});

  /// The node's LCM instance, for an in-process producer on memq:// (memq delivers only
  /// within one lcm_t): publish from the thread of Run() (in on_ready, say).
  lcm::LCM& lcm() { return lcm_; }

  /// From the thread of Run() (its callbacks), or after Run() returned.
  const LcmNodeCounters& counters() const { return counters_; }
  /// The status message of now (as published).
  status_t StatusMessage() const;

 private:
  void OnImu(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void OnImage(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void OnFeatures(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  void PublishOutputs();
  void PublishStatus();
  template <class Msg>
  void Publish(const std::string& channel, const Msg& msg);
  void Flush();

  using Clock = std::chrono::steady_clock;
  LcmNodeOptions options_;
  StreamingEstimator* estimator_;
  lcm::LCM lcm_;
  std::string flush_channel_;
  LcmNodeCounters counters_;
  Clock::time_point last_imu_rate_{};
  bool have_imu_rate_ = false;
};

}  // namespace tdvio
