// The filter's health from what it sees (docs/math/health.md): the chi-square gate's
// statistics over a sliding window, the time since the last update while observations
// arrive (refused, or pure EKF-SLAM tracks that end too short to use), and the state's own
// sanity (td range, velocity sigma, a finite covariance). No ground truth. One Estimator
// owns one.
#pragma once

#include <cstdint>
#include <deque>
#include <string>

#include "tdvio/filter/frame_result.h"
#include "tdvio/filter/health.h"

namespace tdvio {

class HealthMonitor {
 public:
  explicit HealthMonitor(const HealthOptions& options) : options_(options) {}

  /// One processed frame of an initialised filter at IMU time t_ns, with what the
  /// estimate looks like then. Returns "" while healthy, else the reason of a loss (declared
  /// once; the monitor then waits for Reset()).
  std::string AddFrame(int64_t t_ns, const FrameResult& result, double td_s,
                       double max_velocity_sigma_mps, bool covariance_finite);
  /// After a (re-)initialisation: the statistics start again.
  void Reset();
  /// Items gated and tested over the window (for messages and tests).
  int64_t window_gated() const { return gated_; }
  int64_t window_tested() const { return tested_; }

 private:
  struct Entry {
    int64_t t_ns;
    int64_t tested;
    int64_t gated;
  };
  HealthOptions options_;
  std::deque<Entry> window_;
  int64_t tested_ = 0, gated_ = 0;
  bool have_update_ = false;       ///< an update since Reset
  int64_t last_update_t_ns_ = 0;
  int64_t first_t_ns_ = -1;        ///< first frame since Reset
  int64_t refused_since_update_ = 0;  ///< items the estimate refused since the last update
  int64_t ended_before_init_since_update_ = 0;  ///< pure EKF-SLAM tracks too short, since
  bool declared_ = false;
};

}  // namespace tdvio
