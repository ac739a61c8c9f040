// The identifiability monitor (docs/math/identifiability.md): over a sliding window of IMU
// data, how much of the angular acceleration no solution of Li & Mourikis eq. 49
// (w_dot = k2 x w + k1, Lemma 6.1) explains, and how much the specific force changes (its
// constant case is the practically important family of eq. 56, Lemma 6.2), each against
// its noise level; and whether the rotation is about a single axis. No filter state, no
// ground truth. One Estimator owns one.
#pragma once

#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "tdvio/filter/identifiability.h"

namespace tdvio {

struct MotionSample {
  int64_t t_ns;
  Eigen::Vector3d w_rad_s;  ///< gyro rate
  Eigen::Vector3d f_mps2;   ///< specific force
};

/// The verdict on a window of IMU samples (in time order) for a gyro and an accelerometer
/// of white-noise densities gyro_noise_density [rad/s/sqrt(Hz)] and accel_noise_density
/// [m/s^2/sqrt(Hz)]. Fewer than 6 smoothed samples: degenerate ("too little data").
IdentifiabilityVerdict JudgeIdentifiability(const std::vector<MotionSample>& window,
                                            const IdentifiabilityOptions& options,
                                            double gyro_noise_density, double accel_noise_density);

class IdentifiabilityMonitor {
 public:
  IdentifiabilityMonitor(const IdentifiabilityOptions& options, double gyro_noise_density,
                         double accel_noise_density);

  /// Samples in time order (others are ignored); the window keeps the last window_s.
  void AddImu(int64_t t_ns, const Eigen::Vector3d& w_rad_s, const Eigen::Vector3d& f_mps2);
  /// The filter's td sigma after a processed frame at IMU time t_ns (for
  /// IdentifiabilityVerdict::td_variance_reduction).
  void AddTdSigma(int64_t t_ns, double sigma_td_s);
  /// Judges the window ending at the newest sample once it spans min_window_s, and extends or
  /// starts the current segment. Returns whether a verdict exists yet.
  bool Update();
  bool has_verdict() const { return !segments_.empty(); }
  const IdentifiabilityVerdict& current() const { return current_; }
  const std::vector<IdentifiabilitySegment>& segments() const { return segments_; }

 private:
  IdentifiabilityOptions options_;
  double gyro_noise_density_, accel_noise_density_;
  std::deque<MotionSample> window_;
  std::deque<std::pair<int64_t, double>> td_sigma_;  ///< (t_ns, sigma) over the window
  IdentifiabilityVerdict current_;
  std::vector<IdentifiabilitySegment> segments_;
};

}  // namespace tdvio
