// The filter's own verdict on whether it is still tracking (no ground truth needed): the
// options of the health monitor (YAML section `health:` of the estimator options) and its
// report. A filter that has diverged or is locked out says so (FilterHealth::lost, with the
// reason in words) and, with health.recover, re-initialises its pose and velocity while it
// keeps the calibration it has learned (docs/math/health.md).
#pragma once

#include <cstdint>
#include <string>

#include "tdvio/core/options_table.h"

namespace tdvio {

struct HealthOptions {
  /// The window of the gate statistics [s].
  double window_s = 2.0;
  /// Diverging: over the window (once a whole window has passed since the (re-)
  /// initialisation), more than this fraction of the gated items (map: observations;
  /// MSCKF: tracks) failed the chi-square gate, which a consistent filter fails with
  /// probability 1 - gating_probability (1-5%), and a filter converging from its prior in
  /// its first windows up to ~50% (MSCKF on qs-vio at a 30-100 ms td error, measured).
  double max_gated_fraction = 0.6;
  /// ... counted only over at least this many gated items.
  int min_gated_items = 20;
  /// Locked out: no update for this long [s] while the estimate refuses what arrives (at
  /// least min_gated_items gated or behind the camera since the last update). Tracks an
  /// MSCKF cannot use at rest (too short, no parallax) do not count.
  double lockout_s = 2.0;
  /// Starved (pure EKF-SLAM): no update for this long [s] while the tracks end before they
  /// span the frames a landmark needs (at least min_gated_items of them). Not a divergence:
  /// the filter is not re-initialised (that cannot bring measurements back), and the loss is
  /// over at its next update.
  double starved_s = 5.0;
  /// Diverged: |td| beyond this [s] or a velocity sigma beyond max_velocity_sigma_mps, or a
  /// non-finite covariance.
  double max_abs_td_s = 1.0;
  double max_velocity_sigma_mps = 10.0;
  /// An IMU gap longer than this is not propagated through: the filter re-initialises after
  /// it (with recover) or stops tracking [s].
  double max_imu_gap_s = 0.5;
  /// On a loss (or such an IMU gap), re-initialise the pose and velocity (map mode: PnP on
  /// the landmarks; MSCKF: the IMU state with the initial prior) and keep the calibration
  /// (extrinsics, td, board tilt) with its covariance.
  bool recover = true;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("window_s", s.window_s, OptionRange::Positive(), "window of the gate statistics [s]");
    t.Field("max_gated_fraction", s.max_gated_fraction, OptionRange::Probability(),
            "diverging when more than this fraction of the gated items failed over the window");
    t.Field("min_gated_items", s.min_gated_items, OptionRange::AtLeast(1),
            "... over at least this many items");
    t.Field("lockout_s", s.lockout_s, OptionRange::Positive(),
            "locked out after this long without an update while observations are refused [s]");
    t.Field("starved_s", s.starved_s, OptionRange::Positive(),
            "starved after this long without an update while tracks end too short [s]");
    t.Field("max_abs_td_s", s.max_abs_td_s, OptionRange::Positive(),
            "diverged when |td| exceeds this [s]");
    t.Field("max_velocity_sigma_mps", s.max_velocity_sigma_mps, OptionRange::Positive(),
            "diverged when a velocity sigma exceeds this [m/s]");
    t.Field("max_imu_gap_s", s.max_imu_gap_s, OptionRange::Positive(),
            "longer IMU gaps are not propagated through: re-initialise after them [s]");
    t.Field("recover", s.recover, OptionRange::Any(),
            "on a loss, re-initialise pose and velocity and keep the calibration");
  }
};

/// A starvation's reason (FilterHealth::reason) begins with this word: not a divergence, so
/// the filter is not re-initialised and the loss ends at the next update.
inline constexpr char kStarvedReason[] = "starved";
inline bool IsStarvedReason(const std::string& reason) { return reason.rfind(kStarvedReason, 0) == 0; }

/// The health monitor's report (Estimator::health()).
struct FilterHealth {
  bool lost = false;            ///< diverged, locked out or starved, and not yet recovered
  std::string reason;           ///< why, in words, when lost (else the last loss's reason)
  int64_t lost_t_ns = 0;        ///< IMU time of the (last) loss
  int64_t first_lost_t_ns = 0;  ///< IMU time of the first loss (0: never)
  int losses = 0;               ///< losses declared (including IMU gaps that forced a restart)
  int recoveries = 0;           ///< re-initialisations done after a loss (and starvations
                                ///< ended by an update)
};

}  // namespace tdvio
