// The streaming estimator's IMU-rate output (Li & Mourikis sec. 4.4: the state is available
// at IMU rate): the latest filtered IMU state (the base, set by the filter thread after each
// camera-rate estimate) propagated, value only with the biases held, along the IMU samples
// received since (Propagator::PredictValue), one step per sample on the thread that adds it.
// IMU stamps are used as they are: td shifts camera stamps only. Thread-safe.
#pragma once

#include <cstdint>
#include <mutex>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/pipeline/streaming_estimator.h"
#include "tdvio/propagation/propagator_options.h"
#include "propagation/imu_buffer.h"
#include "propagation/propagator.h"
#include "state/imu_state.h"

namespace tdvio {

class ImuRatePredictor {
 public:
  ImuRatePredictor(const PropagatorOptions& options, const ImuNoise& noise, double horizon_s);

  /// One IMU sample (after the previous; others are ignored). Returns true when it produced
  /// a valid IMU-rate state, which it then also writes to `state` (when given).
  bool AddImu(const ImuSample& sample, ImuRateState* state = nullptr);
  /// A new filtered state (its IMU part and time); the IMU-rate state is re-propagated from
  /// it to the newest sample.
  void SetBase(const EstimateSnapshot& estimate);
  ImuRateState Latest() const;
  void Clear();

 private:
  // Moves the state to the newest sample when the horizon allows (mutex_ held).
  bool Advance();

  const Propagator propagator_;
  const int64_t horizon_ns_;
  mutable std::mutex mutex_;
  ImuBuffer buffer_;
  bool have_base_ = false;
  int64_t base_t_ns_ = 0;
  ImuStateValue x_;     // the state at t_x_ns_
  int64_t t_x_ns_ = 0;
  ImuRateState latest_;
};

}  // namespace tdvio
