// Is td identifiable from the recent motion? (Li & Mourikis 2014 sec. 6, Lemma 6.1.) The
// options of the identifiability monitor (YAML section `identifiability:` of the estimator
// options), its verdict and the segments of a run (docs/math/identifiability.md).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "tdvio/core/options_table.h"

namespace tdvio {

/// identifiable: the rotation excites td; weak: barely (the estimate moves slowly and may be
/// dragged by unmodelled errors); degenerate: the motion belongs to a family of eq. 49
/// (no rotation, constant rotational velocity, ...) for which td is not identifiable.
enum class Identifiability { kIdentifiable, kWeak, kDegenerate };
/// "identifiable" | "weak" | "degenerate".
const char* IdentifiabilityName(Identifiability status);

struct IdentifiabilityOptions {
  /// The sliding window of gyro data judged [s]; the first verdict comes once
  /// min_window_s of data exist (the window grows to window_s from there).
  double window_s = 3.0;
  double min_window_s = 1.0;
  /// The gyro rate is averaged over this before it is differentiated [s].
  double smoothing_s = 0.1;
  /// The excitation: in quadrature, (a) the part of the angular acceleration that no
  /// solution of eq. 49 (w_dot = k2 x w + k1) explains and (b) the rate of change of the
  /// specific force (constant specific force: the family of eq. 56 that matters), each in
  /// units of its noise level: below weak_snr degenerate, below identifiable_snr weak.
  double weak_snr = 2.0;
  double identifiable_snr = 4.0;
  /// The noise level of that angular acceleration is at least this [rad/s^2]: a gyro sees
  /// far smaller rotations than a camera can resolve, so below it the camera cannot tell
  /// the rotation that reveals td. Measured (3 s windows, docs/math/identifiability.md): a
  /// MAV parked with its rotors on 0.02, a hand-held board "at rest" 0.26, EuRoC V1_01's slow
  /// flight 0.4-0.75, a board waved for calibration 1.7-3 rad/s^2.
  double excitation_floor_rad_s2 = 0.1;
  /// The same for the rate of change of the specific force [m/s^3] (0.1 s means): a MAV
  /// parked with its rotors on 0.3-0.6, a hand-held board "at rest" 0.6-0.7, EuRoC V1_01's
  /// flight 1.4-2.7, the paper's sinusoidal map-mode trajectory ~4, a waved board 3-8.
  double translation_floor_mps3 = 0.8;
  /// Rotation about one axis (the camera-IMU rotation is then not observable): the smallest
  /// to largest singular value of the window's rates below this.
  double single_axis_ratio = 0.1;
  /// While the verdict is degenerate, hold td in the updates (a Schmidt-Kalman update: td
  /// and its variance stay, its correlations are kept right), so that errors the model
  /// lacks cannot drag an estimate the motion does not support. Off by default.
  bool hold_td_when_degenerate = false;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("window_s", s.window_s, OptionRange::Positive(), "window of gyro data judged [s]");
    t.Field("min_window_s", s.min_window_s, OptionRange::Positive(),
            "the first verdict once this much gyro data exists [s]");
    t.Field("smoothing_s", s.smoothing_s, OptionRange::Positive(),
            "the rate is averaged over this before it is differentiated [s]");
    t.Field("weak_snr", s.weak_snr, OptionRange::Positive(),
            "degenerate below this excitation (unexplained angular acceleration / its noise)");
    t.Field("identifiable_snr", s.identifiable_snr, OptionRange::Positive(),
            "weak below this excitation");
    t.Field("excitation_floor_rad_s2", s.excitation_floor_rad_s2, OptionRange::NonNegative(),
            "noise level of the angular acceleration at least this [rad/s^2]");
    t.Field("translation_floor_mps3", s.translation_floor_mps3, OptionRange::NonNegative(),
            "noise level of the specific force's rate of change at least this [m/s^3]");
    t.Field("single_axis_ratio", s.single_axis_ratio, OptionRange::Probability(),
            "rotation about one axis when the rates' singular values are below this ratio");
    t.Field("hold_td_when_degenerate", s.hold_td_when_degenerate, OptionRange::Any(),
            "hold td in the updates while the motion is degenerate for it");
    t.Require(s.weak_snr <= s.identifiable_snr, "weak_snr", "be <= identifiable_snr");
    t.Require(s.min_window_s <= s.window_s, "min_window_s", "be <= window_s");
  }
};

/// The verdict on one window.
struct IdentifiabilityVerdict {
  Identifiability status = Identifiability::kDegenerate;
  std::string reason;  ///< in words ("no rotation", "constant rotational velocity", ...)
  double excitation_snr = 0.0;  ///< the rotational and translational ones in quadrature
  /// What the filter itself learned on td over the window: 1 - (sigma_td now / sigma_td a
  /// window ago)^2, the fraction of td's variance removed (0: nothing learned, as when the
  /// motion is degenerate, or when td has long converged; nan before a window of estimates).
  double td_variance_reduction = std::nan("");
};

/// A stretch of constant verdict (times: IMU time) in a run.
struct IdentifiabilitySegment {
  int64_t start_t_ns = 0, end_t_ns = 0;
  Identifiability status = Identifiability::kDegenerate;
  std::string reason;
};

}  // namespace tdvio
