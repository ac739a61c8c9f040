#include "tdvio/calib/tdicp_calibration.h"

#include <chrono>
#include <cmath>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "calib/gyro_bias_from_rates.h"
#include "calib/orientation_curve_board.h"
#include "calib/orientation_curve_imu.h"
#include "calib/orientation_curve_tracks.h"
#include "calib/tdicp_corner_refinement.h"
#include "camera/camera_model.h"
#include "core/option_check.h"
#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {

std::string TdIcpCalibrationOptions::validate() const { return CheckOptions(*this); }

namespace {

constexpr int kMaxBiasRounds = 4;
constexpr double kBiasRelinearise_rad = 1e-3;  ///< drift of the correction over the window

double LargestAngleFromFirst(const OrientationCurve& c) {
  double best = 0;
  if (c.empty()) return best;
  const Eigen::Quaterniond q0 = mrp::ToQuaternion(c.front().rho);
  for (const OrientationSample& s : c) {
    best = std::max(best, so3::LogQuat(q0.conjugate() * mrp::ToQuaternion(s.rho)).norm());
  }
  return best;
}

// CalibrateTdIcp, or CalibrateTdIcpAgainst when encoder_target is given.
TdIcpCalibration Calibrate(const Dataset& dataset, const CameraImuCalibration& initial,
                           double gyro_noise_density_rad_s_sqrt_hz,
                           const OrientationCurve* encoder_target,
                           const TdIcpCalibrationOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("TD-ICP options: " + why);
  const bool board = options.source == TdIcpSource::kBoard;
  if (board && dataset.landmarks.empty()) {
    throw InputError("TD-ICP board source: the dataset " + dataset.root +
                     " has no landmarks.csv (board corners)");
  }
  if (!encoder_target && dataset.imu.size() < 2) throw InputError("TD-ICP: the dataset " + dataset.root + " has no IMU data");
  if (dataset.frames.empty()) throw InputError("TD-ICP: the dataset " + dataset.root + " has no frames");
  const auto t_start = std::chrono::steady_clock::now();
  TdIcpCalibration out;
  out.calib = initial;

  // The window of frames and the IMU samples that can match them.
  const int64_t first_ns = dataset.frames.front().t_ns;
  out.window_start_ns = first_ns + static_cast<int64_t>(std::llround(options.start_s * 1e9));
  out.window_end_ns = options.duration_s > 0
                          ? out.window_start_ns + static_cast<int64_t>(std::llround(options.duration_s * 1e9))
                          : dataset.frames.back().t_ns;
  std::vector<CameraFrame> frames;
  for (const CameraFrame& f : dataset.frames) {
    if (f.t_ns >= out.window_start_ns && f.t_ns <= out.window_end_ns) frames.push_back(f);
  }
  out.frames_in_window = static_cast<int>(frames.size());
  const double tau0 = -initial.td_s;
  const double margin_s = options.tdicp.max_delay_s + std::abs(tau0) + 0.05;
  const int64_t imu_lo = out.window_start_ns - static_cast<int64_t>(margin_s * 1e9);
  const int64_t imu_hi = out.window_end_ns + static_cast<int64_t>(margin_s * 1e9);
  std::vector<ImuSample> imu;
  for (const ImuSample& s : dataset.imu) {
    if (s.t_ns >= imu_lo && s.t_ns <= imu_hi) imu.push_back(s);
  }
  out.imu_samples = static_cast<int>(imu.size());
  if (frames.size() < static_cast<size_t>(options.tdicp.min_pairs) ||
      (!encoder_target && imu.size() < 2)) {
    out.message = "too few frames in the window (" + std::to_string(frames.size()) +
                  " frames, " + std::to_string(imu.size()) + " IMU samples)";
    return out;
  }

  const CameraModel camera(initial.intrinsics);
  OrientationCurve source_curve;
  BoardCurve board_curve;
  if (board) {
    board_curve = BuildBoardCurve(camera, frames, dataset.landmarks, options.board);
    source_curve = board_curve.curve;
    out.frames_used = board_curve.frames_used;
  } else {
    const TracksCurve source = BuildTracksCurve(camera, frames, options.tracks);
    source_curve = source.curve;
    out.frames_used = source.frames_used;
    out.keyframes = source.keyframes;
    out.steps_essential = source.steps_essential;
    out.steps_rotation_only = source.steps_rotation_only;
    out.chains = source.chains;
  }
  ImuCurveOptions imu_options;
  imu_options.gyro_noise_density = gyro_noise_density_rad_s_sqrt_hz;
  imu_options.rest = options.imu;
  if (!encoder_target) {
    // Without a rest period the bias starts from the rates, not from zero (the fit's
    // correction below is first order; gyro_bias_from_rates.h).
    Eigen::Vector3d bg_rest;
    double rest_s = 0;
    if (!RestBias(imu, imu_options, &bg_rest, &rest_s)) {
      const RateBias rb = GyroBiasFromRates(source_curve, imu, initial.q_C_I, tau0);
      if (rb.ok) {
        imu_options.use_given_bias = true;
        imu_options.given_bg_rad_s = rb.bg_rad_s;
        out.rate_bias_rad_s = rb.bg_rad_s;
      }
    }
  }
  const ImuCurve target = encoder_target ? ImuCurve() : IntegrateImuCurve(imu, imu_options);
  out.bias_from_rest = target.bias_from_rest;
  out.curves_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  out.source_rotation_rad = LargestAngleFromFirst(source_curve);
  if (source_curve.size() < static_cast<size_t>(std::max(3, options.tdicp.min_pairs))) {
    out.message = std::string(board ? "too few frames with a board pose ("
                                    : "too few frames in the longest chain of tracked rotations (") +
                  std::to_string(source_curve.size()) + " of " + std::to_string(frames.size()) + ")";
    return out;
  }
  if (out.source_rotation_rad < options.min_rotation_rad) {
    out.message = "too little rotation in the window (" +
                  std::to_string(out.source_rotation_rad * kRadToDeg) + " deg, need " +
                  std::to_string(options.min_rotation_rad * kRadToDeg) + ")";
    return out;
  }
  TdIcpOptions tdicp = options.tdicp;
  if (target.bias_from_rest || encoder_target) tdicp.estimate_bias = false;  // encoders: no bias
  out.result = RunTdIcp(source_curve, encoder_target ? *encoder_target : target.curve,
                        initial.q_C_I, tdicp, tau0);
  out.gyro_bias_rad_s = target.bg_rad_s + out.result.bg_correction_rad_s;
  Eigen::Vector3d last = out.result.bg_correction_rad_s;  // of the latest round
  // The fit's bias correction is first order (d_delta_d_bg); a large one (EuRoC's ADIS:
  // 0.08 rad/s, 1.5 rad over 20 s) is re-linearised: integrate again with the corrected
  // bias and register again from the answer, until the correction is small.
  const double window_s = 1e-9 * static_cast<double>(imu.back().t_ns - imu.front().t_ns);
  for (int round = 0; round < kMaxBiasRounds && tdicp.estimate_bias && out.result.converged &&
                      last.norm() * window_s > kBiasRelinearise_rad;
       ++round) {
    imu_options.use_given_bias = true;
    imu_options.given_bg_rad_s = out.gyro_bias_rad_s;
    const ImuCurve again = IntegrateImuCurve(imu, imu_options);
    // Start from the answer, with a search window twice the smallest (no coarse search).
    TdIcpOptions refine = tdicp;
    refine.max_delay_s = std::min(refine.max_delay_s, 2.0 * refine.min_search_window_s);
    refine.coarse_delay_threshold_s = refine.max_delay_s;
    const TdIcpResult r = RunTdIcp(source_curve, again.curve, out.result.q_S_D, refine, out.result.tau_s);
    TdIcpResult merged = r;  // the history and counts of every round
    merged.wall_s += out.result.wall_s;
    merged.iterations += out.result.iterations;
    merged.initial_tau_s = out.result.initial_tau_s;
    merged.cross_correlation_tau_s = out.result.cross_correlation_tau_s;
    merged.history.insert(merged.history.begin(), out.result.history.begin(), out.result.history.end());
    merged.bg_correction_rad_s += out.result.bg_correction_rad_s;
    out.result = merged;
    out.gyro_bias_rad_s += r.bg_correction_rad_s;
    last = r.bg_correction_rad_s;
    ++out.bias_rounds;
  }
  if (!out.result.converged) {
    out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    out.message = out.result.message;
    return out;
  }
  out.ok = true;
  out.calib.q_C_I = out.result.q_S_D;
  out.calib.td_s = out.result.td_s;
  out.td_sigma_s = out.result.td_sigma_s;
  out.rot_cov_rad2 = out.result.rot_cov_S_D_rad2;
  if (board && !encoder_target && options.board.refine_corners) {
    CornerRefinementStart start;
    start.q_C_I = out.result.q_S_D;
    start.q_I0_B = out.result.q_D0_W;
    start.td_s = out.result.td_s;
    start.bg_rad_s = out.gyro_bias_rad_s;
    start.estimate_bias = tdicp.estimate_bias;
    const CornerRefinement r = RefineOverCorners(camera, frames, dataset.landmarks, board_curve,
                                                 imu, imu_options, start, options.board);
    TdIcpCornerRefinement& o = out.refinement;
    o = r.report;
    o.ran = true;
    o.tdicp_td_s = out.result.td_s;
    if (o.ok) {
      o.rotation_change_deg = so3::LogQuat(out.result.q_S_D.conjugate() * r.q_C_I).norm() * kRadToDeg;
      // Left perturbation in C to the right one in I: delta_I = R_C_I^T delta_C.
      const Eigen::Matrix3d R = r.q_C_I.toRotationMatrix();
      const Eigen::Matrix3d cov_right = R.transpose() * r.rot_cov_C_I_rad2 * R;
      o.rot_sigma_rad = cov_right.diagonal().cwiseMax(0.0).cwiseSqrt();
      out.calib.q_C_I = r.q_C_I;
      out.calib.td_s = o.td_s;
      out.td_sigma_s = o.td_sigma_s;
      out.rot_cov_rad2 = cov_right;
    } else {
      out.message = o.message + "; TD-ICP's answer kept";
    }
  }
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  out.rotation_change_deg =
      so3::LogQuat(initial.q_C_I.conjugate() * out.calib.q_C_I).norm() * kRadToDeg;
  return out;
}

}  // namespace

TdIcpCalibration CalibrateTdIcp(const Dataset& dataset, const CameraImuCalibration& initial,
                                double gyro_noise_density_rad_s_sqrt_hz,
                                const TdIcpCalibrationOptions& options) {
  return Calibrate(dataset, initial, gyro_noise_density_rad_s_sqrt_hz, nullptr, options);
}

TdIcpCalibration CalibrateTdIcpAgainst(const Dataset& dataset, const OrientationCurve& target,
                                       const CameraImuCalibration& initial,
                                       const TdIcpCalibrationOptions& options) {
  return Calibrate(dataset, initial, 0.0, &target, options);
}

}  // namespace tdvio
