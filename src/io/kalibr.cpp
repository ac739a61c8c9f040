// Kalibr camchain / imu / aprilgrid files (see tdvio/io/kalibr.h).
#include "tdvio/io/kalibr.h"

#include <cmath>

#include "tdvio/core/error.h"
#include "io/csv.h"
#include "io/yaml_util.h"

namespace tdvio {
namespace {

/// Tolerance on |R^T R - I| of T_cam_imu (Kalibr prints ~12 significant digits).
constexpr double kRotationTolerance = 1e-5;

/// A double in a form that reads back exactly and that YAML 1.1 readers (PyYAML, used by
/// Kalibr) also see as a float: always with a '.', e.g. "1.0e-05", "2.0".
std::string YamlDouble(double v) {
  std::string s = YamlNumber(v);
  const size_t e = s.find('e');
  if (s.find('.') == std::string::npos) {
    if (e == std::string::npos) {
      s += ".0";
    } else {
      s.insert(e, ".0");
    }
  }
  return s;
}

template <typename Vec>
std::string YamlList(const Vec& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i > 0) s += ", ";
    s += YamlDouble(v[i]);
  }
  return s + "]";
}

CameraIntrinsics ReadIntrinsics(const YamlView& cam) {
  const std::string model = cam.GetString("camera_model");
  if (model != "pinhole") cam.Fail("camera_model", "'pinhole'", "'" + model + "'");
  CameraIntrinsics in;
  const std::string dist = cam.GetString("distortion_model");
  if (!ParseDistortionModel(dist, &in.distortion)) {
    cam.Fail("distortion_model", "one of radtan, equidistant, none", "'" + dist + "'");
  }
  const std::vector<double> k = cam.GetDoubles("intrinsics", 4);
  in.fu_px = k[0];
  in.fv_px = k[1];
  in.cu_px = k[2];
  in.cv_px = k[3];
  const bool none = in.distortion == DistortionModel::kNone;
  const bool empty_coeffs = !cam.Has("distortion_coeffs") ||
                            (cam.node()["distortion_coeffs"].IsSequence() &&
                             cam.node()["distortion_coeffs"].size() == 0);
  if (!(none && empty_coeffs)) {
    const std::vector<double> d = cam.GetDoubles("distortion_coeffs", 4);
    in.distortion_coeffs = Eigen::Vector4d(d[0], d[1], d[2], d[3]);
  }
  const std::vector<int64_t> res = cam.GetInts("resolution", 2);
  in.width_px = static_cast<int>(res[0]);
  in.height_px = static_cast<int>(res[1]);
  const std::string why = in.validate();
  if (!why.empty()) throw InputError(cam.file() + ": camera '" + cam.path() + "': " + why);
  return in;
}

void CheckNonNegative(const YamlView& v, const std::string& key, double x) {
  if (!(x >= 0)) v.Fail(key, "a non-negative sigma", std::to_string(x));
}

}  // namespace

KalibrCamchainEntry ReadKalibrCamchainEntry(const std::string& path, const std::string& camera) {
  const YamlView root = YamlView::LoadFile(path);
  const YamlView cam = root.Map(camera);
  KalibrCamchainEntry out;
  out.calib.intrinsics = ReadIntrinsics(cam);
  if (cam.Has("T_cam_imu")) {
    out.has_T_cam_imu = true;
    out.calib.set_T_C_I(cam.GetRigidTransform("T_cam_imu", kRotationTolerance));
  }
  if (cam.Has("timeshift_cam_imu")) {
    out.has_timeshift = true;
    out.calib.td_s = cam.GetDouble("timeshift_cam_imu");
  }
  if (cam.Has("T_cam_imu_sigma") || cam.Has("timeshift_cam_imu_sigma")) {
    CameraImuSigmas s;
    s.td_sigma_s = cam.GetDouble("timeshift_cam_imu_sigma", 0.0);
    CheckNonNegative(cam, "timeshift_cam_imu_sigma", s.td_sigma_s);
    if (cam.Has("T_cam_imu_sigma")) {
      const YamlView sig = cam.Map("T_cam_imu_sigma");
      const std::vector<double> r = sig.GetDoubles("rot_rad", 3);
      const std::vector<double> t = sig.GetDoubles("trans_m", 3);
      for (int i = 0; i < 3; ++i) {
        CheckNonNegative(sig, "rot_rad", r[i]);
        CheckNonNegative(sig, "trans_m", t[i]);
        s.rot_sigma_rad[i] = r[i];
        s.trans_sigma_m[i] = t[i];
      }
    }
    out.sigmas = s;
  }
  return out;
}

CameraImuCalibration LoadKalibrCamchain(const std::string& path, const std::string& camera,
                                        bool* has_T_cam_imu) {
  KalibrCamchainEntry e = ReadKalibrCamchainEntry(path, camera);
  if (has_T_cam_imu != nullptr) *has_T_cam_imu = e.has_T_cam_imu;
  return e.calib;
}

CameraImuCalibration LoadInitialCamchain(const std::string& path) {
  bool has_T = false;
  const CameraImuCalibration calib = LoadKalibrCamchain(path, "cam0", &has_T);
  if (!has_T) {
    throw InputError(path + ": key 'cam0/T_cam_imu': an initial guess of T_cam_imu is needed");
  }
  return calib;
}

void WriteKalibrCamchain(const std::string& path, const CameraImuCalibration& calib,
                         const std::optional<CameraImuSigmas>& sigmas,
                         const std::string& camera) {
  const CameraIntrinsics& in = calib.intrinsics;
  const std::string why = in.validate();
  if (!why.empty()) throw InputError(path + ": cannot write camera '" + camera + "': " + why);
  if (!std::isfinite(calib.td_s) || !calib.p_C_I.allFinite() ||
      !calib.q_C_I.coeffs().allFinite()) {
    throw InputError(path + ": cannot write camera '" + camera +
                     "': non-finite extrinsics or time offset");
  }
  std::string s;
  s += "# Camera-IMU calibration written by tdvio (Kalibr camchain-imucam keys).\n";
  s += "# T_cam_imu maps IMU-frame points into the camera frame (T_C_I);\n";
  s += "# timeshift_cam_imu: t_imu = t_cam + timeshift [s].\n";
  s += camera + ":\n";
  s += "  camera_model: pinhole\n";
  s += "  intrinsics: " + YamlList(Eigen::Vector4d(in.fu_px, in.fv_px, in.cu_px, in.cv_px)) +
       "\n";
  s += "  distortion_model: " + DistortionModelName(in.distortion) + "\n";
  s += "  distortion_coeffs: " + YamlList(in.distortion_coeffs) + "\n";
  s += "  resolution: [" + std::to_string(in.width_px) + ", " + std::to_string(in.height_px) +
       "]\n";
  const Eigen::Matrix4d T = calib.T_C_I().matrix();
  s += "  T_cam_imu:\n";
  for (int i = 0; i < 4; ++i) {
    s += "  - " + YamlList(Eigen::RowVector4d(T.row(i))) + "\n";
  }
  s += "  timeshift_cam_imu: " + YamlDouble(calib.td_s) + "\n";
  if (sigmas) {
    s += "  # 1-sigma: rotation error of T_cam_imu [rad] and translation [m]; timeshift [s].\n";
    s += "  T_cam_imu_sigma:\n";
    s += "    rot_rad: " + YamlList(sigmas->rot_sigma_rad) + "\n";
    s += "    trans_m: " + YamlList(sigmas->trans_sigma_m) + "\n";
    s += "  timeshift_cam_imu_sigma: " + YamlDouble(sigmas->td_sigma_s) + "\n";
  }
  csv::WriteStringToFile(path, s);
}

ImuNoise LoadKalibrImu(const std::string& path) {
  const YamlView root = YamlView::LoadFile(path);
  const YamlView imu = (!root.Has("accelerometer_noise_density") && root.Has("imu0"))
                           ? root.Map("imu0")
                           : root;
  ImuNoise n;
  n.accel_noise_density = imu.GetDouble("accelerometer_noise_density");
  n.accel_random_walk = imu.GetDouble("accelerometer_random_walk");
  n.gyro_noise_density = imu.GetDouble("gyroscope_noise_density");
  n.gyro_random_walk = imu.GetDouble("gyroscope_random_walk");
  n.rate_hz = imu.GetDouble("update_rate");
  const std::string why = n.validate();
  if (!why.empty()) throw InputError(path + ": " + why);
  return n;
}

AprilGridTarget LoadAprilGrid(const std::string& path) {
  const YamlView root = YamlView::LoadFile(path);
  const std::string type = root.GetString("target_type");
  if (type != "aprilgrid") root.Fail("target_type", "'aprilgrid'", "'" + type + "'");
  AprilGridTarget g;
  const int64_t rows = root.GetInt("tagRows"), cols = root.GetInt("tagCols");
  if (rows <= 0 || rows > 10000) root.Fail("tagRows", "a positive tag count", std::to_string(rows));
  if (cols <= 0 || cols > 10000) root.Fail("tagCols", "a positive tag count", std::to_string(cols));
  g.tag_rows = static_cast<int>(rows);
  g.tag_cols = static_cast<int>(cols);
  g.tag_size_m = root.GetDouble("tagSize");
  g.tag_spacing_ratio = root.GetDouble("tagSpacing");
  g.tag_family = root.GetString("tagFamily", "tag36h11");
  const std::string why = g.validate();
  if (!why.empty()) throw InputError(path + ": " + why);
  return g;
}

void WriteKalibrAprilGrid(const std::string& path, const AprilGridTarget& target) {
  const std::string why = target.validate();
  if (!why.empty()) throw InputError(path + ": cannot write the aprilgrid target: " + why);
  std::string s;
  s += "# Kalibr AprilGrid target written by tdvio: tagSize [m], tagSpacing = gap / tagSize.\n";
  s += "target_type: 'aprilgrid'\n";
  s += "tagCols: " + std::to_string(target.tag_cols) + "\n";
  s += "tagRows: " + std::to_string(target.tag_rows) + "\n";
  s += "tagSize: " + YamlDouble(target.tag_size_m) + "\n";
  s += "tagSpacing: " + YamlDouble(target.tag_spacing_ratio) + "\n";
  s += "tagFamily: " + target.tag_family + "\n";
  csv::WriteStringToFile(path, s);
}

}  // namespace tdvio
