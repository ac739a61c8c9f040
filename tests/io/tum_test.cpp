#include "tdvio/io/tum.h"

#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "io/temp_dir.h"
#include "math/so3.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

void ExpectErrorContains(const std::string& text, const std::string& needle) {
  try {
    ParseTumTrajectory(text, "traj.txt");
    FAIL() << "expected InputError containing '" << needle << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Tum, SecondsParseExactlyToNanoseconds) {
  int64_t t = 0;
  ASSERT_TRUE(ParseSecondsToNs("1403715274.302140000", &t));
  EXPECT_EQ(t, 1403715274302140000LL);
  ASSERT_TRUE(ParseSecondsToNs("1403715274.30214", &t));
  EXPECT_EQ(t, 1403715274302140000LL);
  ASSERT_TRUE(ParseSecondsToNs("1403715274.3021400005", &t));  // rounds the 10th digit
  EXPECT_EQ(t, 1403715274302140001LL);
  ASSERT_TRUE(ParseSecondsToNs("-0.5", &t));
  EXPECT_EQ(t, -500000000LL);
  ASSERT_TRUE(ParseSecondsToNs("12", &t));
  EXPECT_EQ(t, 12000000000LL);
  ASSERT_TRUE(ParseSecondsToNs(".25", &t));
  EXPECT_EQ(t, 250000000LL);
  ASSERT_TRUE(ParseSecondsToNs("1.5e3", &t));
  EXPECT_EQ(t, 1500000000000LL);
  EXPECT_FALSE(ParseSecondsToNs("", &t));
  EXPECT_FALSE(ParseSecondsToNs("abc", &t));
  EXPECT_FALSE(ParseSecondsToNs("1.2.3", &t));
  EXPECT_FALSE(ParseSecondsToNs("-", &t));
  EXPECT_EQ(FormatNsAsSeconds(1403715274302140001LL), "1403715274.302140001");
  EXPECT_EQ(FormatNsAsSeconds(-1500000000LL), "-1.500000000");
  EXPECT_EQ(FormatNsAsSeconds(7), "0.000000007");
}

TEST(Tum, ParsesCommentsBlankLinesAndTabs) {
  const std::string text =
      "# timestamp tx ty tz qx qy qz qw\n"
      "\n"
      "1.0 1 2 3 0 0 0 1\n"
      "  # another comment\n"
      "2.000000001\t4 5 6\t0 0 0.7071067811865476 0.7071067811865476\r\n";
  const Trajectory t = ParseTumTrajectory(text, "x");
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].t_ns, 1000000000LL);
  EXPECT_EQ(t[1].t_ns, 2000000001LL);
  EXPECT_EQ(t[1].p_G_I, Eigen::Vector3d(4, 5, 6));
  // qx qy qz qw order: a 90 deg yaw.
  EXPECT_LT((t[1].q_G_I * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
}

TEST(Tum, BadLinesNameFileAndLine) {
  ExpectErrorContains("1.0 1 2 3 0 0 0 1\n2.0 1 2 3 0 0 1\n", "traj.txt:2: expected 8 fields");
  ExpectErrorContains("1.0 1 2 3 0 0 0 1 9\n", "traj.txt:1: expected 8 fields");
  ExpectErrorContains("# c\nabc 1 2 3 0 0 0 1\n", "traj.txt:2: t_s");
  ExpectErrorContains("1.0 1 x 3 0 0 0 1\n", "traj.txt:1: ty");
  ExpectErrorContains("1.0 1 2 3 0 0 0 nan\n", "traj.txt:1: qw");
  ExpectErrorContains("1.0 1 2 3 0 0 0 2\n", "traj.txt:1: quaternion");
  ExpectErrorContains("2.0 1 2 3 0 0 0 1\n1.0 1 2 3 0 0 0 1\n", "traj.txt:2: timestamps must increase");
  ExpectErrorContains("1.0 1 2 3 0 0 0 1\n1.0 1 2 3 0 0 0 1\n", "traj.txt:2: timestamps must increase");
}

TEST(Tum, WriteReadRoundTripIsExact) {
  testing::TempDir dir;
  ASSERT_FALSE(dir.path().empty());
  Trajectory traj;
  for (int i = 0; i < 100; ++i) {
    StampedPose p;
    p.t_ns = 1403715274302140000LL + i * 5000001LL;
    p.p_G_I = Eigen::Vector3d(std::sin(i * 0.1) * 1e3, 1.0 / (i + 1), -i * 1e-7);
    p.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.01 * i, -0.02 * i, 0.3));
    traj.push_back(p);
  }
  const std::string path = dir.File("out/traj.txt");
  std::filesystem::create_directories(dir.File("out"));
  WriteTumTrajectory(path, traj);
  const Trajectory back = ReadTumTrajectory(path);
  ASSERT_EQ(back.size(), traj.size());
  for (size_t i = 0; i < traj.size(); ++i) {
    EXPECT_EQ(back[i].t_ns, traj[i].t_ns);
    EXPECT_EQ(back[i].p_G_I, traj[i].p_G_I);
    EXPECT_LT((back[i].q_G_I.coeffs() - traj[i].q_G_I.coeffs()).norm(), 1e-15);
  }
}

TEST(Tum, MissingFileNamesPath) {
  try {
    ReadTumTrajectory("/nonexistent/dir/traj.txt");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/traj.txt"), std::string::npos);
  }
}

TEST(Tum, ReadsEurocGroundTruth) {
  TDVIO_SHARED_DATA_OR_RETURN(path, "euroc_v1_01_micro/groundtruth_tum.txt");
  const Trajectory t = ReadTumTrajectory(path);
  ASSERT_GT(t.size(), 1000u);
  EXPECT_EQ(t.front().t_ns, 1403715274302140000LL);
  EXPECT_NEAR(t.front().p_G_I.x(), 0.878612, 1e-12);
  EXPECT_NEAR(t.front().q_G_I.w(), 0.060514, 1e-5);
  // 200 Hz.
  EXPECT_NEAR(static_cast<double>(t[1].t_ns - t[0].t_ns), 5e6, 1e4);
}

}  // namespace
}  // namespace tdvio
