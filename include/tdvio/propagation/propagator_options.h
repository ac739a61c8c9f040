// Options of the IMU propagation (Li & Mourikis 2014 sec. 4.2, 4.4; docs/math/propagation.md).
// YAML section `propagation:` of the estimator options (tdvio/filter/estimator_options.h).
#pragma once

#include <string>

#include "tdvio/core/options_table.h"

namespace tdvio {

/// How td evolves between frames (sec. 4.2): constant (eq. 12, t_d' = 0) or a random walk
/// (t_d' = n_d).
enum class TdModel { kConstant, kRandomWalk };
inline constexpr OptionChoice<TdModel> kTdModelChoices[] = {
    {TdModel::kConstant, "constant"}, {TdModel::kRandomWalk, "random_walk"}};
inline std::string TdModelName(TdModel m) { return ChoiceName(kTdModelChoices, m); }

struct PropagatorOptions {
  double gravity_mps2 = 9.81;       ///< g_G = (0, 0, -gravity)
  double max_imu_gap_s = 0.05;      ///< steps longer than this are reported as gaps
  /// Multiplies the white-noise densities of the IMU yaml (gyro and accelerometer; not the
  /// bias random walks). Datasheet or Allan-variance densities describe a sensor at rest;
  /// in motion, unmodelled scale-factor, misalignment and vibration errors add to them. The
  /// replay warns when the chi-square gate's rate says the model is too optimistic.
  double imu_noise_scale = 1.0;
  TdModel td_model = TdModel::kConstant;
  double td_random_walk_sigma = 0;  ///< [s/sqrt(s)], > 0 with kRandomWalk

  // Set by the Estimator from its mode, not read from YAML:
  /// First-estimate Jacobians in Propagate (ApplyFirstEstimates, imu_integrator.h): Phi's
  /// theta columns of p and v are evaluated at the IMU's first estimate (its value as last
  /// propagated, before any update since) instead of the current estimate, and the
  /// propagated value becomes the new first estimate. Keeps global position and yaw
  /// unobservable in the linearised MSCKF (msckf.use_fej). Off for map mode, where the known
  /// map makes them observable.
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

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("max_imu_gap_s", s.max_imu_gap_s, OptionRange::Positive(),
            "larger gaps between IMU samples are reported [s]");
    t.Field("gravity_mps2", s.gravity_mps2, OptionRange::Positive(),
            "g_G = (0, 0, -gravity_mps2) [m/s^2]");
    t.Field("imu_noise_scale", s.imu_noise_scale, OptionRange::Positive(),
            "multiplies the IMU yaml's white-noise densities (not the bias walks)");
    t.Choice("td_model", s.td_model, kTdModelChoices,
             "td between frames: constant (eq. 12) or random_walk");
    t.Field("td_random_walk_sigma", s.td_random_walk_sigma, OptionRange::NonNegative(),
            "td random-walk density [s/sqrt(s)], > 0 with td_model random_walk");
    t.Require(s.td_model != TdModel::kRandomWalk || s.td_random_walk_sigma > 0,
              "td_random_walk_sigma", "be > 0 with td_model random_walk");
  }
  /// "" when valid, else the reason (names the key).
  std::string validate() const;
};

}  // namespace tdvio
