// Time-ordered buffer of IMU samples with linear interpolation at any covered time
// (Li & Mourikis sec. 4.4: the IMU "measurement" at t_cam + td_hat is interpolated).
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "tdvio/core/types.h"

namespace tdvio {

enum class ImuAddResult { kAccepted, kOutOfOrder, kNonFinite };

class ImuBuffer {
 public:
  /// Appends a sample; rejects (and leaves the buffer unchanged) a non-finite sample or one
  /// whose t_ns is not strictly after the newest.
  ImuAddResult Add(const ImuSample& sample);

  bool empty() const { return samples_.empty(); }
  size_t size() const { return samples_.size(); }
  int64_t oldest_t_ns() const { return samples_.front().t_ns; }
  int64_t newest_t_ns() const { return samples_.back().t_ns; }
  const std::deque<ImuSample>& samples() const { return samples_; }

  /// True if oldest <= t_ns <= newest.
  bool Covers(int64_t t_ns) const;
  /// Linear interpolation of rate and specific force at t_ns; requires Covers(t_ns).
  ImuSample Interpolate(int64_t t_ns) const;
  /// Samples for integrating over [t0, t1] (t0 < t1, both covered): the interpolated sample
  /// at t0, every sample strictly inside, the interpolated sample at t1.
  std::vector<ImuSample> Between(int64_t t0_ns, int64_t t1_ns) const;
  /// The longest time between consecutive samples over [t0_ns, t1_ns] (including the step
  /// into t0 and out of t1) [s]; 0 when fewer than two samples reach it.
  double MaxGapS(int64_t t0_ns, int64_t t1_ns) const;
  /// Drops samples older than the last one at or before t_ns (keeps what Between needs).
  void PruneBefore(int64_t t_ns);

 private:
  std::deque<ImuSample> samples_;
};

/// Linear interpolation of two samples at t_ns (a.t_ns <= t_ns <= b.t_ns, a.t_ns < b.t_ns).
ImuSample InterpolateImu(const ImuSample& a, const ImuSample& b, int64_t t_ns);

}  // namespace tdvio
