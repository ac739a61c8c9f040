#include "sim/trajectory.h"

#include <cmath>
#include <sstream>

namespace tdvio {
namespace sim {

namespace {
constexpr double kTwoPi = 6.283185307179586476925;

bool AxisFinite(const MotionAxis& axis) {
  if (!std::isfinite(axis.offset) || !std::isfinite(axis.rate)) return false;
  for (const SinusoidTerm& term : axis.terms) {
    if (!std::isfinite(term.amplitude) || !std::isfinite(term.frequency_hz) ||
        !std::isfinite(term.phase_rad)) {
      return false;
    }
  }
  return true;
}
}  // namespace

Eigen::Vector4d MotionAxis::Evaluate(double t_s) const {
  Eigen::Vector4d f(offset + rate * t_s, rate, 0.0, 0.0);
  for (const SinusoidTerm& term : terms) {
    const double w = kTwoPi * term.frequency_hz;
    const double s = std::sin(w * t_s + term.phase_rad);
    const double c = std::cos(w * t_s + term.phase_rad);
    const double a = term.amplitude;
    f(0) += a * s;
    f(1) += a * w * c;
    f(2) -= a * w * w * s;
    f(3) -= a * w * w * w * c;
  }
  return f;
}

Eigen::Matrix3d TrajectoryConfig::DefaultMounting() {
  // Columns are the IMU axes in Y: x_I = z_Y (up), y_I = -y_Y (right), z_I = x_Y (forward).
  Eigen::Matrix3d R;
  R << 0, 0, 1,
       0, -1, 0,
       1, 0, 0;
  return R;
}

std::string TrajectoryConfig::validate() const {
  std::ostringstream why;
  const char* names[6] = {"position_m.x", "position_m.y", "position_m.z",
                          "yaw_rad", "pitch_rad", "roll_rad"};
  const MotionAxis* axes[6] = {&position_m[0], &position_m[1], &position_m[2],
                               &yaw_rad, &pitch_rad, &roll_rad};
  for (int i = 0; i < 6; ++i) {
    if (!AxisFinite(*axes[i])) {
      why << "trajectory." << names[i] << " has a non-finite value";
      return why.str();
    }
  }
  if (!R_Y_I.allFinite() ||
      (R_Y_I.transpose() * R_Y_I - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      R_Y_I.determinant() < 0) {
    why << "trajectory.R_Y_I must be a rotation matrix (orthonormal, det +1)";
  }
  return why.str();
}

Eigen::Isometry3d TrajectoryState::T_G_I() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_G_I;
  T.translation() = p_G_I;
  return T;
}

Eigen::Matrix3d RotationFromYpr(double yaw_rad, double pitch_rad, double roll_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Trajectory::Trajectory(TrajectoryConfig config) : config_(std::move(config)) {}

Eigen::Matrix3d Trajectory::EulerAngles(double t_s) const {
  const Eigen::Vector4d yaw = config_.yaw_rad.Evaluate(t_s);
  const Eigen::Vector4d pitch = config_.pitch_rad.Evaluate(t_s);
  const Eigen::Vector4d roll = config_.roll_rad.Evaluate(t_s);
  Eigen::Matrix3d e;  // columns yaw, pitch, roll; rows value, d/dt, d2/dt2
  e.col(0) = yaw.head<3>();
  e.col(1) = pitch.head<3>();
  e.col(2) = roll.head<3>();
  if (config_.yaw_follows_velocity) {
    const Eigen::Vector4d x = config_.position_m[0].Evaluate(t_s);
    const Eigen::Vector4d y = config_.position_m[1].Evaluate(t_s);
    // heading h = atan2(vy, vx); h' = n / d with n = vx ay - vy ax, d = vx^2 + vy^2;
    // n' = vx jy - vy jx, d' = 2 (vx ax + vy ay), h'' = (n' d - n d') / d^2.
    const double vx = x(1), ax = x(2), jx = x(3);
    const double vy = y(1), ay = y(2), jy = y(3);
    const double d = vx * vx + vy * vy;
    if (d > 1e-18) {
      const double n = vx * ay - vy * ax;
      const double dn = vx * jy - vy * jx;
      const double dd = 2.0 * (vx * ax + vy * ay);
      e(0, 0) += std::atan2(vy, vx);
      e(1, 0) += n / d;
      e(2, 0) += (dn * d - n * dd) / (d * d);
    }
  }
  return e;
}

TrajectoryState Trajectory::Evaluate(double t_s) const {
  TrajectoryState s;
  s.t_s = t_s;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector4d f = config_.position_m[i].Evaluate(t_s);
    s.p_G_I(i) = f(0);
    s.v_G_I(i) = f(1);
    s.a_G_I(i) = f(2);
  }
  const Eigen::Matrix3d e = EulerAngles(t_s);
  const double psi = e(0, 0), dpsi = e(1, 0), ddpsi = e(2, 0);
  const double th = e(0, 1), dth = e(1, 1), ddth = e(2, 1);
  const double ph = e(0, 2), dph = e(1, 2), ddph = e(2, 2);
  const double sth = std::sin(th), cth = std::cos(th);
  const double sph = std::sin(ph), cph = std::cos(ph);

  const Eigen::Matrix3d R_G_Y = RotationFromYpr(psi, th, ph);
  s.R_G_I = R_G_Y * config_.R_Y_I;

  // Body rate of Y (in Y) for R = Rz(psi) Ry(theta) Rx(phi):
  //   w = phi' e_x + theta' Rx^T e_y + psi' Rx^T Ry^T e_z.
  Eigen::Vector3d w_Y(dph - dpsi * sth,
                      dth * cph + dpsi * cth * sph,
                      -dth * sph + dpsi * cth * cph);
  // Its exact time derivative (product rule on the expression above).
  Eigen::Vector3d dw_Y(
      ddph - ddpsi * sth - dpsi * dth * cth,
      ddth * cph - dth * dph * sph + ddpsi * cth * sph - dpsi * dth * sth * sph +
          dpsi * dph * cth * cph,
      -ddth * sph - dth * dph * cph + ddpsi * cth * cph - dpsi * dth * sth * cph -
          dpsi * dph * cth * sph);
  // R_G_I = R_G_Y R_Y_I with R_Y_I constant: w_I = R_Y_I^T w_Y.
  s.w_I = config_.R_Y_I.transpose() * w_Y;
  s.dw_I = config_.R_Y_I.transpose() * dw_Y;
  return s;
}

}  // namespace sim
}  // namespace tdvio
