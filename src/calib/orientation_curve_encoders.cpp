#include "calib/orientation_curve_encoders.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "tdvio/core/error.h"
#include "math/mrp.h"

namespace tdvio {
namespace {

constexpr double kFixedAxisVariance_rad2 = 1e-12;

void Check(const std::vector<EncoderSample>& s, double sigma_rad, const char* what) {
  if (!(sigma_rad > 0) || !std::isfinite(sigma_rad)) {
    throw InputError(std::string(what) + " curve: the encoder sigma must be finite and > 0");
  }
  for (size_t i = 1; i < s.size(); ++i) {
    if (s[i].t_ns <= s[i - 1].t_ns) {
      throw InputError(std::string(what) + " curve: stamps not increasing at sample " +
                       std::to_string(i));
    }
  }
}

}  // namespace

OrientationCurve YawCurve(const std::vector<EncoderSample>& yaw, double sigma_rad) {
  Check(yaw, sigma_rad, "yaw");
  OrientationCurve c;
  for (const EncoderSample& e : yaw) {
    OrientationSample s;
    s.t_ns = e.t_ns;
    s.rho = mrp::Canonical(Eigen::Vector3d(0.0, 0.0, std::tan(e.angles_rad(0) / 4.0)));  // eq. 4
    s.cov_rad2 = kFixedAxisVariance_rad2 * Eigen::Matrix3d::Identity();
    s.cov_rad2(2, 2) = sigma_rad * sigma_rad;
    c.push_back(s);
  }
  return c;
}

OrientationCurve PanTiltCurve(const std::vector<EncoderSample>& pan_tilt, double sigma_rad) {
  Check(pan_tilt, sigma_rad, "pan-tilt");
  OrientationCurve c;
  for (const EncoderSample& e : pan_tilt) {
    const double pan = e.angles_rad(0), tilt = e.angles_rad(1);
    const Eigen::Matrix3d Ry = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Matrix3d R = Eigen::AngleAxisd(pan, Eigen::Vector3d::UnitZ()).toRotationMatrix() * Ry;
    // Rz(pan + dp) Ry(tilt + dt) = R Exp(Ry^T e_z dp + e_y dt): right perturbation.
    const Eigen::Vector3d a_pan = Ry.transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d a_tilt = Eigen::Vector3d::UnitY();
    OrientationSample s;
    s.t_ns = e.t_ns;
    s.rho = mrp::FromRotationMatrix(R);
    s.cov_rad2 = sigma_rad * sigma_rad * (a_pan * a_pan.transpose() + a_tilt * a_tilt.transpose()) +
                 kFixedAxisVariance_rad2 * Eigen::Matrix3d::Identity();
    c.push_back(s);
  }
  return c;
}

OrientationCurve EncoderCurve(TdIcpSensor sensor, const std::vector<EncoderSample>& samples,
                              double sigma_rad) {
  if (sensor == TdIcpSensor::kWheelYaw) return YawCurve(samples, sigma_rad);
  if (sensor == TdIcpSensor::kPanTilt) return PanTiltCurve(samples, sigma_rad);
  throw InputError("encoder curve: the IMU is not an encoder");
}

}  // namespace tdvio
