// IMU-only static initialisation with the wait for the start of motion
// (filter/imu_static_init.h, filter/static_init.h, docs/math/static_init.md).
// Oracle: synthetic IMU streams, at rest with a seeded "rotor vibration" (per-sample
// specific-force noise of 0.4 m/s^2 per axis, above the per-sample norm test of the defaults
// and larger than the motion thresholds applied to 0.2 s means)
// and then a known start of motion.
#include <cmath>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/filter/estimator_options.h"
#include "filter/imu_static_init.h"
#include "filter/static_init.h"
#include "math/so3.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

constexpr double kG = 9.81;

// 200 Hz from t = 0 to t_end: at rest (tilted by q_true, biases bg / ba) with white noise of
// vibration_sigma on the specific force and 0.005 rad/s on the rate; from t_move on, a
// constant extra acceleration a_move_I (in I) and rotation rate w_move_I.
struct StreamSpec {
  Eigen::Quaterniond q_true = Eigen::Quaterniond(so3::Exp(Eigen::Vector3d(0.1, -0.2, 0.7)));
  Eigen::Vector3d bg = Eigen::Vector3d(0.01, -0.02, 0.005);
  Eigen::Vector3d ba = Eigen::Vector3d(0.05, -0.03, 0.02);
  double vibration_sigma = 0.4;
  double t_end_s = 6.0;
  double t_move_s = 1e9;
  Eigen::Vector3d a_move_I = Eigen::Vector3d(1.0, 0.0, 0.5);
  Eigen::Vector3d w_move_I = Eigen::Vector3d(0.0, 0.0, 0.0);
};

ImuBuffer MakeStream(const StreamSpec& sp, uint64_t seed) {
  ImuBuffer imu;
  sim::SimRng rng = testing::TestRng(seed);
  const int count = static_cast<int>(std::lround(sp.t_end_s * 200.0));
  for (int i = 0; i <= count; ++i) {
    ImuSample s;
    s.t_ns = SecondsToNs(0.005 * i);
    const bool moving = 0.005 * i >= sp.t_move_s;
    s.w_I_rad_s = sp.bg + 0.005 * rng.Normal3() + (moving ? sp.w_move_I : Eigen::Vector3d::Zero());
    s.a_I_mps2 = sp.q_true.conjugate() * Eigen::Vector3d(0, 0, kG) + sp.ba +
                 sp.vibration_sigma * rng.Normal3() +
                 (moving ? sp.a_move_I : Eigen::Vector3d::Zero());
    imu.Add(s);
  }
  return imu;
}

InitOptions WaitOptions() {
  InitOptions io;
  io.static_window_s = 3.0;
  io.max_static_accel_std_mps2 = 2.0;  // vibration: the per-sample test would refuse
  io.wait_for_motion = true;
  io.motion_window_s = 0.2;
  io.motion_margin_s = 0.1;
  io.motion_gyro_threshold_rad_s = 0.03;
  io.motion_accel_threshold_mps2 = 0.3;
  return io;
}

double TiltError(const Eigen::Quaterniond& q_est, const Eigen::Quaterniond& q_true) {
  const Eigen::Vector3d up_true = q_true.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_est = q_est.conjugate() * Eigen::Vector3d::UnitZ();
  return std::acos(std::min(1.0, up_true.dot(up_est)));
}

TEST(ImuWindowStats, MeansStdAndSubWindowDeviationOfAKnownStream) {
  // Rate and specific force step at t = 0.5 s within [0, 1] s: sub-window means of 0.1 s
  // depart from the window mean by half the step.
  ImuBuffer imu;
  for (int i = 0; i <= 200; ++i) {
    ImuSample s;
    s.t_ns = SecondsToNs(0.005 * i);
    const bool late = s.t_ns >= SecondsToNs(0.5);
    s.w_I_rad_s = Eigen::Vector3d(late ? 0.2 : 0.0, 0, 0);
    s.a_I_mps2 = Eigen::Vector3d(0, 0, late ? 11.0 : 9.0);
    imu.Add(s);
  }
  ImuWindowStats st;
  ASSERT_TRUE(ComputeImuWindowStats(imu, 0, SecondsToNs(1.0) - 1, 0.1, &st));
  EXPECT_EQ(st.n, 200);
  EXPECT_NEAR(st.mean_w_rad_s.x(), 0.1, 1e-12);
  EXPECT_NEAR(st.mean_f_mps2.z(), 10.0, 1e-12);
  EXPECT_NEAR(st.f_norm_std_mps2, 1.0, 1e-9);
  EXPECT_NEAR(st.max_sub_dev_w_rad_s, 0.1, 1e-12);
  EXPECT_NEAR(st.max_sub_dev_f_mps2, 1.0, 1e-12);
  // No sub-windows: deviations stay 0; an empty window is refused.
  ASSERT_TRUE(ComputeImuWindowStats(imu, 0, SecondsToNs(1.0), 0.0, &st));
  EXPECT_EQ(st.max_sub_dev_f_mps2, 0.0);
  EXPECT_FALSE(ComputeImuWindowStats(imu, SecondsToNs(2.0), SecondsToNs(3.0), 0.1, &st));
  EXPECT_EQ(st.n, 0);
}

TEST(ImuStaticInit, WaitsAtRestThroughVibrationAndStartsAtTheOnset) {
  StreamSpec sp;
  sp.t_move_s = 4.0;
  const ImuBuffer imu = MakeStream(sp, 11);
  const InitOptions io = WaitOptions();
  InitGuess g;
  std::string why;
  // Window not yet covered (3 s rest + 0.1 margin + 0.2 motion window).
  EXPECT_FALSE(ImuStaticInit(imu, SecondsToNs(3.1), io, kG, &g, &why));
  EXPECT_NE(why.find("does not cover"), std::string::npos) << why;
  // At rest, vibrating: waits at every frame time up to the onset.
  for (double t = 3.35; t < 4.0; t += 0.05) {
    EXPECT_FALSE(ImuStaticInit(imu, SecondsToNs(t), io, kG, &g, &why)) << "t " << t;
    EXPECT_NE(why.find("waiting for motion"), std::string::npos) << why;
  }
  // 100 ms into the motion the 0.2 s mean has moved by 0.56 m/s^2: it initialises, from the
  // rest window that ends 0.3 s before the frame.
  const int64_t t_frame = SecondsToNs(4.1);
  ASSERT_TRUE(ImuStaticInit(imu, t_frame, io, kG, &g, &why)) << why;
  EXPECT_EQ(g.t_ns, t_frame - SecondsToNs(0.3));
  EXPECT_LT(g.t_ns, SecondsToNs(sp.t_move_s));  // the guess is from before the motion
  // Vibration averaged over 3 s (600 samples, 0.4 m/s^2): ~0.016 m/s^2 per axis, ~2 mrad of
  // tilt, plus the horizontal part of ba (~6 mrad; not separable from the tilt at rest).
  EXPECT_LT(TiltError(g.x.q_G_I, sp.q_true), 0.012);
  EXPECT_LT((g.x.bg_rad_s - sp.bg).norm(), 1e-3);
  EXPECT_EQ(g.x.v_G_I.norm(), 0.0);
  const Eigen::Vector3d x_G = g.x.q_G_I * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(std::atan2(x_G.y(), x_G.x()), 0.0, 1e-9);  // yaw 0 (the gauge)
}

TEST(ImuStaticInit, RotationAloneIsMotion) {
  StreamSpec sp;
  sp.t_move_s = 4.0;
  sp.a_move_I.setZero();
  sp.w_move_I = Eigen::Vector3d(0.0, 0.0, 0.1);
  const ImuBuffer imu = MakeStream(sp, 12);
  InitGuess g;
  std::string why;
  EXPECT_FALSE(ImuStaticInit(imu, SecondsToNs(3.95), WaitOptions(), kG, &g, &why));
  EXPECT_NE(why.find("waiting for motion"), std::string::npos) << why;
  EXPECT_TRUE(ImuStaticInit(imu, SecondsToNs(4.15), WaitOptions(), kG, &g, &why)) << why;
}

TEST(ImuStaticInit, MotionInsideTheRestWindowIsRefused) {
  // Moving from 2.0 s: at 4.0 s the rest window [0.7, 3.7] contains the motion.
  StreamSpec sp;
  sp.t_move_s = 2.0;
  const ImuBuffer imu = MakeStream(sp, 13);
  InitGuess g;
  std::string why;
  EXPECT_FALSE(ImuStaticInit(imu, SecondsToNs(4.0), WaitOptions(), kG, &g, &why));
  EXPECT_NE(why.find("not at rest"), std::string::npos) << why;
  // Without the wait (the old test on the per-sample norm std only), vibration at this level
  // is refused with a threshold that suits a quiet IMU (0.3 m/s^2, the default until the
  // rest test moved to the short-time means): the reason the default is now 2 m/s^2.
  InitOptions plain;
  plain.wait_for_motion = false;
  plain.max_static_accel_std_mps2 = 0.3;
  StreamSpec rest;
  const ImuBuffer at_rest = MakeStream(rest, 14);
  EXPECT_FALSE(ImuStaticInit(at_rest, SecondsToNs(3.0), plain, kG, &g, &why));
  EXPECT_NE(why.find("norm std"), std::string::npos) << why;
}

TEST(ImuStaticInit, WithoutWaitTheGuessIsAtTheFrame) {
  StreamSpec sp;
  sp.vibration_sigma = 0.02;
  const ImuBuffer imu = MakeStream(sp, 15);
  InitOptions io;
  io.wait_for_motion = false;  // the default is to wait
  InitGuess g;
  std::string why;
  ASSERT_TRUE(ImuStaticInit(imu, SecondsToNs(2.0), io, kG, &g, &why)) << why;
  EXPECT_EQ(g.t_ns, SecondsToNs(2.0));
  EXPECT_LT(TiltError(g.x.q_G_I, sp.q_true), 0.01);
}

TEST(ImuStaticInit, OptionsParseValidateAndPrint) {
  EstimatorOptions o = ParseEstimatorOptions(
      "init:\n  wait_for_motion: true\n  motion_window_s: 0.2\n  motion_margin_s: 0.05\n"
      "  motion_gyro_threshold_rad_s: 0.04\n  motion_accel_threshold_mps2: 0.5\n", "t");
  EXPECT_TRUE(o.init.wait_for_motion);
  EXPECT_DOUBLE_EQ(o.init.motion_window_s, 0.2);
  EXPECT_DOUBLE_EQ(o.init.motion_margin_s, 0.05);
  EXPECT_DOUBLE_EQ(o.init.motion_gyro_threshold_rad_s, 0.04);
  EXPECT_DOUBLE_EQ(o.init.motion_accel_threshold_mps2, 0.5);
  std::ostringstream os;
  o.Print(os);
  const EstimatorOptions back = ParseEstimatorOptions(os.str(), "printed");
  EXPECT_TRUE(back.init.wait_for_motion);
  EXPECT_DOUBLE_EQ(back.init.motion_window_s, 0.2);
  EXPECT_DOUBLE_EQ(back.init.motion_accel_threshold_mps2, 0.5);
  InitOptions bad;
  bad.motion_window_s = 0.0;
  EXPECT_NE(bad.validate().find("init.motion_window_s"), std::string::npos);
  bad = InitOptions();
  bad.motion_margin_s = -0.1;
  EXPECT_NE(bad.validate().find("init.motion_margin_s"), std::string::npos);
  bad = InitOptions();
  bad.wait_for_motion = true;
  bad.motion_window_s = 2.0;  // >= static_window_s 1.0
  EXPECT_NE(bad.validate().find("init.motion_window_s must be shorter than static_window_s"),
            std::string::npos)
      << bad.validate();
  EXPECT_THROW(ParseEstimatorOptions("init:\n  motion_gyro_threshold_rad_s: -1\n", "t"), InputError);
  EXPECT_THROW(ParseEstimatorOptions("init:\n  wait_for_motion: maybe\n", "t"), InputError);
}

}  // namespace
}  // namespace tdvio
