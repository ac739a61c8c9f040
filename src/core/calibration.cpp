#include "tdvio/core/calibration.h"

#include <cmath>
#include <sstream>

namespace tdvio {

bool ParseDistortionModel(const std::string& name, DistortionModel* model) {
  if (name == "none") {
    *model = DistortionModel::kNone;
  } else if (name == "radtan" || name == "radial-tangential") {
    *model = DistortionModel::kRadtan;
  } else if (name == "equidistant" || name == "equi" || name == "fisheye") {
    *model = DistortionModel::kEquidistant;
  } else {
    return false;
  }
  return true;
}

std::string DistortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kNone: return "none";
    case DistortionModel::kRadtan: return "radtan";
    case DistortionModel::kEquidistant: return "equidistant";
  }
  return "none";
}

std::string CameraIntrinsics::validate() const {
  std::ostringstream why;
  if (!(std::isfinite(fu_px) && std::isfinite(fv_px) && fu_px > 0 && fv_px > 0)) {
    why << "focal lengths must be finite and positive (got fu=" << fu_px << ", fv=" << fv_px << ")";
  } else if (!(std::isfinite(cu_px) && std::isfinite(cv_px))) {
    why << "principal point must be finite";
  } else if (!distortion_coeffs.allFinite()) {
    why << "distortion coefficients must be finite";
  } else if (width_px <= 0 || height_px <= 0) {
    why << "resolution must be positive (got " << width_px << "x" << height_px << ")";
  }
  return why.str();
}

Eigen::Isometry3d CameraImuCalibration::T_C_I() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q_C_I.toRotationMatrix();
  T.translation() = p_C_I;
  return T;
}

void CameraImuCalibration::set_T_C_I(const Eigen::Isometry3d& T_C_I) {
  q_C_I = Eigen::Quaterniond(T_C_I.linear()).normalized();
  p_C_I = T_C_I.translation();
}

std::string ImuNoise::validate() const {
  std::ostringstream why;
  const double v[4] = {gyro_noise_density, gyro_random_walk, accel_noise_density, accel_random_walk};
  const char* names[4] = {"gyroscope_noise_density", "gyroscope_random_walk",
                          "accelerometer_noise_density", "accelerometer_random_walk"};
  for (int i = 0; i < 4; ++i) {
    if (!(std::isfinite(v[i]) && v[i] > 0)) {
      why << names[i] << " must be finite and positive (got " << v[i] << ")";
      return why.str();
    }
  }
  if (!(std::isfinite(rate_hz) && rate_hz > 0)) {
    why << "update_rate must be finite and positive (got " << rate_hz << ")";
  }
  return why.str();
}

}  // namespace tdvio
