// Test helper (filter engineer): an analytic, smooth IMU trajectory with exact IMU
// measurements, and map observations, for propagation / update / estimator tests that do
// not depend on the simulator module. Rotation R_G_I = Rz(a) Ry(b) Rx(c) with sinusoidal
// angles; position sinusoidal. Body rate and specific force are exact (no differencing).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/time.h"
#include "tdvio/core/types.h"
#include "state/imu_state.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace testing_motion {

struct Motion {
  double scale = 1.0;  ///< 0: static at the origin, level
  double gravity = 9.81;

  // angles and their first derivatives
  void Angles(double t, Eigen::Vector3d* ang, Eigen::Vector3d* dang) const {
    const double s = scale;
    *ang = s * Eigen::Vector3d(0.5 * std::sin(0.7 * t), 0.3 * std::sin(1.1 * t + 0.5),
                               0.4 * std::sin(0.9 * t + 1.0));
    *dang = s * Eigen::Vector3d(0.35 * std::cos(0.7 * t), 0.33 * std::cos(1.1 * t + 0.5),
                                0.36 * std::cos(0.9 * t + 1.0));
  }
  Eigen::Matrix3d R_G_I(double t) const {
    Eigen::Vector3d a, da;
    Angles(t, &a, &da);
    return (Eigen::AngleAxisd(a(0), Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(a(1), Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(a(2), Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }
  Eigen::Vector3d w_I(double t) const {
    Eigen::Vector3d a, da;
    Angles(t, &a, &da);
    const Eigen::Matrix3d Ry = Eigen::AngleAxisd(a(1), Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Matrix3d Rx = Eigen::AngleAxisd(a(2), Eigen::Vector3d::UnitX()).toRotationMatrix();
    return Rx.transpose() * Ry.transpose() * Eigen::Vector3d(0, 0, da(0)) +
           Rx.transpose() * Eigen::Vector3d(0, da(1), 0) + Eigen::Vector3d(da(2), 0, 0);
  }
  Eigen::Vector3d p(double t) const {
    return scale * Eigen::Vector3d(2.0 * std::sin(0.5 * t), 1.5 * std::cos(0.4 * t) - 1.5,
                                   0.5 * std::sin(0.8 * t));
  }
  Eigen::Vector3d v(double t) const {
    return scale * Eigen::Vector3d(1.0 * std::cos(0.5 * t), -0.6 * std::sin(0.4 * t),
                                   0.4 * std::cos(0.8 * t));
  }
  Eigen::Vector3d acc(double t) const {
    return scale * Eigen::Vector3d(-0.5 * std::sin(0.5 * t), -0.24 * std::cos(0.4 * t),
                                   -0.32 * std::sin(0.8 * t));
  }
  ImuSample Imu(int64_t t_ns) const {
    const double t = NsToSeconds(t_ns);
    ImuSample s;
    s.t_ns = t_ns;
    s.w_I_rad_s = w_I(t);
    s.a_I_mps2 = R_G_I(t).transpose() * (acc(t) - Eigen::Vector3d(0, 0, -gravity));
    return s;
  }
  ImuStateValue State(int64_t t_ns) const {
    const double t = NsToSeconds(t_ns);
    ImuStateValue x;
    x.q_G_I = Eigen::Quaterniond(R_G_I(t));
    x.p_G_I = p(t);
    x.v_G_I = v(t);
    return x;
  }
};

/// IMU samples every dt_ns over [t0_ns, t1_ns]; optional white noise (densities, rate) and
/// constant biases.
inline std::vector<ImuSample> MakeImu(const Motion& m, int64_t t0_ns, int64_t t1_ns, int64_t dt_ns,
                                      double gyro_density = 0, double accel_density = 0,
                                      const Eigen::Vector3d& bg = Eigen::Vector3d::Zero(),
                                      const Eigen::Vector3d& ba = Eigen::Vector3d::Zero(),
                                      uint64_t seed = 1) {
  sim::SimRng rng = testing::TestRng(seed);
  const double rate = 1e9 / static_cast<double>(dt_ns);
  std::vector<ImuSample> out;
  for (int64_t t = t0_ns; t <= t1_ns; t += dt_ns) {
    ImuSample s = m.Imu(t);
    for (int i = 0; i < 3; ++i) {
      s.w_I_rad_s(i) += bg(i) + gyro_density * std::sqrt(rate) * rng.Normal();
      s.a_I_mps2(i) += ba(i) + accel_density * std::sqrt(rate) * rng.Normal();
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace testing_motion
}  // namespace tdvio
