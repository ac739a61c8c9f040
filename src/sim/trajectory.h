// Closed-form smooth trajectories for the simulator: position and yaw-pitch-roll angles are
// sums of sinusoids plus a linear term, so every derivative is exact at any double time.
// Orientation R_G_I(t) = Rz(yaw) Ry(pitch) Rx(roll) * R_Y_I, with the body rate from the
// exact ZYX Euler kinematics (no small-angle or Exp-of-a-vector approximation).
// Derivation: docs/math/simulator.md.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {
namespace sim {

/// a * sin(2 pi f t + phase).
struct SinusoidTerm {
  double amplitude = 0.0;
  double frequency_hz = 0.0;
  double phase_rad = 0.0;
};

/// f(t) = offset + rate * t + sum_k a_k sin(2 pi f_k t + phase_k).
struct MotionAxis {
  double offset = 0.0;
  double rate = 0.0;
  std::vector<SinusoidTerm> terms;

  /// (f, f', f'', f''') at t_s.
  Eigen::Vector4d Evaluate(double t_s) const;
};

/// Y is the "body" frame of the Euler angles (x forward, y left, z up when all angles are 0);
/// R_Y_I is the constant mounting of the IMU in Y. The default mounting puts the IMU z axis
/// (about the camera's optical axis with EuRoC's T_C_I) forward and the IMU x axis up, so the
/// camera looks along Y's x axis, right-handed with its y axis down.
struct TrajectoryConfig {
  std::array<MotionAxis, 3> position_m;  ///< p_G_I x, y, z [m]
  MotionAxis yaw_rad, pitch_rad, roll_rad;
  /// yaw = atan2(v_y, v_x) + yaw_rad(t): the body heads along the horizontal velocity.
  bool yaw_follows_velocity = false;
  Eigen::Matrix3d R_Y_I = DefaultMounting();

  static Eigen::Matrix3d DefaultMounting();
  /// "" when valid, else the reason (finite values, R_Y_I a rotation, |pitch| < 80 deg is
  /// the caller's business: checked by SimulationConfig over the duration).
  std::string validate() const;
};

/// The true IMU state at one instant; all derivatives exact.
struct TrajectoryState {
  double t_s = 0.0;
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_G_I = Eigen::Vector3d::Zero();  ///< kinematic acceleration (no gravity)
  Eigen::Matrix3d R_G_I = Eigen::Matrix3d::Identity();
  Eigen::Vector3d w_I = Eigen::Vector3d::Zero();     ///< angular rate of I wrt G, in I
  Eigen::Vector3d dw_I = Eigen::Vector3d::Zero();    ///< d/dt w_I

  Eigen::Quaterniond q_G_I() const { return Eigen::Quaterniond(R_G_I).normalized(); }
  Eigen::Isometry3d T_G_I() const;
};

class Trajectory {
 public:
  explicit Trajectory(TrajectoryConfig config);
  const TrajectoryConfig& config() const { return config_; }

  TrajectoryState Evaluate(double t_s) const;

  /// Euler angles (yaw, pitch, roll) and their first two derivatives at t_s (rows: value,
  /// first, second derivative), including the velocity heading when enabled.
  Eigen::Matrix3d EulerAngles(double t_s) const;

 private:
  TrajectoryConfig config_;
};

/// Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d RotationFromYpr(double yaw_rad, double pitch_rad, double roll_rad);

}  // namespace sim
}  // namespace tdvio
