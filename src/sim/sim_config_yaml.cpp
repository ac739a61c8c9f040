#include "sim/sim_config_yaml.h"

#include <set>

#include <yaml-cpp/yaml.h>

#include "tdvio/core/error.h"
#include "io/csv.h"
#include "io/yaml_util.h"
#include "sim/scenarios.h"

namespace tdvio {
namespace sim {

namespace {

// Throws for keys of a map node not in `known`.
void CheckKeys(const YamlView& view, const std::set<std::string>& known) {
  if (!view.node().IsMap()) view.Fail("", "a map", DescribeYamlNode(view.node()));
  for (const auto& kv : view.node()) {
    const std::string key = kv.first.as<std::string>();
    if (known.count(key) == 0) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(view.file() + ": unknown key '" + view.KeyPath(key) + "' (known: " +
                       list + ")");
    }
  }
}

void ReadDouble(const YamlView& v, const std::string& key, double* x) {
  if (v.Has(key)) *x = v.GetDouble(key);
}

void ReadInt(const YamlView& v, const std::string& key, int* x) {
  if (v.Has(key)) {
    const int64_t i = v.GetInt(key);
    if (i < -2147483647 || i > 2147483647) v.Fail(key, "a 32-bit integer", std::to_string(i));
    *x = static_cast<int>(i);
  }
}

void ReadVector3(const YamlView& v, const std::string& key, Eigen::Vector3d* x) {
  if (v.Has(key)) {
    const std::vector<double> d = v.GetDoubles(key, 3);
    *x = Eigen::Vector3d(d[0], d[1], d[2]);
  }
}

void ReadAxis(const YamlView& parent, const std::string& key, MotionAxis* axis) {
  if (!parent.Has(key)) return;
  const YamlView v = parent.Map(key);
  CheckKeys(v, {"offset", "rate", "terms"});
  ReadDouble(v, "offset", &axis->offset);
  ReadDouble(v, "rate", &axis->rate);
  if (v.Has("terms")) {
    const YamlView terms = v.Child("terms");
    if (!terms.node().IsSequence()) {
      v.Fail("terms", "a sequence of [amplitude, frequency_hz, phase_rad]",
             DescribeYamlNode(terms.node()));
    }
    axis->terms.clear();
    for (size_t i = 0; i < terms.node().size(); ++i) {
      YAML::Node wrapper;
      wrapper["[" + std::to_string(i) + "]"] = terms.node()[i];
      const YamlView w(wrapper, v.file(), v.KeyPath("terms"));
      const std::vector<double> d = w.GetDoubles("[" + std::to_string(i) + "]", 3);
      axis->terms.push_back({d[0], d[1], d[2]});
    }
  }
}

void ReadTrajectory(const YamlView& v, TrajectoryConfig* t) {
  CheckKeys(v, {"position_m", "yaw_rad", "pitch_rad", "roll_rad", "yaw_follows_velocity",
                "R_Y_I"});
  if (v.Has("position_m")) {
    const YamlView p = v.Map("position_m");
    CheckKeys(p, {"x", "y", "z"});
    ReadAxis(p, "x", &t->position_m[0]);
    ReadAxis(p, "y", &t->position_m[1]);
    ReadAxis(p, "z", &t->position_m[2]);
  }
  ReadAxis(v, "yaw_rad", &t->yaw_rad);
  ReadAxis(v, "pitch_rad", &t->pitch_rad);
  ReadAxis(v, "roll_rad", &t->roll_rad);
  if (v.Has("yaw_follows_velocity")) t->yaw_follows_velocity = v.GetBool("yaw_follows_velocity");
  if (v.Has("R_Y_I")) t->R_Y_I = v.GetMatrix("R_Y_I", 3, 3);
}

void ReadImu(const YamlView& v, ImuSimConfig* imu) {
  CheckKeys(v, {"rate_hz", "internal_rate_hz", "output", "gyroscope_noise_density",
                "gyroscope_random_walk", "accelerometer_noise_density",
                "accelerometer_random_walk", "bg0_rad_s", "ba0_mps2", "bg0_sigma_rad_s",
                "ba0_sigma_mps2", "gravity_mps2"});
  ReadDouble(v, "rate_hz", &imu->rate_hz);
  ReadDouble(v, "internal_rate_hz", &imu->internal_rate_hz);
  if (v.Has("output")) {
    const std::string o = v.GetString("output");
    if (o != "average" && o != "decimate") v.Fail("output", "'average' or 'decimate'", "'" + o + "'");
    imu->average = (o == "average");
  }
  ReadDouble(v, "gyroscope_noise_density", &imu->noise.gyro_noise_density);
  ReadDouble(v, "gyroscope_random_walk", &imu->noise.gyro_random_walk);
  ReadDouble(v, "accelerometer_noise_density", &imu->noise.accel_noise_density);
  ReadDouble(v, "accelerometer_random_walk", &imu->noise.accel_random_walk);
  ReadVector3(v, "bg0_rad_s", &imu->bg0_rad_s);
  ReadVector3(v, "ba0_mps2", &imu->ba0_mps2);
  ReadDouble(v, "bg0_sigma_rad_s", &imu->bg0_sigma_rad_s);
  ReadDouble(v, "ba0_sigma_mps2", &imu->ba0_sigma_mps2);
  ReadDouble(v, "gravity_mps2", &imu->gravity_mps2);
}

void ReadCamera(const YamlView& v, CameraSimConfig* cam) {
  CheckKeys(v, {"rate_hz", "intrinsics", "distortion_model", "distortion_coeffs", "resolution",
                "T_cam_imu", "pixel_noise_px", "timestamp_jitter_s", "margin_s", "border_px",
                "min_depth_m", "render"});
  ReadDouble(v, "rate_hz", &cam->rate_hz);
  CameraIntrinsics& k = cam->intrinsics;
  if (v.Has("intrinsics")) {
    const std::vector<double> d = v.GetDoubles("intrinsics", 4);
    k.fu_px = d[0];
    k.fv_px = d[1];
    k.cu_px = d[2];
    k.cv_px = d[3];
  }
  if (v.Has("distortion_model")) {
    const std::string m = v.GetString("distortion_model");
    if (!ParseDistortionModel(m, &k.distortion)) {
      v.Fail("distortion_model", "radtan | equidistant | none", "'" + m + "'");
    }
  }
  if (v.Has("distortion_coeffs")) {
    const std::vector<double> d = v.GetDoubles("distortion_coeffs", 4);
    k.distortion_coeffs = Eigen::Vector4d(d[0], d[1], d[2], d[3]);
  }
  if (v.Has("resolution")) {
    const std::vector<int64_t> r = v.GetInts("resolution", 2);
    k.width_px = static_cast<int>(r[0]);
    k.height_px = static_cast<int>(r[1]);
  }
  if (v.Has("T_cam_imu")) {
    const Eigen::Isometry3d T = v.GetRigidTransform("T_cam_imu");
    cam->q_C_I = Eigen::Quaterniond(T.linear()).normalized();
    cam->p_C_I = T.translation();
  }
  ReadDouble(v, "pixel_noise_px", &cam->pixel_noise_px);
  ReadDouble(v, "timestamp_jitter_s", &cam->timestamp_jitter_s);
  ReadDouble(v, "margin_s", &cam->margin_s);
  ReadDouble(v, "border_px", &cam->border_px);
  ReadDouble(v, "min_depth_m", &cam->min_depth_m);
  if (v.Has("render")) cam->render = v.GetBool("render");
}

void ReadTimeOffset(const YamlView& v, TimeOffsetConfig* td) {
  CheckKeys(v, {"model", "td0_s", "rate_s_per_s", "random_walk_s_per_sqrt_s"});
  if (v.Has("model")) {
    const std::string m = v.GetString("model");
    if (!ParseTimeOffsetModel(m, &td->model)) {
      v.Fail("model", "constant | linear | random_walk", "'" + m + "'");
    }
  }
  ReadDouble(v, "td0_s", &td->td0_s);
  ReadDouble(v, "rate_s_per_s", &td->rate_s_per_s);
  ReadDouble(v, "random_walk_s_per_sqrt_s", &td->random_walk_s_per_sqrt_s);
}

void ReadLandmarks(const YamlView& v, LandmarkConfig* lm) {
  CheckKeys(v, {"layout", "room_min_m", "room_max_m", "wall_landmarks", "tag_rows", "tag_cols",
                "tag_size_m", "tag_spacing", "board_center_G_m", "board_tilt_ypr_deg",
                "features_per_frame", "spawn_min_depth_m", "spawn_max_depth_m",
                "max_track_length"});
  if (v.Has("layout")) {
    const std::string m = v.GetString("layout");
    if (!ParseLandmarkLayout(m, &lm->layout)) v.Fail("layout", "none | walls | board", "'" + m + "'");
  }
  ReadVector3(v, "room_min_m", &lm->room_min_m);
  ReadVector3(v, "room_max_m", &lm->room_max_m);
  ReadInt(v, "wall_landmarks", &lm->wall_landmarks);
  ReadInt(v, "tag_rows", &lm->tag_rows);
  ReadInt(v, "tag_cols", &lm->tag_cols);
  ReadDouble(v, "tag_size_m", &lm->tag_size_m);
  ReadDouble(v, "tag_spacing", &lm->tag_spacing);
  ReadVector3(v, "board_center_G_m", &lm->board_center_G_m);
  ReadVector3(v, "board_tilt_ypr_deg", &lm->board_tilt_ypr_deg);
  ReadInt(v, "features_per_frame", &lm->features_per_frame);
  ReadDouble(v, "spawn_min_depth_m", &lm->spawn_min_depth_m);
  ReadDouble(v, "spawn_max_depth_m", &lm->spawn_max_depth_m);
  ReadInt(v, "max_track_length", &lm->max_track_length);
}

void ReadEncoder(const YamlView& v, EncoderSimConfig* enc) {
  CheckKeys(v, {"kind", "sigma_rad", "td_s"});
  if (v.Has("kind")) {
    const std::string k = v.GetString("kind");
    if (!ParseEncoderKind(k, &enc->kind)) v.Fail("kind", "none | wheel | pantilt", "'" + k + "'");
  }
  ReadDouble(v, "sigma_rad", &enc->sigma_rad);
  ReadDouble(v, "td_s", &enc->td_s);
}

void Apply(const YamlView& root, SimulationConfig* config) {
  CheckKeys(root, {"scenario", "duration_s", "t0_ns", "trajectory", "imu", "camera",
                   "time_offset", "landmarks", "encoder"});
  if (root.Has("scenario") && root.GetString("scenario") != config->name) {
    root.Fail("scenario", "'" + config->name + "' (the scenario being overridden)",
              "'" + root.GetString("scenario") + "'");
  }
  ReadDouble(root, "duration_s", &config->duration_s);
  if (root.Has("t0_ns")) config->t0_ns = root.GetInt("t0_ns");
  if (root.Has("trajectory")) ReadTrajectory(root.Map("trajectory"), &config->trajectory);
  if (root.Has("imu")) ReadImu(root.Map("imu"), &config->imu);
  if (root.Has("camera")) ReadCamera(root.Map("camera"), &config->camera);
  if (root.Has("time_offset")) ReadTimeOffset(root.Map("time_offset"), &config->time_offset);
  if (root.Has("landmarks")) ReadLandmarks(root.Map("landmarks"), &config->landmarks);
  if (root.Has("encoder")) ReadEncoder(root.Map("encoder"), &config->encoder);
  const std::string why = config->validate();
  if (!why.empty()) throw InputError(root.file() + ": invalid simulation config: " + why);
}

// ---- emitter -------------------------------------------------------------------------

void EmitVector3(YAML::Emitter& out, const char* key, const Eigen::Vector3d& v) {
  out << YAML::Key << key << YAML::Value;
  EmitFlowSequence(out, v.data(), 3);
}

void EmitMatrix(YAML::Emitter& out, const char* key, const Eigen::MatrixXd& m) {
  out << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (int r = 0; r < m.rows(); ++r) {
    const Eigen::RowVectorXd row = m.row(r);
    EmitFlowSequence(out, row.data(), static_cast<int>(row.size()));
  }
  out << YAML::EndSeq;
}

void EmitAxis(YAML::Emitter& out, const char* key, const MotionAxis& a) {
  out << YAML::Key << key << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "offset" << YAML::Value << YamlNumber(a.offset);
  out << YAML::Key << "rate" << YAML::Value << YamlNumber(a.rate);
  out << YAML::Key << "terms" << YAML::Value << YAML::BeginSeq;
  for (const SinusoidTerm& t : a.terms) {
    const double d[3] = {t.amplitude, t.frequency_hz, t.phase_rad};
    EmitFlowSequence(out, d, 3);
  }
  out << YAML::EndSeq << YAML::EndMap;
}

}  // namespace

void ApplySimulationConfigYaml(const std::string& path, SimulationConfig* config) {
  Apply(YamlView::LoadFile(path), config);
}

void ApplySimulationConfigYamlText(const std::string& text, const std::string& name,
                                   SimulationConfig* config) {
  Apply(YamlView::FromString(text, name), config);
}

SimulationConfig LoadSimulationConfig(const std::string& path) {
  const YamlView root = YamlView::LoadFile(path);
  SimulationConfig config;
  if (root.Has("scenario")) {
    const std::string name = root.GetString("scenario");
    try {
      config = ScenarioConfig(name);
    } catch (const InputError& e) {
      throw InputError(path + ": key 'scenario': " + e.what());
    }
  }
  Apply(root, &config);
  return config;
}

std::string SimulationConfigToYaml(const SimulationConfig& c) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "scenario" << YAML::Value << c.name;
  out << YAML::Key << "duration_s" << YAML::Value << YamlNumber(c.duration_s);
  out << YAML::Key << "t0_ns" << YAML::Value << c.t0_ns;

  out << YAML::Key << "trajectory" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "position_m" << YAML::Value << YAML::BeginMap;
  EmitAxis(out, "x", c.trajectory.position_m[0]);
  EmitAxis(out, "y", c.trajectory.position_m[1]);
  EmitAxis(out, "z", c.trajectory.position_m[2]);
  out << YAML::EndMap;
  EmitAxis(out, "yaw_rad", c.trajectory.yaw_rad);
  EmitAxis(out, "pitch_rad", c.trajectory.pitch_rad);
  EmitAxis(out, "roll_rad", c.trajectory.roll_rad);
  out << YAML::Key << "yaw_follows_velocity" << YAML::Value << c.trajectory.yaw_follows_velocity;
  EmitMatrix(out, "R_Y_I", c.trajectory.R_Y_I);
  out << YAML::EndMap;

  const ImuSimConfig& imu = c.imu;
  out << YAML::Key << "imu" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rate_hz" << YAML::Value << YamlNumber(imu.rate_hz);
  out << YAML::Key << "internal_rate_hz" << YAML::Value << YamlNumber(imu.internal_rate_hz);
  out << YAML::Key << "output" << YAML::Value << (imu.average ? "average" : "decimate");
  out << YAML::Key << "gyroscope_noise_density" << YAML::Value << YamlNumber(imu.noise.gyro_noise_density);
  out << YAML::Key << "gyroscope_random_walk" << YAML::Value << YamlNumber(imu.noise.gyro_random_walk);
  out << YAML::Key << "accelerometer_noise_density" << YAML::Value
      << YamlNumber(imu.noise.accel_noise_density);
  out << YAML::Key << "accelerometer_random_walk" << YAML::Value
      << YamlNumber(imu.noise.accel_random_walk);
  EmitVector3(out, "bg0_rad_s", imu.bg0_rad_s);
  EmitVector3(out, "ba0_mps2", imu.ba0_mps2);
  out << YAML::Key << "bg0_sigma_rad_s" << YAML::Value << YamlNumber(imu.bg0_sigma_rad_s);
  out << YAML::Key << "ba0_sigma_mps2" << YAML::Value << YamlNumber(imu.ba0_sigma_mps2);
  out << YAML::Key << "gravity_mps2" << YAML::Value << YamlNumber(imu.gravity_mps2);
  out << YAML::EndMap;

  const CameraSimConfig& cam = c.camera;
  const CameraIntrinsics& k = cam.intrinsics;
  out << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "rate_hz" << YAML::Value << YamlNumber(cam.rate_hz);
  const double intr[4] = {k.fu_px, k.fv_px, k.cu_px, k.cv_px};
  out << YAML::Key << "intrinsics" << YAML::Value;
  EmitFlowSequence(out, intr, 4);
  out << YAML::Key << "distortion_model" << YAML::Value << DistortionModelName(k.distortion);
  out << YAML::Key << "distortion_coeffs" << YAML::Value;
  EmitFlowSequence(out, k.distortion_coeffs.data(), 4);
  out << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginSeq << k.width_px
      << k.height_px << YAML::EndSeq;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = cam.q_C_I.normalized().toRotationMatrix();
  T.topRightCorner<3, 1>() = cam.p_C_I;
  EmitMatrix(out, "T_cam_imu", T);
  out << YAML::Key << "pixel_noise_px" << YAML::Value << YamlNumber(cam.pixel_noise_px);
  out << YAML::Key << "timestamp_jitter_s" << YAML::Value << YamlNumber(cam.timestamp_jitter_s);
  out << YAML::Key << "margin_s" << YAML::Value << YamlNumber(cam.margin_s);
  out << YAML::Key << "border_px" << YAML::Value << YamlNumber(cam.border_px);
  out << YAML::Key << "min_depth_m" << YAML::Value << YamlNumber(cam.min_depth_m);
  out << YAML::Key << "render" << YAML::Value << cam.render;
  out << YAML::EndMap;

  const TimeOffsetConfig& td = c.time_offset;
  out << YAML::Key << "time_offset" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "model" << YAML::Value << TimeOffsetModelName(td.model);
  out << YAML::Key << "td0_s" << YAML::Value << YamlNumber(td.td0_s);
  out << YAML::Key << "rate_s_per_s" << YAML::Value << YamlNumber(td.rate_s_per_s);
  out << YAML::Key << "random_walk_s_per_sqrt_s" << YAML::Value
      << YamlNumber(td.random_walk_s_per_sqrt_s);
  out << YAML::EndMap;

  const LandmarkConfig& lm = c.landmarks;
  out << YAML::Key << "landmarks" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "layout" << YAML::Value << LandmarkLayoutName(lm.layout);
  EmitVector3(out, "room_min_m", lm.room_min_m);
  EmitVector3(out, "room_max_m", lm.room_max_m);
  out << YAML::Key << "wall_landmarks" << YAML::Value << lm.wall_landmarks;
  out << YAML::Key << "tag_rows" << YAML::Value << lm.tag_rows;
  out << YAML::Key << "tag_cols" << YAML::Value << lm.tag_cols;
  out << YAML::Key << "tag_size_m" << YAML::Value << YamlNumber(lm.tag_size_m);
  out << YAML::Key << "tag_spacing" << YAML::Value << YamlNumber(lm.tag_spacing);
  EmitVector3(out, "board_center_G_m", lm.board_center_G_m);
  EmitVector3(out, "board_tilt_ypr_deg", lm.board_tilt_ypr_deg);
  out << YAML::Key << "features_per_frame" << YAML::Value << lm.features_per_frame;
  out << YAML::Key << "spawn_min_depth_m" << YAML::Value << YamlNumber(lm.spawn_min_depth_m);
  out << YAML::Key << "spawn_max_depth_m" << YAML::Value << YamlNumber(lm.spawn_max_depth_m);
  out << YAML::Key << "max_track_length" << YAML::Value << lm.max_track_length;
  out << YAML::EndMap;

  out << YAML::Key << "encoder" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "kind" << YAML::Value << EncoderKindName(c.encoder.kind);
  out << YAML::Key << "sigma_rad" << YAML::Value << YamlNumber(c.encoder.sigma_rad);
  out << YAML::Key << "td_s" << YAML::Value << YamlNumber(c.encoder.td_s);
  out << YAML::EndMap;

  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace sim
}  // namespace tdvio
