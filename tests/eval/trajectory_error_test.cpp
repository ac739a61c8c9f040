#include "tdvio/eval/trajectory_error.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "tdvio/io/tum.h"
#include "math/so3.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace eval {
namespace {

// A seeded, smoothly moving 3D trajectory at `rate_hz` over `duration_s`.
Trajectory MakeTrajectory(double rate_hz, double duration_s, int64_t t0_ns = 1'000'000'000) {
  Trajectory traj;
  const int n = static_cast<int>(duration_s * rate_hz);
  for (int i = 0; i < n; ++i) {
    const double t = i / rate_hz;
    StampedPose p;
    p.t_ns = t0_ns + static_cast<int64_t>(std::llround(t * 1e9));
    p.p_G_I = Eigen::Vector3d(3.0 * std::cos(0.5 * t), 2.0 * std::sin(0.7 * t), 0.5 * std::sin(1.3 * t));
    p.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.3 * std::sin(t), 0.2 * std::cos(0.9 * t), 0.8 * t));
    traj.push_back(p);
  }
  return traj;
}

Trajectory TransformTrajectory(const Trajectory& in, double s, const Eigen::Matrix3d& R,
                               const Eigen::Vector3d& t) {
  Trajectory out = in;
  const Eigen::Quaterniond q(R);
  for (auto& p : out) {
    p.p_G_I = s * R * p.p_G_I + t;
    p.q_G_I = q * p.q_G_I;
  }
  return out;
}

TEST(TrajectoryError, AssociationWithinTolerance) {
  const Trajectory gt = MakeTrajectory(100.0, 2.0);
  Trajectory est = MakeTrajectory(20.0, 2.0);
  for (auto& p : est) p.t_ns += 3'000'000;  // 3 ms late
  auto m = AssociateByTime(est, gt, 4'000'000);
  EXPECT_EQ(m.size(), est.size());
  for (const auto& x : m) EXPECT_LE(std::abs(gt[x.gt_index].t_ns - est[x.est_index].t_ns), 3'000'000);
  // gt at 10 ms spacing: a 3 ms offset is > 2 ms, so nothing matches with 2 ms tolerance.
  EXPECT_TRUE(AssociateByTime(est, gt, 2'000'000).empty());
  // Estimates outside the ground-truth span are dropped.
  Trajectory longer = MakeTrajectory(20.0, 4.0);
  EXPECT_EQ(AssociateByTime(longer, gt, 4'000'000).size(), 40u);
}

TEST(TrajectoryError, UnsortedTrajectoryThrows) {
  Trajectory gt = MakeTrajectory(100.0, 1.0);
  std::swap(gt[3], gt[4]);
  try {
    AssociateByTime(MakeTrajectory(20.0, 1.0), gt, 1000);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ground truth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("pose 4"), std::string::npos) << e.what();
  }
}

TEST(TrajectoryError, AteOfTransformedSelfIsZero) {
  const Trajectory gt = MakeTrajectory(100.0, 10.0);
  const Eigen::Matrix3d Ryaw = Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Rfull = so3::Exp(Eigen::Vector3d(0.3, -0.5, 2.0));
  const Eigen::Vector3d t(5.0, -1.0, 2.0);
  struct Case { AlignmentType type; double s; Eigen::Matrix3d R; };
  for (const Case& c : {Case{AlignmentType::kPosYaw, 1.0, Ryaw}, Case{AlignmentType::kSe3, 1.0, Rfull},
                        Case{AlignmentType::kSim3, 0.6, Rfull}}) {
    // est = inverse transform of gt, so the alignment (est -> gt) is (s, R, t).
    Trajectory est = gt;
    for (auto& p : est) {
      p.p_G_I = c.R.transpose() * (p.p_G_I - t) / c.s;
      p.q_G_I = Eigen::Quaterniond(c.R.transpose()) * p.q_G_I;
    }
    TrajectoryErrorOptions opt;
    opt.alignment = c.type;
    const AteResult r = ComputeAte(est, gt, opt);
    EXPECT_EQ(r.num_matched, gt.size());
    EXPECT_LT(r.trans_rmse_m, 1e-10) << AlignmentTypeName(c.type);
    EXPECT_LT(r.rot_rmse_rad, 1e-10) << AlignmentTypeName(c.type);
    EXPECT_NEAR(r.alignment.scale, c.s, 1e-12);
    EXPECT_LT((r.alignment.R - c.R).norm(), 1e-10);
    // Without alignment the error is large: the test can fail.
    opt.alignment = AlignmentType::kNone;
    EXPECT_GT(ComputeAte(est, gt, opt).trans_rmse_m, 0.5);
  }
}

TEST(TrajectoryError, AteOfKnownOffsetAndRotation) {
  const Trajectory gt = MakeTrajectory(50.0, 5.0);
  Trajectory est = gt;
  for (size_t i = 0; i < est.size(); ++i) {
    // Alternating +-0.1 m along x (mean zero, so alignment can't absorb it) and a constant
    // 0.01 rad roll on orientation, which position alignment does not see.
    est[i].p_G_I.x() += (i % 2 == 0) ? 0.1 : -0.1;
    est[i].q_G_I = est[i].q_G_I * so3::ExpQuat(Eigen::Vector3d(0.01, 0, 0));
  }
  TrajectoryErrorOptions opt;
  opt.alignment = AlignmentType::kNone;
  const AteResult r = ComputeAte(est, gt, opt);
  EXPECT_NEAR(r.trans_rmse_m, 0.1, 1e-12);
  EXPECT_NEAR(r.rot_rmse_rad, 0.01, 1e-12);
}

TEST(TrajectoryError, RpeOfTransformedSelfIsZeroAndDetectsDrift) {
  const Trajectory gt = MakeTrajectory(100.0, 10.0);
  const Trajectory est = TransformTrajectory(gt, 1.0, so3::Exp(Eigen::Vector3d(0.2, 0.1, -1.0)),
                                             Eigen::Vector3d(1, 2, 3));
  TrajectoryErrorOptions opt;
  opt.rpe_delta_ns = 1'000'000'000;
  opt.max_time_diff_ns = 5'000'000;  // < the 10 ms sample spacing: pairs exactly 100 apart
  const RpeResult r = ComputeRpe(est, gt, opt);
  EXPECT_EQ(r.num_pairs, gt.size() - 100);
  EXPECT_LT(r.trans_rmse_m, 1e-10);
  EXPECT_LT(r.rot_rmse_rad, 1e-10);
  // A yaw-rate error of 0.01 rad/s in the body frame: 0.01 rad per 1 s delta.
  Trajectory drift = gt;
  for (auto& p : drift) {
    const double t = (p.t_ns - gt.front().t_ns) * 1e-9;
    p.q_G_I = p.q_G_I * so3::ExpQuat(Eigen::Vector3d(0, 0, 0.01 * t));
  }
  const RpeResult d = ComputeRpe(drift, gt, opt);
  EXPECT_GT(d.rot_rmse_rad, 0.005);
  EXPECT_LT(d.rot_rmse_rad, 0.02);
  opt.rpe_delta_ns = 20'000'000'000;  // longer than the run
  EXPECT_THROW(ComputeRpe(est, gt, opt), InputError);
}

TEST(TrajectoryError, RealEurocGroundTruthAgainstItselfTransformed) {
  TDVIO_SHARED_DATA_OR_RETURN(path, "euroc_v1_01_micro/groundtruth_tum.txt");
  const Trajectory gt = ReadTumTrajectory(path);
  // A 20 Hz "estimate": every 10th pose, shifted by 1 ms, in a yawed and offset frame.
  Trajectory est;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (size_t i = 0; i < gt.size(); i += 10) est.push_back(gt[i]);
  est = TransformTrajectory(est, 1.0, R, Eigen::Vector3d(4, -2, 1));
  for (auto& p : est) p.t_ns += 1'000'000;
  TrajectoryErrorOptions opt;  // pos-yaw, 10 ms
  const AteResult r = ComputeAte(est, gt, opt);
  EXPECT_EQ(r.num_matched, est.size());
  EXPECT_LT(r.trans_rmse_m, 1e-9);
  EXPECT_LT(r.rot_rmse_rad, 1e-9);
  EXPECT_LT((r.alignment.R - R.transpose()).norm(), 1e-9);
  const RpeResult rpe = ComputeRpe(est, gt, opt);
  EXPECT_GT(rpe.num_pairs, 100u);
  EXPECT_LT(rpe.trans_rmse_m, 1e-9);
}

TEST(TrajectoryError, OptionsValidate) {
  TrajectoryErrorOptions opt;
  EXPECT_EQ(opt.validate(), "");
  opt.max_time_diff_ns = -1;
  EXPECT_NE(opt.validate(), "");
  EXPECT_THROW(ComputeAte(MakeTrajectory(10, 1), MakeTrajectory(10, 1), opt), InputError);
  opt = TrajectoryErrorOptions{};
  opt.rpe_delta_ns = 0;
  EXPECT_NE(opt.validate(), "");
  EXPECT_THROW(ComputeAte(MakeTrajectory(10, 1), MakeTrajectory(10, 1, 1'000'000'000'000), {}),
               InputError);
}

}  // namespace
}  // namespace eval
}  // namespace tdvio
