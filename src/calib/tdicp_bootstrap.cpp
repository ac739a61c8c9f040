#include "tdvio/calib/tdicp_bootstrap.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "tdvio/core/error.h"
#include "core/option_check.h"

namespace tdvio {

std::string TdIcpBootstrapOptions::validate() const { return CheckOptions(*this, "bootstrap"); }

TdIcpBootstrap BootstrapTdIcp(const Dataset& dataset, const CameraImuCalibration& initial,
                              double gyro_noise_density_rad_s_sqrt_hz,
                              const TdIcpBootstrapOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("TD-ICP bootstrap options: " + why);
  const auto t0 = std::chrono::steady_clock::now();
  TdIcpBootstrap b;
  b.seeded = initial;
  if (dataset.frames.empty()) {
    b.message = "TD-ICP bootstrap: no frames; the filter starts from the configured guess";
    return b;
  }
  const double span_s =
      1e-9 * static_cast<double>(dataset.frames.back().t_ns - dataset.frames.front().t_ns);
  std::string reasons;
  for (double start = 0.0; start == 0.0 || start + 0.5 * options.window_s <= span_s;
       start += options.step_s) {
    TdIcpCalibrationOptions o = options.calibration;
    o.start_s = start;
    o.duration_s = options.window_s;
    b.calibration = CalibrateTdIcp(dataset, initial, gyro_noise_density_rad_s_sqrt_hz, o);
    ++b.windows_tried;
    std::ostringstream w;
    w << "[" << start << ", " << start + options.window_s << "] s";
    if (b.calibration.ok) {
      b.ok = true;
      b.seeded = b.calibration.calib;
      const double rot_sigma =
          std::sqrt(b.calibration.rot_cov_rad2.diagonal().cwiseMax(0.0).maxCoeff());
      const bool tracks = options.calibration.source == TdIcpSource::kTracks;
      b.td_prior_sigma_s = std::max(options.prior_inflation * b.calibration.td_sigma_s,
                                    tracks ? options.tracks_min_td_sigma_s : options.min_td_sigma_s);
      b.rotation_prior_sigma_rad =
          std::max(options.prior_inflation * rot_sigma,
                   tracks ? options.tracks_min_rotation_sigma_rad : options.min_rotation_sigma_rad);
      b.message = "TD-ICP on the window " + w.str() + " after the first frame" +
                  (reasons.empty() ? "" : " (earlier windows: " + reasons + ")");
      break;
    }
    reasons += (reasons.empty() ? "" : "; ") + w.str() + ": " + b.calibration.message;
    if (start + options.window_s >= span_s) break;
  }
  if (!b.ok) {
    b.message = "TD-ICP could not answer (" + reasons +
                "); the filter starts from the configured guess";
  }
  b.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return b;
}


void SetBootstrapSourceFor(const EstimatorOptions& options, TdIcpBootstrapOptions* bootstrap) {
  bootstrap->calibration.source =
      options.mode == FilterMode::kMap ? TdIcpSource::kBoard : TdIcpSource::kTracks;
  bootstrap->calibration.tracks.pixel_sigma_px = options.update.pixel_sigma_px;
}

void ApplyTdIcpBootstrap(const TdIcpBootstrap& b, CameraImuCalibration* calib,
                         EstimatorOptions* options) {
  if (!b.ok) return;
  *calib = b.seeded;
  options->prior.td_sigma_s = b.td_prior_sigma_s;
  options->prior.extrinsic_rotation_sigma_rad = b.rotation_prior_sigma_rad;
  const std::string why = options->validate();
  if (!why.empty()) throw InputError("estimator options after the TD-ICP bootstrap: " + why);
}

}  // namespace tdvio
