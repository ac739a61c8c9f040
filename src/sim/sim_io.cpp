#include "sim/sim_io.h"

#include <filesystem>

#include <yaml-cpp/yaml.h>

#include "tdvio/core/error.h"
#include "tdvio/io/dataset.h"
#include "io/csv.h"
#include "io/yaml_util.h"
#include "sim/encoder_sim.h"

namespace tdvio {
namespace sim {

namespace {

void EmitMatrix4(YAML::Emitter& out, const char* key, const Eigen::Matrix4d& m) {
  out << YAML::Key << key << YAML::Value << YAML::BeginSeq;
  for (int r = 0; r < 4; ++r) {
    const double row[4] = {m(r, 0), m(r, 1), m(r, 2), m(r, 3)};
    EmitFlowSequence(out, row, 4);
  }
  out << YAML::EndSeq;
}

// Kalibr camera keys (camera_model .. resolution) into the current map.
void EmitIntrinsics(YAML::Emitter& out, const CameraIntrinsics& k) {
  const double intr[4] = {k.fu_px, k.fv_px, k.cu_px, k.cv_px};
  out << YAML::Key << "camera_model" << YAML::Value << "pinhole";
  out << YAML::Key << "intrinsics" << YAML::Value;
  EmitFlowSequence(out, intr, 4);
  out << YAML::Key << "distortion_model" << YAML::Value << DistortionModelName(k.distortion);
  out << YAML::Key << "distortion_coeffs" << YAML::Value;
  EmitFlowSequence(out, k.distortion_coeffs.data(), 4);
  out << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginSeq << k.width_px
      << k.height_px << YAML::EndSeq;
}

Eigen::Matrix4d Matrix(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
  T.topRightCorner<3, 1>() = p;
  return T;
}

void WriteText(const std::string& path, const std::string& text) {
  csv::WriteStringToFile(path, text);
}

}  // namespace

std::string TruthToYaml(const SimTruth& t) {
  YAML::Emitter out;
  out << YAML::Comment("True values of this simulated run (for evaluation only; never an input).");
  out << YAML::BeginMap;
  out << YAML::Key << "scenario" << YAML::Value << t.scenario;
  out << YAML::Key << "timeshift_cam_imu" << YAML::Value << YamlNumber(t.calib.td_s)
      << YAML::Comment("[s], t_imu = t_cam + td, of the first frame");
  EmitMatrix4(out, "T_cam_imu", Matrix(t.calib.q_C_I, t.calib.p_C_I));
  out << YAML::Key << "cam0" << YAML::Value << YAML::BeginMap;
  EmitIntrinsics(out, t.calib.intrinsics);
  out << YAML::EndMap;
  out << YAML::Key << "imu" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "update_rate" << YAML::Value << YamlNumber(t.noise.rate_hz);
  out << YAML::Key << "accelerometer_noise_density" << YAML::Value << YamlNumber(t.noise.accel_noise_density);
  out << YAML::Key << "accelerometer_random_walk" << YAML::Value << YamlNumber(t.noise.accel_random_walk);
  out << YAML::Key << "gyroscope_noise_density" << YAML::Value << YamlNumber(t.noise.gyro_noise_density);
  out << YAML::Key << "gyroscope_random_walk" << YAML::Value << YamlNumber(t.noise.gyro_random_walk);
  out << YAML::Key << "gravity_mps2" << YAML::Value << YamlNumber(t.gravity_mps2);
  out << YAML::EndMap;
  out << YAML::Key << "bg0_rad_s" << YAML::Value;
  EmitFlowSequence(out, t.bg0_rad_s.data(), 3);
  out << YAML::Key << "ba0_mps2" << YAML::Value;
  EmitFlowSequence(out, t.ba0_mps2.data(), 3);
  out << YAML::Key << "pixel_noise_px" << YAML::Value << YamlNumber(t.pixel_noise_px);
  out << YAML::Key << "landmark_frame" << YAML::Value << t.landmark_frame;
  const Eigen::Quaterniond q_G_B(t.T_G_B.linear());
  EmitMatrix4(out, "T_G_B", Matrix(q_G_B, t.T_G_B.translation()));
  out << YAML::Key << "t0_ns" << YAML::Value << t.t0_ns;
  out << YAML::Key << "td_model" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "model" << YAML::Value << TimeOffsetModelName(t.td_model.model);
  out << YAML::Key << "td0_s" << YAML::Value << YamlNumber(t.td_model.td0_s);
  out << YAML::Key << "rate_s_per_s" << YAML::Value << YamlNumber(t.td_model.rate_s_per_s);
  out << YAML::Key << "random_walk_s_per_sqrt_s" << YAML::Value
      << YamlNumber(t.td_model.random_walk_s_per_sqrt_s);
  out << YAML::EndMap;
  out << YAML::Key << "frame_td_s" << YAML::Value;
  EmitFlowSequence(out, t.frame_td_s.data(), static_cast<int>(t.frame_td_s.size()));
  if (t.encoder.kind != EncoderSimConfig::Kind::kNone) {
    out << YAML::Key << "encoder" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "kind" << YAML::Value << EncoderKindName(t.encoder.kind);
    out << YAML::Key << "file" << YAML::Value << EncoderCsvPath(t.encoder.kind);
    out << YAML::Key << "sigma_rad" << YAML::Value << YamlNumber(t.encoder.sigma_rad);
    out << YAML::Key << "td_s" << YAML::Value << YamlNumber(t.encoder.td_s)
        << YAML::Comment("[s], the encoder's clock: t_imu = t_enc + td_s");
    out << YAML::Key << "timeshift_cam_encoder" << YAML::Value
        << YamlNumber(t.calib.td_s - t.encoder.td_s)
        << YAML::Comment("[s], t_enc = t_cam + td, of the first frame (tdvio_tdicp's td)");
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = t.q_C_E.normalized().toRotationMatrix();
    EmitMatrix4(out, "T_cam_encoder", T);
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void WriteSimulatedRun(const std::string& dir, const SimulatedRun& run) {
  csv::MakeDirectories(dir);
  WriteDataset(dir, run.dataset);
  const SimTruth& t = run.truth;
  if (t.encoder.kind != EncoderSimConfig::Kind::kNone) {
    const std::filesystem::path csv = std::filesystem::path(dir) / EncoderCsvPath(t.encoder.kind);
    csv::MakeParentDirectories(csv.string());
    WriteEncoderCsv(csv.string(), run.encoder,
                    t.encoder.kind == EncoderSimConfig::Kind::kWheel ? 1 : 2);
  }
  WriteText(dir + "/truth.yaml", TruthToYaml(t));

  {
    YAML::Emitter out;
    out << YAML::Comment("Kalibr camera intrinsics of the simulated cam0 (no extrinsics).");
    out << YAML::BeginMap << YAML::Key << "cam0" << YAML::Value << YAML::BeginMap;
    EmitIntrinsics(out, t.calib.intrinsics);
    out << YAML::EndMap << YAML::EndMap;
    WriteText(dir + "/camera-intrinsics.yaml", std::string(out.c_str()) + "\n");
  }
  {
    YAML::Emitter out;
    out << YAML::Comment("Kalibr camchain with the TRUE extrinsics and time shift of the "
                         "simulation (evaluation only).");
    out << YAML::BeginMap << YAML::Key << "cam0" << YAML::Value << YAML::BeginMap;
    EmitIntrinsics(out, t.calib.intrinsics);
    EmitMatrix4(out, "T_cam_imu", Matrix(t.calib.q_C_I, t.calib.p_C_I));
    out << YAML::Key << "timeshift_cam_imu" << YAML::Value << YamlNumber(t.calib.td_s);
    out << YAML::Key << "rostopic" << YAML::Value << "/cam0/image_raw";
    out << YAML::EndMap << YAML::EndMap;
    WriteText(dir + "/camchain-imucam.yaml", std::string(out.c_str()) + "\n");
  }
  {
    YAML::Emitter out;
    out << YAML::Comment("Kalibr imu.yaml of the simulated IMU.");
    out << YAML::BeginMap;
    out << YAML::Key << "rostopic" << YAML::Value << "/imu0";
    out << YAML::Key << "update_rate" << YAML::Value << YamlNumber(t.noise.rate_hz);
    out << YAML::Key << "accelerometer_noise_density" << YAML::Value
        << YamlNumber(t.noise.accel_noise_density);
    out << YAML::Key << "accelerometer_random_walk" << YAML::Value << YamlNumber(t.noise.accel_random_walk);
    out << YAML::Key << "gyroscope_noise_density" << YAML::Value << YamlNumber(t.noise.gyro_noise_density);
    out << YAML::Key << "gyroscope_random_walk" << YAML::Value << YamlNumber(t.noise.gyro_random_walk);
    out << YAML::EndMap;
    WriteText(dir + "/imu.yaml", std::string(out.c_str()) + "\n");
  }
}

SimTruth ReadTruthYaml(const std::string& path) {
  const YamlView root = YamlView::LoadFile(path);
  SimTruth t;
  t.scenario = root.GetString("scenario", "");
  t.calib.td_s = root.GetDouble("timeshift_cam_imu");
  t.calib.set_T_C_I(root.GetRigidTransform("T_cam_imu"));
  const YamlView cam = root.Map("cam0");
  const std::vector<double> k = cam.GetDoubles("intrinsics", 4);
  CameraIntrinsics& in = t.calib.intrinsics;
  in.fu_px = k[0];
  in.fv_px = k[1];
  in.cu_px = k[2];
  in.cv_px = k[3];
  const std::string model = cam.GetString("distortion_model");
  if (!ParseDistortionModel(model, &in.distortion)) {
    cam.Fail("distortion_model", "radtan | equidistant | none", "'" + model + "'");
  }
  const std::vector<double> d = cam.GetDoubles("distortion_coeffs", 4);
  in.distortion_coeffs = Eigen::Vector4d(d[0], d[1], d[2], d[3]);
  const std::vector<int64_t> res = cam.GetInts("resolution", 2);
  in.width_px = static_cast<int>(res[0]);
  in.height_px = static_cast<int>(res[1]);
  const YamlView imu = root.Map("imu");
  t.noise.rate_hz = imu.GetDouble("update_rate");
  t.noise.accel_noise_density = imu.GetDouble("accelerometer_noise_density");
  t.noise.accel_random_walk = imu.GetDouble("accelerometer_random_walk");
  t.noise.gyro_noise_density = imu.GetDouble("gyroscope_noise_density");
  t.noise.gyro_random_walk = imu.GetDouble("gyroscope_random_walk");
  t.gravity_mps2 = imu.GetDouble("gravity_mps2", 9.81);
  const std::vector<double> bg = root.GetDoubles("bg0_rad_s", 3);
  const std::vector<double> ba = root.GetDoubles("ba0_mps2", 3);
  t.bg0_rad_s = Eigen::Vector3d(bg[0], bg[1], bg[2]);
  t.ba0_mps2 = Eigen::Vector3d(ba[0], ba[1], ba[2]);
  t.pixel_noise_px = root.GetDouble("pixel_noise_px");
  t.landmark_frame = root.GetString("landmark_frame");
  if (t.landmark_frame != "world" && t.landmark_frame != "board") {
    root.Fail("landmark_frame", "'world' or 'board'", "'" + t.landmark_frame + "'");
  }
  t.T_G_B = root.GetRigidTransform("T_G_B");
  t.t0_ns = root.GetInt("t0_ns");
  const YamlView td = root.Map("td_model");
  const std::string td_model = td.GetString("model");
  if (!ParseTimeOffsetModel(td_model, &t.td_model.model)) {
    td.Fail("model", "constant | linear | random_walk", "'" + td_model + "'");
  }
  t.td_model.td0_s = td.GetDouble("td0_s");
  t.td_model.rate_s_per_s = td.GetDouble("rate_s_per_s");
  t.td_model.random_walk_s_per_sqrt_s = td.GetDouble("random_walk_s_per_sqrt_s");
  t.frame_td_s = root.GetDoubles("frame_td_s");
  if (root.Has("encoder")) {
    const YamlView e = root.Map("encoder");
    const std::string kind = e.GetString("kind");
    if (!ParseEncoderKind(kind, &t.encoder.kind)) e.Fail("kind", "none | wheel | pantilt", "'" + kind + "'");
    t.encoder.sigma_rad = e.GetDouble("sigma_rad");
    t.encoder.td_s = e.GetDouble("td_s");
    t.q_C_E = Eigen::Quaterniond(e.GetRigidTransform("T_cam_encoder").linear()).normalized();
  }
  return t;
}

}  // namespace sim
}  // namespace tdvio
