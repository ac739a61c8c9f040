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
#include "tdvio/filter/estimator_options.h"
#include "tdvio/propagation/imu_buffer.h"
#include "tdvio/propagation/imu_integrator.h"
#include "tdvio/state/state.h"

namespace tdvio {

struct PropagatorOptions {
  double gravity_mps2 = 9.81;       ///< g_G = (0, 0, -gravity)
  double max_imu_gap_s = 0.05;      ///< steps longer than this are reported as gaps
  TdModel td_model = TdModel::kConstant;
  double td_random_walk_sigma = 0;  ///< [s/sqrt(s)]
  /// First-estimate Jacobians in Propagate (ApplyFirstEstimates, imu_integrator.h): Phi's
  /// theta columns of p and v are evaluated at the IMU's first estimate (its value as last
  /// propagated, before any update since) instead of the current estimate, and the
  /// propagated value becomes the new first estimate. Keeps global position and yaw
  /// unobservable in the linearised MSCKF (pair with MsckfOptions::use_fej). Off for map
  /// mode, where the known map makes them observable.
  bool use_fej = false;
  /// With use_fej: the observability-constrained Phi (ApplyFirstEstimates
  /// observability_constrained; Hesch et al. 2014): Phi at the current estimate, minimally
  /// changed so that it maps the gauge at the IMU's first estimate onto the gauge at the
  /// propagated value. Full FEJ evaluates the whole theta blocks at the stale first
  /// estimate. On lm-loop with OC updates (perfect IMU, 1 px, 60 s, seeds 1-3): position NEES
  /// 21 / 3.1 / 46 with full FEJ, 1.03 / 1.63 / 4.30 with this; Li & Mourikis Table 3
  /// (50 trials, both on) T_C_I NEES 181 with the earlier yaw-column-only constraint, 37
  /// with this (docs/math/msckf.md, "Observability-constrained propagation").
  bool oc_phi = true;
  std::string validate() const;
};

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

  const PropagatorOptions& options() const { return options_; }
  Eigen::Vector3d gravity_G() const { return Eigen::Vector3d(0, 0, -options_.gravity_mps2); }

 private:
  PropagatorOptions options_;
  ImuNoise noise_;
};

}  // namespace tdvio
