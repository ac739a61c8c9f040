#include "sim/sim_config.h"

#include <cmath>
#include <sstream>

namespace tdvio {
namespace sim {

ImuNoise ImuSimConfig::XsensNoise() {
  ImuNoise n;
  n.gyro_noise_density = 8.7e-4;
  n.gyro_random_walk = 2e-5;
  n.accel_noise_density = 2e-3;
  n.accel_random_walk = 3e-3;
  n.rate_hz = 100.0;
  return n;
}

CameraIntrinsics CameraSimConfig::EurocIntrinsics() {
  CameraIntrinsics k;
  k.fu_px = 458.654;
  k.fv_px = 457.296;
  k.cu_px = 367.215;
  k.cv_px = 248.375;
  k.distortion = DistortionModel::kRadtan;
  k.distortion_coeffs << -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05;
  k.width_px = 752;
  k.height_px = 480;
  return k;
}

std::pair<Eigen::Quaterniond, Eigen::Vector3d> CameraSimConfig::EurocTCI() {
  Eigen::Matrix3d R;
  R << 0.014865542982, 0.999557249008, -0.025774436697,
       -0.999880929699, 0.014967213325, 0.003756188358,
       0.004140296794, 0.025715529948, 0.999660727178;
  const Eigen::Quaterniond q(R);
  return {q.normalized(), Eigen::Vector3d(0.065222909536, -0.020706385493, -0.008054602460)};
}

std::string TimeOffsetModelName(TimeOffsetConfig::Model model) {
  switch (model) {
    case TimeOffsetConfig::Model::kConstant: return "constant";
    case TimeOffsetConfig::Model::kLinear: return "linear";
    case TimeOffsetConfig::Model::kRandomWalk: return "random_walk";
  }
  return "constant";
}

bool ParseTimeOffsetModel(const std::string& name, TimeOffsetConfig::Model* model) {
  if (name == "constant") {
    *model = TimeOffsetConfig::Model::kConstant;
  } else if (name == "linear") {
    *model = TimeOffsetConfig::Model::kLinear;
  } else if (name == "random_walk") {
    *model = TimeOffsetConfig::Model::kRandomWalk;
  } else {
    return false;
  }
  return true;
}

std::string LandmarkLayoutName(LandmarkConfig::Layout layout) {
  switch (layout) {
    case LandmarkConfig::Layout::kNone: return "none";
    case LandmarkConfig::Layout::kWalls: return "walls";
    case LandmarkConfig::Layout::kBoard: return "board";
  }
  return "none";
}

bool ParseLandmarkLayout(const std::string& name, LandmarkConfig::Layout* layout) {
  if (name == "none") {
    *layout = LandmarkConfig::Layout::kNone;
  } else if (name == "walls") {
    *layout = LandmarkConfig::Layout::kWalls;
  } else if (name == "board") {
    *layout = LandmarkConfig::Layout::kBoard;
  } else {
    return false;
  }
  return true;
}

namespace {
bool NonNegative(double x) { return std::isfinite(x) && x >= 0.0; }
bool Positive(double x) { return std::isfinite(x) && x > 0.0; }
}  // namespace

std::string EncoderKindName(EncoderSimConfig::Kind kind) { return ChoiceName(kEncoderKindChoices, kind); }

bool ParseEncoderKind(const std::string& name, EncoderSimConfig::Kind* kind) {
  return ParseChoice(kEncoderKindChoices, name, kind);
}

std::string SimulationConfig::validate() const {
  std::ostringstream why;
  if (!Positive(duration_s)) {
    why << "duration_s must be positive (got " << duration_s << ")";
    return why.str();
  }
  if (t0_ns < 0) return "t0_ns must be non-negative";
  const std::string traj = trajectory.validate();
  if (!traj.empty()) return traj;

  // IMU.
  if (!Positive(imu.rate_hz) || !Positive(imu.internal_rate_hz)) {
    return "imu.rate_hz and imu.internal_rate_hz must be positive";
  }
  const double ratio = imu.internal_rate_hz / imu.rate_hz;
  if (ratio < 1.0 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-9) {
    why << "imu.internal_rate_hz (" << imu.internal_rate_hz
        << ") must be an integer multiple of imu.rate_hz (" << imu.rate_hz << ")";
    return why.str();
  }
  if (std::abs(1e9 / imu.rate_hz - std::round(1e9 / imu.rate_hz)) > 1e-6) {
    return "imu.rate_hz must give an integer number of nanoseconds per sample";
  }
  // Zero densities are allowed here (noiseless runs), unlike ImuNoise::validate().
  if (!NonNegative(imu.noise.gyro_noise_density) || !NonNegative(imu.noise.gyro_random_walk) ||
      !NonNegative(imu.noise.accel_noise_density) || !NonNegative(imu.noise.accel_random_walk)) {
    return "imu noise densities and random walks must be finite and >= 0";
  }
  if (!imu.bg0_rad_s.allFinite() || !imu.ba0_mps2.allFinite()) {
    return "imu.bg0_rad_s and imu.ba0_mps2 must be finite";
  }
  if (!NonNegative(imu.bg0_sigma_rad_s) || !NonNegative(imu.ba0_sigma_mps2)) {
    return "imu.bg0_sigma_rad_s and imu.ba0_sigma_mps2 must be >= 0";
  }
  if (!Positive(imu.gravity_mps2)) return "imu.gravity_mps2 must be positive";

  // Camera.
  if (!Positive(camera.rate_hz)) return "camera.rate_hz must be positive";
  const std::string intr = camera.intrinsics.validate();
  if (!intr.empty()) return "camera.intrinsics: " + intr;
  if (!camera.p_C_I.allFinite() || !camera.q_C_I.coeffs().allFinite() ||
      std::abs(camera.q_C_I.norm() - 1.0) > 1e-6) {
    return "camera.T_cam_imu must be a finite rigid transform";
  }
  if (!NonNegative(camera.pixel_noise_px)) return "camera.pixel_noise_px must be >= 0";
  if (!NonNegative(camera.timestamp_jitter_s) ||
      6.0 * camera.timestamp_jitter_s >= 1.0 / camera.rate_hz) {
    return "camera.timestamp_jitter_s must be >= 0 and below 1/6 of the frame period";
  }
  if (!NonNegative(camera.margin_s) || 2.0 * camera.margin_s >= duration_s) {
    return "camera.margin_s must be >= 0 and less than half of duration_s";
  }
  if (!NonNegative(camera.border_px)) return "camera.border_px must be >= 0";
  if (!Positive(camera.min_depth_m)) return "camera.min_depth_m must be positive";

  // Time offset.
  if (!std::isfinite(time_offset.td0_s) || !std::isfinite(time_offset.rate_s_per_s) ||
      !NonNegative(time_offset.random_walk_s_per_sqrt_s)) {
    return "time_offset: td0_s and rate_s_per_s must be finite, random_walk_s_per_sqrt_s >= 0";
  }
  if (std::abs(time_offset.rate_s_per_s) >= 0.5) {
    return "time_offset.rate_s_per_s must be within (-0.5, 0.5) s/s";
  }

  // Landmarks.
  const LandmarkConfig& lm = landmarks;
  if (lm.layout == LandmarkConfig::Layout::kWalls) {
    if (!(lm.room_max_m.array() > lm.room_min_m.array()).all() || lm.wall_landmarks < 0) {
      return "landmarks: room_max_m must exceed room_min_m on every axis, wall_landmarks >= 0";
    }
  }
  if (lm.layout == LandmarkConfig::Layout::kBoard) {
    if (lm.tag_rows <= 0 || lm.tag_cols <= 0 || !Positive(lm.tag_size_m) ||
        !NonNegative(lm.tag_spacing)) {
      return "landmarks: tag_rows, tag_cols, tag_size_m must be positive, tag_spacing >= 0";
    }
    if (!lm.board_center_G_m.allFinite() || !lm.board_tilt_ypr_deg.allFinite()) {
      return "landmarks: board_center_G_m and board_tilt_ypr_deg must be finite";
    }
    if (lm.features_per_frame > 0) {
      return "landmarks: features_per_frame must be 0 with layout 'board' (the landmarks are "
             "in the board frame; spawned points would be in G)";
    }
  }
  if (lm.features_per_frame < 0 || lm.max_track_length < 0) {
    return "landmarks: features_per_frame and max_track_length must be >= 0";
  }
  if (lm.features_per_frame > 0 &&
      !(Positive(lm.spawn_min_depth_m) && lm.spawn_max_depth_m >= lm.spawn_min_depth_m &&
        std::isfinite(lm.spawn_max_depth_m) && lm.spawn_min_depth_m >= camera.min_depth_m)) {
    return "landmarks: need camera.min_depth_m <= spawn_min_depth_m <= spawn_max_depth_m";
  }

  // Encoder.
  if (!NonNegative(encoder.sigma_rad) || !std::isfinite(encoder.td_s) ||
      std::abs(encoder.td_s) >= 0.5 * duration_s) {
    return "encoder: sigma_rad must be finite and >= 0, td_s finite and below half of duration_s";
  }
  const bool wheel = encoder.kind == EncoderSimConfig::Kind::kWheel;
  const bool pan_tilt = encoder.kind == EncoderSimConfig::Kind::kPanTilt;

  // Trajectory over the duration: finite, no gimbal lock, a heading when yaw follows velocity,
  // no pitch or roll that the encoder cannot read.
  const Trajectory traj_eval(trajectory);
  for (double t = 0.0; t <= duration_s + 1e-9; t += 0.05) {
    const Eigen::Matrix3d e = traj_eval.EulerAngles(t);
    if (!e.allFinite() || std::abs(e(0, 1)) > 1.4) {
      why << "trajectory: pitch must stay within +-80 deg (Euler singularity); at t=" << t
          << " s pitch=" << e(0, 1) << " rad";
      return why.str();
    }
    if ((wheel && (e(0, 1) != 0.0 || e(0, 2) != 0.0)) || (pan_tilt && e(0, 2) != 0.0)) {
      why << "encoder.kind " << EncoderKindName(encoder.kind) << ": the trajectory must not "
          << (wheel ? "pitch or roll" : "roll") << " (a " << (wheel ? "wheel yaw" : "pan-tilt")
          << " encoder cannot read it); at t=" << t << " s pitch=" << e(0, 1)
          << " rad, roll=" << e(0, 2) << " rad";
      return why.str();
    }
    if (trajectory.yaw_follows_velocity) {
      const double vx = trajectory.position_m[0].Evaluate(t)(1);
      const double vy = trajectory.position_m[1].Evaluate(t)(1);
      if (std::hypot(vx, vy) < 0.05) {
        why << "trajectory: yaw_follows_velocity needs a horizontal speed >= 0.05 m/s; at t="
            << t << " s it is " << std::hypot(vx, vy);
        return why.str();
      }
    }
  }
  return "";
}

SimulationConfig Noiseless(SimulationConfig config) {
  config.imu.noise.gyro_noise_density = 0.0;
  config.imu.noise.gyro_random_walk = 0.0;
  config.imu.noise.accel_noise_density = 0.0;
  config.imu.noise.accel_random_walk = 0.0;
  config.imu.bg0_sigma_rad_s = 0.0;
  config.imu.ba0_sigma_mps2 = 0.0;
  config.camera.pixel_noise_px = 0.0;
  config.camera.timestamp_jitter_s = 0.0;
  config.time_offset.random_walk_s_per_sqrt_s = 0.0;
  config.encoder.sigma_rad = 0.0;
  return config;
}

}  // namespace sim
}  // namespace tdvio
