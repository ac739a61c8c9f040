#include "tdvio/pipeline/replay.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/time.h"

namespace tdvio {
namespace {

TEST(InterpolateGroundTruth, LinearInPositionSlerpInRotation) {
  std::vector<GroundTruthSample> gt(2);
  gt[0].t_ns = 1000;
  gt[1].t_ns = 3000;
  gt[1].p_G_I = Eigen::Vector3d(2, -4, 6);
  gt[1].q_G_I = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  gt[0].has_velocity = gt[1].has_velocity = true;
  gt[1].v_G_I = Eigen::Vector3d(1, 1, 1);
  GroundTruthSample s;
  ASSERT_TRUE(InterpolateGroundTruth(gt, 1500, &s));
  EXPECT_EQ(s.t_ns, 1500);
  EXPECT_TRUE(s.p_G_I.isApprox(Eigen::Vector3d(0.5, -1, 1.5), 1e-12));
  EXPECT_TRUE(s.v_G_I.isApprox(Eigen::Vector3d(0.25, 0.25, 0.25), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(s.q_G_I).angle(), 0.1, 1e-12);
  ASSERT_TRUE(InterpolateGroundTruth(gt, 3000, &s));
  EXPECT_TRUE(s.p_G_I.isApprox(gt[1].p_G_I));
  EXPECT_FALSE(InterpolateGroundTruth(gt, 999, &s));
  EXPECT_FALSE(InterpolateGroundTruth(gt, 3001, &s));
  EXPECT_FALSE(InterpolateGroundTruth({}, 0, &s));
}

TEST(ShiftCameraStamps, MovesEveryFrameByTheShift) {
  Dataset ds;
  ds.frames.resize(3);
  for (int i = 0; i < 3; ++i) ds.frames[i].t_ns = 1000000000LL * (i + 1);
  ShiftCameraStamps(&ds, -0.035);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ds.frames[i].t_ns, 1000000000LL * (i + 1) - 35000000);
}

}  // namespace
}  // namespace tdvio

namespace tdvio {
namespace {

TEST(DiagnoseRun, NamesStoppedAndLostTrackRuns) {
  ReplayResult healthy;
  healthy.counters.frames_used = 95;
  healthy.counters.frames_no_update = 5;
  EXPECT_EQ(DiagnoseRun(healthy), "");

  ReplayResult lost = healthy;
  lost.counters.frames_used = 10;
  lost.counters.frames_no_update = 90;
  const std::string why = DiagnoseRun(lost);
  EXPECT_NE(why.find("lost track"), std::string::npos) << why;
  EXPECT_NE(why.find("90%"), std::string::npos) << why;
  EXPECT_NE(why.find("TD-ICP"), std::string::npos) << why;

  ReplayResult stopped = healthy;
  stopped.stopped = true;
  stopped.stop_reason = "covariance not positive semi-definite";
  EXPECT_NE(DiagnoseRun(stopped).find("covariance"), std::string::npos);

  ReplayResult never;
  EXPECT_NE(DiagnoseRun(never).find("never initialised"), std::string::npos);
}

}  // namespace
}  // namespace tdvio
