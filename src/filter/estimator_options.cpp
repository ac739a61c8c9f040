#include "tdvio/filter/estimator_options.h"

#include <cmath>
#include <set>
#include <sstream>

#include "tdvio/core/error.h"
#include "tdvio/io/yaml_util.h"

namespace tdvio {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

bool FinitePositive(double v) { return std::isfinite(v) && v > 0; }

// Throws naming the first key of `view` not in `allowed`.
void CheckKeys(const YamlView& view, const std::set<std::string>& allowed) {
  if (!view.node().IsMap()) return;
  for (const auto& kv : view.node()) {
    const std::string key = kv.first.as<std::string>();
    if (allowed.count(key) == 0) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      view.Fail(key, "one of the known keys (" + list + ")", "an unknown key");
    }
  }
}
}  // namespace

std::string FilterModeName(FilterMode m) {
  switch (m) {
    case FilterMode::kMap: return "map";
    case FilterMode::kMsckf: return "msckf";
    case FilterMode::kSlam: return "slam";
  }
  return "map";
}
std::string TdModelName(TdModel m) {
  return m == TdModel::kConstant ? "constant" : "random_walk";
}
std::string InitModeName(InitMode m) {
  return m == InitMode::kStatic ? "static" : "groundtruth";
}
bool ParseFilterMode(const std::string& s, FilterMode* m) {
  if (s == "map") *m = FilterMode::kMap;
  else if (s == "msckf") *m = FilterMode::kMsckf;
  else if (s == "slam") *m = FilterMode::kSlam;
  else return false;
  return true;
}
bool ParseTdModel(const std::string& s, TdModel* m) {
  if (s == "constant") *m = TdModel::kConstant;
  else if (s == "random_walk") *m = TdModel::kRandomWalk;
  else return false;
  return true;
}
bool ParseInitMode(const std::string& s, InitMode* m) {
  if (s == "static") *m = InitMode::kStatic;
  else if (s == "groundtruth") *m = InitMode::kGroundTruth;
  else return false;
  return true;
}

Eigen::Matrix<double, 15, 1> InitOptions::PriorSigmas(bool ground_truth, bool has_velocity,
                                                      bool has_biases) const {
  Eigen::Matrix<double, 15, 1> sig;
  sig << sigma_roll_pitch_rad, sigma_roll_pitch_rad, sigma_yaw_rad,
      Eigen::Vector3d::Constant(sigma_position_m), Eigen::Vector3d::Constant(sigma_velocity_mps),
      Eigen::Vector3d::Constant(sigma_gyro_bias_rad_s), Eigen::Vector3d::Constant(sigma_accel_bias_mps2);
  if (!ground_truth) return sig;
  sig.head<3>().setConstant(groundtruth_sigma_attitude_rad);
  sig.segment<3>(3).setConstant(groundtruth_sigma_position_m);
  if (has_velocity) sig.segment<3>(6).setConstant(groundtruth_sigma_velocity_mps);
  if (has_biases) {
    sig.segment<3>(9).setConstant(groundtruth_sigma_gyro_bias_rad_s);
    sig.segment<3>(12).setConstant(groundtruth_sigma_accel_bias_mps2);
  }
  return sig;
}

std::string InitOptions::validate() const {
  std::ostringstream why;
  const std::pair<const char*, double> pos[] = {
      {"init.static_window_s", static_window_s},
      {"init.sigma_roll_pitch", sigma_roll_pitch_rad},
      {"init.sigma_yaw", sigma_yaw_rad},
      {"init.sigma_position_m", sigma_position_m},
      {"init.sigma_velocity_mps", sigma_velocity_mps},
      {"init.sigma_gyro_bias_rad_s", sigma_gyro_bias_rad_s},
      {"init.sigma_accel_bias_mps2", sigma_accel_bias_mps2},
      {"init.sigma_board_gravity", sigma_board_gravity_rad},
      {"init.groundtruth_sigma_attitude", groundtruth_sigma_attitude_rad},
      {"init.groundtruth_sigma_position_m", groundtruth_sigma_position_m},
      {"init.groundtruth_sigma_velocity_mps", groundtruth_sigma_velocity_mps},
      {"init.groundtruth_sigma_gyro_bias_rad_s", groundtruth_sigma_gyro_bias_rad_s},
      {"init.groundtruth_sigma_accel_bias_mps2", groundtruth_sigma_accel_bias_mps2}};
  for (const auto& p : pos) {
    if (!FinitePositive(p.second)) {
      why << p.first << " must be finite and positive (got " << p.second << ")";
      return why.str();
    }
  }
  if (min_static_samples < 1) {
    why << "init.min_static_samples must be >= 1 (got " << min_static_samples << ")";
  } else if (!FinitePositive(max_static_accel_std_mps2)) {
    why << "init.max_static_accel_std_mps2 must be finite and positive (got "
        << max_static_accel_std_mps2 << ")";
  } else if (!FinitePositive(motion_window_s)) {
    why << "init.motion_window_s must be finite and positive (got " << motion_window_s << ")";
  } else if (!(std::isfinite(motion_margin_s) && motion_margin_s >= 0)) {
    why << "init.motion_margin_s must be finite and >= 0 (got " << motion_margin_s << ")";
  } else if (!FinitePositive(motion_gyro_threshold_rad_s)) {
    why << "init.motion_gyro_threshold_rad_s must be finite and positive (got "
        << motion_gyro_threshold_rad_s << ")";
  } else if (!FinitePositive(motion_accel_threshold_mps2)) {
    why << "init.motion_accel_threshold_mps2 must be finite and positive (got "
        << motion_accel_threshold_mps2 << ")";
  } else if (wait_for_motion && motion_window_s >= static_window_s) {
    why << "init.motion_window_s (" << motion_window_s
        << ") must be shorter than init.static_window_s (" << static_window_s << ")";
  }
  return why.str();
}

const char* MsckfJacobiansName(MsckfJacobians j) {
  switch (j) {
    case MsckfJacobians::kFej: return "fej";
    case MsckfJacobians::kCurrent: return "current";
    case MsckfJacobians::kOc: return "oc";
  }
  return "unknown";
}

bool ParseMsckfJacobians(const std::string& s, MsckfJacobians* j) {
  for (MsckfJacobians c : {MsckfJacobians::kFej, MsckfJacobians::kCurrent, MsckfJacobians::kOc}) {
    if (s == MsckfJacobiansName(c)) {
      *j = c;
      return true;
    }
  }
  return false;
}

std::string MsckfModeOptions::validate() const {
  std::ostringstream why;
  if (max_clones < 2) {
    why << "msckf.max_clones must be >= 2 (got " << max_clones << ")";
  } else if (!(std::isfinite(pixel_sigma_px) && pixel_sigma_px >= 0)) {
    why << "msckf.pixel_sigma_px must be finite and >= 0 (0: update.pixel_sigma_px; got "
        << pixel_sigma_px << ")";
  } else if (!(gating_probability > 0 && gating_probability < 1)) {
    why << "msckf.gating_probability must be in (0, 1) (got " << gating_probability << ")";
  } else if (min_track_length < 2 || min_track_length > max_clones) {
    why << "msckf.min_track_length must be in [2, max_clones] (got " << min_track_length << ")";
  } else if (max_track_length != 0 &&
             (max_track_length < min_track_length || max_track_length > max_clones + 1)) {
    why << "msckf.max_track_length must be 0 or in [min_track_length, max_clones + 1] (got "
        << max_track_length << ")";
  } else if (iterated_updates < 0) {
    why << "msckf.iterated_updates must be >= 0 (got " << iterated_updates << ")";
  } else if (update_iterations < 1 || update_iterations > 20) {
    why << "msckf.update_iterations must be in [1, 20] (got " << update_iterations << ")";
  } else if (!(std::isfinite(iterate_min_correction_sigma) && iterate_min_correction_sigma >= 0)) {
    why << "msckf.iterate_min_correction_sigma must be finite and >= 0 (got "
        << iterate_min_correction_sigma << ")";
  } else if (!(std::isfinite(iterate_linear_tolerance_sigma) &&
               iterate_linear_tolerance_sigma >= 0)) {
    why << "msckf.iterate_linear_tolerance_sigma must be finite and >= 0 (got "
        << iterate_linear_tolerance_sigma << ")";
  } else if (full_check_interval < 1) {
    why << "msckf.full_check_interval must be >= 1 (got " << full_check_interval << ")";
  } else if (max_step_halvings < 0) {
    why << "msckf.max_step_halvings must be >= 0 (got " << max_step_halvings << ")";
  } else if (first_update_clones != 0 && first_update_clones < 2) {
    why << "msckf.first_update_clones must be 0 (max_clones) or >= 2 (got " << first_update_clones
        << ")";
  } else if (reanchor_keep_gauge < 0 || reanchor_keep_gauge > 2) {
    why << "msckf.reanchor_keep_gauge must be 0, 1 or 2 (got " << reanchor_keep_gauge << ")";
  } else if (!(std::isfinite(relinearize_min_td_change_s) && relinearize_min_td_change_s >= 0)) {
    why << "msckf.relinearize_min_td_change_s must be finite and >= 0 (got "
        << relinearize_min_td_change_s << ")";
  } else if (jacobians != MsckfJacobians::kCurrent && !use_fej) {
    why << "msckf.jacobians " << MsckfJacobiansName(jacobians)
        << " needs the first estimates in propagation (msckf.use_fej: true); use "
           "msckf.jacobians: current without them";
  } else if (!(std::isfinite(min_parallax_deg) && min_parallax_deg >= 0)) {
    why << "msckf.min_parallax_deg must be finite and >= 0 (got " << min_parallax_deg << ")";
  } else if (!FinitePositive(max_reprojection_error)) {
    why << "msckf.max_reprojection_error must be finite and positive (got "
        << max_reprojection_error << ")";
  } else if (!FinitePositive(min_depth_m) || !(max_depth_m > min_depth_m)) {
    why << "msckf.min_depth_m must be > 0 and below msckf.max_depth_m (got " << min_depth_m
        << ", " << max_depth_m << ")";
  }
  return why.str();
}

std::string EstimatorOptions::validate() const {
  std::ostringstream why;
  const std::pair<const char*, double> pos[] = {
      {"prior.td_sigma_s", prior_td_sigma_s},
      {"prior.extrinsic_rotation_sigma", prior_extrinsic_rotation_sigma_rad},
      {"prior.extrinsic_translation_sigma_m", prior_extrinsic_translation_sigma_m},
      {"update.pixel_sigma_px", pixel_sigma_px},
      {"update.min_depth_m", min_depth_m},
      {"propagation.max_imu_gap_s", max_imu_gap_s},
      {"propagation.gravity_mps2", gravity_mps2},
      {"propagation.imu_noise_scale", imu_noise_scale}};
  for (const auto& p : pos) {
    if (!FinitePositive(p.second)) {
      why << p.first << " must be finite and positive (got " << p.second << ")";
      return why.str();
    }
  }
  if (!(std::isfinite(td_random_walk_sigma) && td_random_walk_sigma >= 0)) {
    why << "td_random_walk_sigma must be finite and >= 0 (got " << td_random_walk_sigma << ")";
  } else if (td_model == TdModel::kRandomWalk && td_random_walk_sigma <= 0) {
    why << "td_model random_walk needs td_random_walk_sigma > 0";
  } else if (!(std::isfinite(timestamp_jitter_sigma_s) && timestamp_jitter_sigma_s >= 0)) {
    why << "update.timestamp_jitter_sigma_s must be finite and >= 0 (got "
        << timestamp_jitter_sigma_s << ")";
  } else if (!(gating_probability > 0 && gating_probability <= 1)) {
    why << "update.gating_probability must be in (0, 1] (got " << gating_probability << ")";
  } else if (max_pending_frames < 1) {
    why << "max_pending_frames must be >= 1 (got " << max_pending_frames << ")";
  } else if (mode == FilterMode::kSlam) {
    why << "mode slam is not implemented (map or msckf)";
  } else {
    const std::string i = init.validate();
    return i.empty() ? msckf.validate() : i;
  }
  return why.str();
}

void EstimatorOptions::Print(std::ostream& os) const {
  os << "mode: " << FilterModeName(mode) << "\n"
     << "estimate_td: " << (estimate_td ? "true" : "false") << "\n"
     << "estimate_extrinsics: " << (estimate_extrinsics ? "true" : "false") << "\n"
     << "td_model: " << TdModelName(td_model) << "\n"
     << "td_random_walk_sigma: " << td_random_walk_sigma << "  # s/sqrt(s)\n"
     << "max_pending_frames: " << max_pending_frames << "\n"
     << "check_covariance_pd: " << (check_covariance_pd ? "true" : "false") << "\n"
     << "prior:\n"
     << "  td_sigma_s: " << prior_td_sigma_s << "\n"
     << "  extrinsic_rotation_sigma_deg: " << prior_extrinsic_rotation_sigma_rad / kDeg << "\n"
     << "  extrinsic_translation_sigma_m: " << prior_extrinsic_translation_sigma_m << "\n"
     << "update:\n"
     << "  pixel_sigma_px: " << pixel_sigma_px << "\n"
     << "  timestamp_jitter_sigma_s: " << timestamp_jitter_sigma_s << "\n"
     << "  gating_probability: " << gating_probability << "\n"
     << "  min_depth_m: " << min_depth_m << "\n"
     << "propagation:\n"
     << "  max_imu_gap_s: " << max_imu_gap_s << "\n"
     << "  gravity_mps2: " << gravity_mps2 << "\n"
     << "  imu_noise_scale: " << imu_noise_scale << "\n"
     << "init:\n"
     << "  mode: " << InitModeName(init.mode) << "\n"
     << "  static_window_s: " << init.static_window_s << "\n"
     << "  min_static_samples: " << init.min_static_samples << "\n"
     << "  sigma_roll_pitch_deg: " << init.sigma_roll_pitch_rad / kDeg << "\n"
     << "  sigma_yaw_deg: " << init.sigma_yaw_rad / kDeg << "\n"
     << "  sigma_position_m: " << init.sigma_position_m << "\n"
     << "  sigma_velocity_mps: " << init.sigma_velocity_mps << "\n"
     << "  sigma_gyro_bias_rad_s: " << init.sigma_gyro_bias_rad_s << "\n"
     << "  sigma_accel_bias_mps2: " << init.sigma_accel_bias_mps2 << "\n"
     << "  sigma_board_gravity_deg: " << init.sigma_board_gravity_rad / kDeg << "\n"
     << "  groundtruth_sigma_attitude_deg: " << init.groundtruth_sigma_attitude_rad / kDeg << "\n"
     << "  groundtruth_sigma_position_m: " << init.groundtruth_sigma_position_m << "\n"
     << "  groundtruth_sigma_velocity_mps: " << init.groundtruth_sigma_velocity_mps << "\n"
     << "  groundtruth_sigma_gyro_bias_rad_s: " << init.groundtruth_sigma_gyro_bias_rad_s << "\n"
     << "  groundtruth_sigma_accel_bias_mps2: " << init.groundtruth_sigma_accel_bias_mps2 << "\n"
     << "  max_static_accel_std_mps2: " << init.max_static_accel_std_mps2 << "\n"
     << "  wait_for_motion: " << (init.wait_for_motion ? "true" : "false") << "\n"
     << "  motion_window_s: " << init.motion_window_s << "\n"
     << "  motion_margin_s: " << init.motion_margin_s << "\n"
     << "  motion_gyro_threshold_rad_s: " << init.motion_gyro_threshold_rad_s << "\n"
     << "  motion_accel_threshold_mps2: " << init.motion_accel_threshold_mps2 << "\n"
     << "msckf:\n"
     << "  max_clones: " << msckf.max_clones << "\n"
     << "  pixel_sigma_px: " << msckf.pixel_sigma_px << "  # 0: update.pixel_sigma_px\n"
     << "  gating_probability: " << msckf.gating_probability << "\n"
     << "  min_track_length: " << msckf.min_track_length << "\n"
     << "  max_track_length: " << msckf.max_track_length << "  # 0: max_clones\n"
     << "  use_fej: " << (msckf.use_fej ? "true" : "false") << "  # FEJ in propagation\n"
     << "  jacobians: " << MsckfJacobiansName(msckf.jacobians) << "  # fej | current | oc\n"
     << "  defer_first_update: " << (msckf.defer_first_update ? "true" : "false") << "\n"
     << "  first_update_clones: " << msckf.first_update_clones << "  # 0: max_clones\n"
     << "  iterated_updates: " << msckf.iterated_updates << "\n"
     << "  update_iterations: " << msckf.update_iterations << "\n"
     << "  iterate_min_correction_sigma: " << msckf.iterate_min_correction_sigma << "\n"
     << "  iterate_linear_tolerance_sigma: " << msckf.iterate_linear_tolerance_sigma << "\n"
     << "  max_step_halvings: " << msckf.max_step_halvings << "\n"
     << "  reanchor_keep_gauge: " << msckf.reanchor_keep_gauge
     << "  # 0 never, 1 after the warm-up, 2 always\n"
     << "  relinearize_first_window: " << (msckf.relinearize_first_window ? "true" : "false")
     << "\n"
     << "  relinearize_min_td_change_s: " << msckf.relinearize_min_td_change_s << "\n"
     << "  check_covariance_pd: " << (msckf.check_covariance_pd ? "true" : "false") << "\n"
     << "  full_check_interval: " << msckf.full_check_interval << "\n"
     << "  min_parallax_deg: " << msckf.min_parallax_deg << "\n"
     << "  max_reprojection_error: " << msckf.max_reprojection_error << "  # normalised\n"
     << "  min_depth_m: " << msckf.min_depth_m << "\n"
     << "  max_depth_m: " << msckf.max_depth_m << "\n";
}

namespace {

EstimatorOptions FromView(const YamlView& root, const EstimatorOptions& base) {
  EstimatorOptions o = base;
  CheckKeys(root, {"mode", "estimate_td", "estimate_extrinsics", "td_model",
                   "td_random_walk_sigma", "max_pending_frames", "check_covariance_pd", "prior",
                   "update", "propagation", "init", "msckf"});
  if (root.Has("mode")) {
    const std::string s = root.GetString("mode");
    if (!ParseFilterMode(s, &o.mode)) root.Fail("mode", "map, msckf or slam", "'" + s + "'");
  }
  o.estimate_td = root.GetBool("estimate_td", o.estimate_td);
  o.estimate_extrinsics = root.GetBool("estimate_extrinsics", o.estimate_extrinsics);
  if (root.Has("td_model")) {
    const std::string s = root.GetString("td_model");
    if (!ParseTdModel(s, &o.td_model)) root.Fail("td_model", "constant or random_walk", "'" + s + "'");
  }
  o.td_random_walk_sigma = root.GetDouble("td_random_walk_sigma", o.td_random_walk_sigma);
  o.max_pending_frames = static_cast<int>(root.GetInt("max_pending_frames", o.max_pending_frames));
  o.check_covariance_pd = root.GetBool("check_covariance_pd", o.check_covariance_pd);
  if (root.Has("prior")) {
    const YamlView p = root.Map("prior");
    CheckKeys(p, {"td_sigma_s", "extrinsic_rotation_sigma_deg", "extrinsic_translation_sigma_m"});
    o.prior_td_sigma_s = p.GetDouble("td_sigma_s", o.prior_td_sigma_s);
    o.prior_extrinsic_rotation_sigma_rad =
        kDeg * p.GetDouble("extrinsic_rotation_sigma_deg", o.prior_extrinsic_rotation_sigma_rad / kDeg);
    o.prior_extrinsic_translation_sigma_m =
        p.GetDouble("extrinsic_translation_sigma_m", o.prior_extrinsic_translation_sigma_m);
  }
  if (root.Has("update")) {
    const YamlView u = root.Map("update");
    CheckKeys(u, {"pixel_sigma_px", "timestamp_jitter_sigma_s", "gating_probability", "min_depth_m"});
    o.pixel_sigma_px = u.GetDouble("pixel_sigma_px", o.pixel_sigma_px);
    o.timestamp_jitter_sigma_s = u.GetDouble("timestamp_jitter_sigma_s", o.timestamp_jitter_sigma_s);
    o.gating_probability = u.GetDouble("gating_probability", o.gating_probability);
    o.min_depth_m = u.GetDouble("min_depth_m", o.min_depth_m);
  }
  if (root.Has("propagation")) {
    const YamlView p = root.Map("propagation");
    CheckKeys(p, {"max_imu_gap_s", "gravity_mps2", "imu_noise_scale"});
    o.max_imu_gap_s = p.GetDouble("max_imu_gap_s", o.max_imu_gap_s);
    o.gravity_mps2 = p.GetDouble("gravity_mps2", o.gravity_mps2);
    o.imu_noise_scale = p.GetDouble("imu_noise_scale", o.imu_noise_scale);
  }
  if (root.Has("init")) {
    const YamlView i = root.Map("init");
    CheckKeys(i, {"mode", "static_window_s", "min_static_samples", "sigma_roll_pitch_deg",
                  "sigma_yaw_deg", "sigma_position_m", "sigma_velocity_mps",
                  "sigma_gyro_bias_rad_s", "sigma_accel_bias_mps2", "sigma_board_gravity_deg",
                  "groundtruth_sigma_attitude_deg", "groundtruth_sigma_position_m",
                  "groundtruth_sigma_velocity_mps", "groundtruth_sigma_gyro_bias_rad_s",
                  "groundtruth_sigma_accel_bias_mps2",
                  "max_static_accel_std_mps2", "wait_for_motion", "motion_window_s",
                  "motion_margin_s", "motion_gyro_threshold_rad_s",
                  "motion_accel_threshold_mps2"});
    InitOptions& in = o.init;
    if (i.Has("mode")) {
      const std::string s = i.GetString("mode");
      if (!ParseInitMode(s, &in.mode)) i.Fail("mode", "static or groundtruth", "'" + s + "'");
    }
    in.static_window_s = i.GetDouble("static_window_s", in.static_window_s);
    in.min_static_samples = static_cast<int>(i.GetInt("min_static_samples", in.min_static_samples));
    in.sigma_roll_pitch_rad = kDeg * i.GetDouble("sigma_roll_pitch_deg", in.sigma_roll_pitch_rad / kDeg);
    in.sigma_yaw_rad = kDeg * i.GetDouble("sigma_yaw_deg", in.sigma_yaw_rad / kDeg);
    in.sigma_position_m = i.GetDouble("sigma_position_m", in.sigma_position_m);
    in.sigma_velocity_mps = i.GetDouble("sigma_velocity_mps", in.sigma_velocity_mps);
    in.sigma_gyro_bias_rad_s = i.GetDouble("sigma_gyro_bias_rad_s", in.sigma_gyro_bias_rad_s);
    in.sigma_accel_bias_mps2 = i.GetDouble("sigma_accel_bias_mps2", in.sigma_accel_bias_mps2);
    in.groundtruth_sigma_attitude_rad =
        kDeg * i.GetDouble("groundtruth_sigma_attitude_deg", in.groundtruth_sigma_attitude_rad / kDeg);
    in.groundtruth_sigma_position_m =
        i.GetDouble("groundtruth_sigma_position_m", in.groundtruth_sigma_position_m);
    in.groundtruth_sigma_velocity_mps =
        i.GetDouble("groundtruth_sigma_velocity_mps", in.groundtruth_sigma_velocity_mps);
    in.groundtruth_sigma_gyro_bias_rad_s =
        i.GetDouble("groundtruth_sigma_gyro_bias_rad_s", in.groundtruth_sigma_gyro_bias_rad_s);
    in.groundtruth_sigma_accel_bias_mps2 =
        i.GetDouble("groundtruth_sigma_accel_bias_mps2", in.groundtruth_sigma_accel_bias_mps2);
    in.sigma_board_gravity_rad =
        kDeg * i.GetDouble("sigma_board_gravity_deg", in.sigma_board_gravity_rad / kDeg);
    in.max_static_accel_std_mps2 =
        i.GetDouble("max_static_accel_std_mps2", in.max_static_accel_std_mps2);
    in.wait_for_motion = i.GetBool("wait_for_motion", in.wait_for_motion);
    in.motion_window_s = i.GetDouble("motion_window_s", in.motion_window_s);
    in.motion_margin_s = i.GetDouble("motion_margin_s", in.motion_margin_s);
    in.motion_gyro_threshold_rad_s =
        i.GetDouble("motion_gyro_threshold_rad_s", in.motion_gyro_threshold_rad_s);
    in.motion_accel_threshold_mps2 =
        i.GetDouble("motion_accel_threshold_mps2", in.motion_accel_threshold_mps2);
  }
  if (root.Has("msckf")) {
    const YamlView m = root.Map("msckf");
    CheckKeys(m, {"max_clones", "pixel_sigma_px", "gating_probability", "min_track_length",
                  "max_track_length", "use_fej", "jacobians", "defer_first_update",
                  "first_update_clones", "iterated_updates", "update_iterations",
                  "iterate_min_correction_sigma", "iterate_linear_tolerance_sigma",
                  "max_step_halvings", "reanchor_keep_gauge", "relinearize_first_window",
                  "relinearize_min_td_change_s", "check_covariance_pd", "full_check_interval",
                  "min_parallax_deg", "max_reprojection_error", "min_depth_m", "max_depth_m"});
    MsckfModeOptions& k = o.msckf;
    k.max_clones = static_cast<int>(m.GetInt("max_clones", k.max_clones));
    k.pixel_sigma_px = m.GetDouble("pixel_sigma_px", k.pixel_sigma_px);
    k.gating_probability = m.GetDouble("gating_probability", k.gating_probability);
    k.min_track_length = static_cast<int>(m.GetInt("min_track_length", k.min_track_length));
    k.max_track_length = static_cast<int>(m.GetInt("max_track_length", k.max_track_length));
    // jacobians: fej | current | oc. The older use_fej alone: true = fej, false = current
    // (no FEJ anywhere). Given both, use_fej sets the propagation and jacobians the update.
    if (m.Has("use_fej")) {
      k.use_fej = m.GetBool("use_fej", k.use_fej);
      k.jacobians = k.use_fej ? MsckfJacobians::kFej : MsckfJacobians::kCurrent;
    }
    if (m.Has("jacobians")) {
      const std::string j = m.GetString("jacobians", MsckfJacobiansName(k.jacobians));
      if (!ParseMsckfJacobians(j, &k.jacobians)) {
        m.Fail("jacobians", "fej, current or oc", "'" + j + "'");
      }
      if (!m.Has("use_fej")) k.use_fej = k.jacobians != MsckfJacobians::kCurrent;
    }
    k.defer_first_update = m.GetBool("defer_first_update", k.defer_first_update);
    k.first_update_clones =
        static_cast<int>(m.GetInt("first_update_clones", k.first_update_clones));
    k.iterated_updates = static_cast<int>(m.GetInt("iterated_updates", k.iterated_updates));
    k.update_iterations = static_cast<int>(m.GetInt("update_iterations", k.update_iterations));
    k.iterate_min_correction_sigma =
        m.GetDouble("iterate_min_correction_sigma", k.iterate_min_correction_sigma);
    k.iterate_linear_tolerance_sigma =
        m.GetDouble("iterate_linear_tolerance_sigma", k.iterate_linear_tolerance_sigma);
    k.max_step_halvings = static_cast<int>(m.GetInt("max_step_halvings", k.max_step_halvings));
    k.reanchor_keep_gauge =
        static_cast<int>(m.GetInt("reanchor_keep_gauge", k.reanchor_keep_gauge));
    k.relinearize_first_window = m.GetBool("relinearize_first_window", k.relinearize_first_window);
    k.relinearize_min_td_change_s =
        m.GetDouble("relinearize_min_td_change_s", k.relinearize_min_td_change_s);
    k.check_covariance_pd = m.GetBool("check_covariance_pd", k.check_covariance_pd);
    k.full_check_interval =
        static_cast<int>(m.GetInt("full_check_interval", k.full_check_interval));
    k.min_parallax_deg = m.GetDouble("min_parallax_deg", k.min_parallax_deg);
    k.max_reprojection_error = m.GetDouble("max_reprojection_error", k.max_reprojection_error);
    k.min_depth_m = m.GetDouble("min_depth_m", k.min_depth_m);
    k.max_depth_m = m.GetDouble("max_depth_m", k.max_depth_m);
  }
  const std::string why = o.validate();
  if (!why.empty()) throw InputError(root.file() + ": invalid estimator options: " + why);
  return o;
}

}  // namespace

EstimatorOptions LoadEstimatorOptions(const std::string& path, const EstimatorOptions& base) {
  return FromView(YamlView::LoadFile(path), base);
}

EstimatorOptions ParseEstimatorOptions(const std::string& yaml_text, const std::string& source,
                                       const EstimatorOptions& base) {
  return FromView(YamlView::FromString(yaml_text, source), base);
}

}  // namespace tdvio
