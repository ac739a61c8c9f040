// The bootstrap of the filter from TD-ICP (issue #14): TD-ICP on the first window of the
// recording with enough rotation; the filter then starts from its td and camera-IMU
// rotation, with priors from TD-ICP's sigmas inflated by a stated factor (and floored, more
// for the tracks source), and replays from the beginning. When TD-ICP cannot answer in any window the result says why
// and the configured guess stands. Used by tdvio_replay --bootstrap tdicp.
#pragma once

#include <string>

#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/core/calibration.h"
#include "tdvio/core/constants.h"
#include "tdvio/core/dataset.h"
#include "tdvio/core/options_table.h"
#include "tdvio/filter/estimator_options.h"

namespace tdvio {

struct TdIcpBootstrapOptions {
  double window_s = 20.0;        ///< length of a TD-ICP window
  double step_s = 5.0;           ///< windows start at 0, step_s, 2 step_s, ...
  /// The filter's priors: sigma = max(prior_inflation x TD-ICP's sigma, floor). TD-ICP's
  /// sigmas are those of white noise and miss its correlated errors (docs/math/tdicp.md).
  double prior_inflation = 3.0;
  double min_td_sigma_s = 1.0e-3;
  double min_rotation_sigma_rad = 0.5 * kPi / 180.0;
  /// The floors for the tracks source, whose chained curve has larger correlated errors
  /// than the board's (docs/RESULTS.md sec. 10: 1-3 ms and 0.4-3 deg on the simulated
  /// corridor, 8-17 ms and 2-3 deg on the real EuRoC V1_01 tracks, against sigmas of 0.2-2 ms).
  double tracks_min_td_sigma_s = 10.0e-3;
  double tracks_min_rotation_sigma_rad = 3.0 * kPi / 180.0;
  TdIcpCalibrationOptions calibration;  ///< start_s / duration_s set per window

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("window_s", s.window_s, OptionRange::Positive(), "TD-ICP window [s]");
    t.Field("step_s", s.step_s, OptionRange::Positive(), "window start step [s]");
    t.Field("prior_inflation", s.prior_inflation, OptionRange::AtLeast(1.0),
            "filter prior sigma = this x TD-ICP's sigma");
    t.Field("min_td_sigma_s", s.min_td_sigma_s, OptionRange::Positive(), "floor of the td prior [s]");
    t.Angle("min_rotation_sigma_deg", s.min_rotation_sigma_rad, OptionRange::Positive(),
            "floor of the rotation prior per axis [deg]");
    t.Field("tracks_min_td_sigma_s", s.tracks_min_td_sigma_s, OptionRange::Positive(),
            "floor of the td prior, tracks source [s]");
    t.Angle("tracks_min_rotation_sigma_deg", s.tracks_min_rotation_sigma_rad, OptionRange::Positive(),
            "floor of the rotation prior per axis, tracks source [deg]");
    t.Section("calibration", s.calibration);
  }
  std::string validate() const;  ///< "" when valid, else the reason
};

struct TdIcpBootstrap {
  bool ok = false;
  std::string message;           ///< which window was used, or why none could be
  TdIcpCalibration calibration;  ///< of the window used (or the last one tried)
  CameraImuCalibration seeded;   ///< the filter's start: TD-ICP's td and rotation (or initial)
  double td_prior_sigma_s = 0;
  double rotation_prior_sigma_rad = 0;  ///< per axis
  int windows_tried = 0;
  double wall_s = 0;             ///< all windows tried
};

TdIcpBootstrap BootstrapTdIcp(const Dataset& dataset, const CameraImuCalibration& initial,
                              double gyro_noise_density_rad_s_sqrt_hz,
                              const TdIcpBootstrapOptions& options);

/// The camera source for the filter's mode (map: the board; msckf and slam: the feature
/// tracks) and, for the tracks, the filter's pixel sigma (update.pixel_sigma_px).
void SetBootstrapSourceFor(const EstimatorOptions& options, TdIcpBootstrapOptions* bootstrap);

/// The filter's start from a bootstrap that answered: *calib = its td and rotation, and
/// options->prior's td and extrinsic rotation sigmas = its priors. Nothing when !b.ok.
/// Throws InputError when the options are then invalid.
void ApplyTdIcpBootstrap(const TdIcpBootstrap& b, CameraImuCalibration* calib,
                         EstimatorOptions* options);

}  // namespace tdvio
