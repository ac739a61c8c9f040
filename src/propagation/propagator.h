// Propagates the filter state and covariance to any IMU time (Li & Mourikis sec. 4.2,
// 4.4), in particular to t_cam + td_hat between two IMU samples, using linearly
// interpolated samples at both ends. Per step: imu_integrator.h. The per-step Phi_I and
// Qd are composed over the interval and applied once (eq. 19-20); a random-walk td adds
// sigma^2 dt to its variance (sec. 4.2). Derivation: docs/math/propagation.md.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/propagation/propagator_options.h"
#include "propagation/imu_buffer.h"
#include "propagation/imu_integrator.h"
#include "state/state.h"

namespace tdvio {

struct PropagationResult {
  bool ok = false;                ///< false: not covered by the buffer or target in the past
  int64_t t_ns = 0;               ///< time reached
  int steps = 0;
  int gaps = 0;                   ///< steps with dt > max_imu_gap_s (propagated anyway)
  double max_step_s = 0;
  Eigen::Vector3d w_I_rad_s = Eigen::Vector3d::Zero();  ///< bias-corrected rate at t_ns (eq. 26)
  Eigen::Vector3d a_I_mps2 = Eigen::Vector3d::Zero();   ///< bias-corrected specific force at t_ns
  std::string message;            ///< why !ok, or the gaps
};

class Propagator {
 public:
  Propagator(const PropagatorOptions& options, const ImuNoise& noise);

  /// Propagates state (value and covariance) from state->t_ns() to t_ns. Requires the
  /// buffer to cover [state->t_ns(), t_ns]; t_ns == state->t_ns() is a no-op that still
  /// returns the rate. Never leaves a non-finite state: on failure nothing changes.
  /// With options().use_fej, Phi uses the IMU first estimate (see PropagatorOptions) and
  /// the IMU's first estimate is set to the propagated value.
  PropagationResult Propagate(const ImuBuffer& buffer, int64_t t_ns, State* state) const;

  /// Value only (no covariance): x at t1_ns from x0 at t0_ns; optionally the composed Phi.
  PropagationResult PredictValue(const ImuBuffer& buffer, const ImuStateValue& x0,
                                 int64_t t0_ns, int64_t t1_ns, ImuStateValue* x1,
                                 Matrix15d* Phi = nullptr, Matrix15d* Qd = nullptr) const;

  /// The IMU state x0 at t0_ns moved to t1_ns along the IMU data, forward (as PredictValue)
  /// or backward (the same steps with dt < 0), with Phi = d x1 / d x0 in the error
  /// convention; no noise. For a measurement taken at t_cam + td_i while the state stays
  /// at t_cam + td_0 (the map mode's iterated update). The buffer must cover both times.
  PropagationResult ShiftValue(const ImuBuffer& buffer, const ImuStateValue& x0, int64_t t0_ns,
                               int64_t t1_ns, ImuStateValue* x1, Matrix15d* Phi = nullptr) const;

  const PropagatorOptions& options() const { return options_; }
  Eigen::Vector3d gravity_G() const { return Eigen::Vector3d(0, 0, -options_.gravity_mps2); }

 private:
  PropagatorOptions options_;
  ImuNoise noise_;
};

}  // namespace tdvio
