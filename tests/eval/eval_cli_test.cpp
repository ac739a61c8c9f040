// End-to-end tests of the tdvio_eval program (apps/eval.cpp) on trajectory pairs written to a
// scratch folder: the estimate is the ground truth moved by a known transform, so
//   --align se3 / sim3 / posyaw recovers it (ATE ~ 0) when the transform is of that kind,
//   --align none reports exactly the offset (rotation: its angle at every pose; translation:
//   the RMSE of |p - (R p + t)|, computed here), and RPE is ~0 whatever the alignment
//   (relative motions do not see a global transform).
// Bad input (missing file, malformed line, unknown --align, unknown option) ends with exit
// code 2 and a message naming the file and line or the option. The comparison of the same
// program against evo on real trajectories is in docs/EVAL.md.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "io/temp_dir.h"
#include "test_support/run_command.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::ReadText;
using testing::JsonNumber;
using testing::RunCommand;
using testing::Q;

const std::string kEval = testing::ToolPath("tdvio_eval");
constexpr double kRadToDeg = 180.0 / kPi;

struct Pose {
  int64_t t_ns = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

/// 10 s at 20 Hz of a smooth, non-planar motion with turning orientation, starting at a
/// EuRoC-like epoch (so the time text has 10 integer digits and 9 decimals).
std::vector<Pose> MakeGroundTruth() {
  std::vector<Pose> out;
  const int64_t t0_ns = 1403715274302140000LL;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.05 * i;
    Pose p;
    p.t_ns = t0_ns + 50'000'000LL * i;
    p.p = Eigen::Vector3d(2.0 * std::cos(0.6 * t), 1.5 * std::sin(0.8 * t), 1.0 + 0.4 * std::sin(1.1 * t));
    p.q = Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(0.2 * std::sin(t), Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(0.1 * std::cos(0.7 * t), Eigen::Vector3d::UnitY());
    out.push_back(p);
  }
  return out;
}

/// p -> s R p + t, q -> R q.
std::vector<Pose> Transform(const std::vector<Pose>& in, double s, const Eigen::Matrix3d& R,
                            const Eigen::Vector3d& t) {
  std::vector<Pose> out = in;
  for (auto& p : out) {
    p.p = s * (R * p.p) + t;
    p.q = Eigen::Quaterniond(R) * p.q;
  }
  return out;
}

/// TUM text written here (not by the library's writer), with a comment header.
std::string TumText(const std::vector<Pose>& traj) {
  std::ostringstream s;
  s << "# timestamp(s) tx ty tz qx qy qz qw\n" << std::setprecision(17);
  for (const auto& p : traj) {
    s << p.t_ns / 1'000'000'000 << "." << std::setw(9) << std::setfill('0')
      << p.t_ns % 1'000'000'000 << std::setfill(' ') << " " << p.p.x() << " " << p.p.y() << " "
      << p.p.z() << " " << p.q.x() << " " << p.q.y() << " " << p.q.z() << " " << p.q.w()
      << "\n";
  }
  return s.str();
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kEval)) {
      GTEST_SKIP() << kEval << " is not built (cmake --build <dir> --target tdvio_eval)";
    }
    ASSERT_FALSE(tmp_.path().empty()) << "could not create a scratch folder";
    gt_ = MakeGroundTruth();
    gt_path_ = tmp_.Write("gt.txt", TumText(gt_));
  }

  /// Runs tdvio_eval with `args` (already quoted); stdout, stderr via files.
  CliRun Run(const std::string& args) const {
    return RunCommand(Q(kEval) + " " + args, tmp_.path());
  }

  /// Evaluates `est` against the ground truth with `align`; returns the JSON text.
  std::string Evaluate(const std::vector<Pose>& est, const std::string& align) const {
    const std::string est_path = tmp_.Write("est.txt", TumText(est));
    const std::string json = tmp_.File("eval_" + align + ".json");
    const CliRun r = Run("--estimate " + Q(est_path) + " --groundtruth " + Q(gt_path_) +
                         " --align " + align + " --out " + Q(json));
    EXPECT_EQ(r.exit_code, 0) << "stderr: " << r.err;
    EXPECT_NE(r.out.find("ATE (" + align), std::string::npos) << r.out;
    return ReadText(json);
  }

  testing::TempDir tmp_;
  std::vector<Pose> gt_;
  std::string gt_path_;
};

// A known SE3: 35 deg about a tilted axis, 1.3 m away.
const Eigen::Matrix3d kR =
    Eigen::AngleAxisd(35.0 / kRadToDeg, Eigen::Vector3d(0.2, -0.6, 0.75).normalized())
        .toRotationMatrix();
const Eigen::Vector3d kT(0.8, -0.6, 0.84);

TEST_F(EvalCli, Se3AlignmentRemovesAKnownSe3Offset) {
  const std::string json = Evaluate(Transform(gt_, 1.0, kR, kT), "se3");
  EXPECT_EQ(JsonNumber(json, "matched", "ate"), 200.0) << json;
  EXPECT_LT(JsonNumber(json, "trans_rmse_m", "ate"), 1e-6) << json;
  EXPECT_LT(JsonNumber(json, "rot_rmse_deg", "ate"), 1e-5) << json;
  EXPECT_LT(JsonNumber(json, "trans_rmse_m", "rpe"), 1e-6) << json;
  EXPECT_LT(JsonNumber(json, "rot_rmse_deg", "rpe"), 1e-5) << json;
  EXPECT_EQ(JsonNumber(json, "pairs", "rpe"), 180.0) << json;  // i + 20 frames (1 s)
}

TEST_F(EvalCli, NoAlignmentReportsTheKnownOffset) {
  const std::vector<Pose> est = Transform(gt_, 1.0, kR, kT);
  // Expected: per pose |p_gt - p_est| (no alignment), and the rotation angle of kR at every
  // pose (q_gt^-1 R q_gt is a conjugate of R, same angle).
  double sq = 0.0;
  for (size_t i = 0; i < gt_.size(); ++i) sq += (gt_[i].p - est[i].p).squaredNorm();
  const double trans_rmse = std::sqrt(sq / gt_.size());
  ASSERT_GT(trans_rmse, 0.5);  // the offset is large, not a near-zero coincidence
  const std::string json = Evaluate(est, "none");
  EXPECT_NEAR(JsonNumber(json, "trans_rmse_m", "ate"), trans_rmse, 1e-7 * trans_rmse) << json;
  EXPECT_NEAR(JsonNumber(json, "rot_rmse_deg", "ate"), 35.0, 1e-6) << json;
  // RPE is invariant to the global transform.
  EXPECT_LT(JsonNumber(json, "trans_rmse_m", "rpe"), 1e-6) << json;
  EXPECT_LT(JsonNumber(json, "rot_rmse_deg", "rpe"), 1e-5) << json;
}

TEST_F(EvalCli, NoAlignmentOfAPureTranslationIsItsLength) {
  const Eigen::Vector3d t(0.3, -0.4, 1.2);  // |t| = 1.3 m
  const std::string json = Evaluate(Transform(gt_, 1.0, Eigen::Matrix3d::Identity(), t), "none");
  EXPECT_NEAR(JsonNumber(json, "trans_rmse_m", "ate"), 1.3, 1e-8) << json;
  EXPECT_LT(JsonNumber(json, "rot_rmse_deg", "ate"), 1e-6) << json;
}

TEST_F(EvalCli, Sim3RemovesScaleThatSe3Cannot) {
  const std::vector<Pose> est = Transform(gt_, 1.7, kR, kT);
  const std::string sim3 = Evaluate(est, "sim3");
  EXPECT_LT(JsonNumber(sim3, "trans_rmse_m", "ate"), 1e-6) << sim3;
  EXPECT_LT(JsonNumber(sim3, "trans_rmse_m", "rpe"), 1e-6) << sim3;  // scale applied to RPE
  const std::string se3 = Evaluate(est, "se3");
  EXPECT_GT(JsonNumber(se3, "trans_rmse_m", "ate"), 0.1) << se3;
}

TEST_F(EvalCli, PosYawRemovesYawButNotRollPitch) {
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::string ok = Evaluate(Transform(gt_, 1.0, yaw, kT), "posyaw");
  EXPECT_LT(JsonNumber(ok, "trans_rmse_m", "ate"), 1e-6) << ok;
  EXPECT_LT(JsonNumber(ok, "rot_rmse_deg", "ate"), 1e-5) << ok;
  // The tilted rotation has roll/pitch that a 4-DOF alignment must leave in the error.
  const std::string tilted = Evaluate(Transform(gt_, 1.0, kR, kT), "posyaw");
  EXPECT_GT(JsonNumber(tilted, "rot_rmse_deg", "ate"), 5.0) << tilted;
}

TEST_F(EvalCli, MissingEstimateFileExitsWith2NamingIt) {
  const std::string missing = tmp_.File("no_such_estimate.txt");
  const CliRun r = Run("--estimate " + Q(missing) + " --groundtruth " + Q(gt_path_));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;
}

TEST_F(EvalCli, MissingGroundTruthExitsWith2NamingIt) {
  const std::string est = tmp_.Write("est.txt", TumText(gt_));
  const std::string missing = tmp_.File("no_such_gt");
  const CliRun r = Run("--estimate " + Q(est) + " --groundtruth " + Q(missing));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;
}

TEST_F(EvalCli, MalformedLineExitsWith2NamingFileAndLine) {
  // Line 4 of the file (the header, then the third pose): a word where tz should be.
  std::istringstream in(TumText(gt_));
  std::ostringstream bad;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (n == 4) {
      std::istringstream f(line);
      std::string t, x, y;
      f >> t >> x >> y;
      line = t + " " + x + " " + y + " zero 0 0 0 1";
    }
    bad << line << "\n";
  }
  const std::string path = tmp_.Write("bad.txt", bad.str());
  const CliRun r = Run("--estimate " + Q(path) + " --groundtruth " + Q(gt_path_));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(path + ":4"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("zero"), std::string::npos) << r.err;
}

TEST_F(EvalCli, UnknownAlignmentExitsWith2NamingTheOption) {
  const std::string est = tmp_.Write("est.txt", TumText(gt_));
  const CliRun r = Run("--estimate " + Q(est) + " --groundtruth " + Q(gt_path_) +
                       " --align affine");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--align"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("affine"), std::string::npos) << r.err;
}

TEST_F(EvalCli, UnknownOptionExitsWith2NamingIt) {
  const CliRun r = Run("--estimat x");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--estimat"), std::string::npos) << r.err;
}

TEST_F(EvalCli, NoMatchingTimesExitsWith2) {
  std::vector<Pose> est = gt_;
  for (auto& p : est) p.t_ns += 20'000'000'000LL;  // 20 s later: no overlap
  const std::string path = tmp_.Write("late.txt", TumText(est));
  const CliRun r = Run("--estimate " + Q(path) + " --groundtruth " + Q(gt_path_));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("no estimated pose"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace tdvio
