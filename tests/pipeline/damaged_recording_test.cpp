// The real EuRoC AprilGrid recording shipped in data/euroc_imu_april, damaged as a user's
// copy might be, replayed as a new user would (its imu.yaml, the initial camchain, default
// options, map mode on the board): a malformed line in features.csv is skipped and changes
// nothing that matters; a 2 s IMU gap makes the filter declare a loss, re-initialise from the
// board and keep the calibration it had learned (tdvio/filter/health.h). The intact copy is
// the reference and must itself raise no alarm.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/filter/estimator.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "pipeline/replay.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> ReadLines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(f, l);) lines.push_back(l);
  return lines;
}

void WriteLines(const fs::path& p, const std::vector<std::string>& lines) {
  std::ofstream f(p, std::ios::trunc);
  for (const std::string& l : lines) f << l << "\n";
}

struct RunOutcome {
  ReplayResult result;
  EstimateSnapshot final_estimate;
  FilterHealth health;
  int64_t t_first_init_cam_ns = 0;  ///< camera stamp of the first initialised frame
};

RunOutcome Replay(const fs::path& dir) {
  const CameraImuCalibration calib =
      LoadKalibrCamchain((dir / "initial-camchain-imucam.yaml").string(), "cam0");
  const ImuNoise noise = LoadKalibrImu((dir / "imu.yaml").string());
  const Dataset ds = ReadDataset(dir.string());
  EstimatorOptions o;  // the defaults: what a new user runs
  o.mode = FilterMode::kMap;
  Estimator est(o, calib, noise);
  est.SetMapLandmarks(ds.landmarks, LandmarkFrame::kBoard);
  RunOutcome r;
  r.result = RunReplay(ds, &est);
  r.final_estimate = est.estimate();
  r.health = est.health();
  for (const FrameResult& f : r.result.frames) {
    if (f.status == FrameStatus::kInitialized) {
      r.t_first_init_cam_ns = f.t_cam_ns;
      break;
    }
  }
  return r;
}

/// Fraction of the frames after the first initialisation that were updated (alone or held
/// for the first window's update).
double UpdatedFraction(const RunOutcome& r) {
  int64_t n = 0, updated = 0;
  for (const FrameResult& f : r.result.frames) {
    if (f.t_cam_ns <= r.t_first_init_cam_ns) continue;
    ++n;
    updated += f.status == FrameStatus::kUpdated || f.status == FrameStatus::kHeld ? 1 : 0;
  }
  return n > 0 ? static_cast<double>(updated) / n : 0.0;
}

class DamagedRecording : public ::testing::Test {
 protected:
  void SetUp() override {
    source_ = testing::RepoDataPath("euroc_imu_april");
    ASSERT_TRUE(fs::exists(source_ / "mav0/imu0/data.csv")) << source_;
    copy_ = fs::path(::testing::TempDir()) /
            ("tdvio_damaged_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(copy_);
    fs::copy(source_, copy_, fs::copy_options::recursive);
  }
  void TearDown() override { fs::remove_all(copy_); }

  /// The intact recording's run (the reference), checked to raise no alarm.
  RunOutcome Intact() {
    const RunOutcome r = Replay(source_);
    EXPECT_FALSE(r.result.stopped) << r.result.stop_reason;
    EXPECT_EQ(r.health.losses, 0) << "false alarm on the intact recording: " << r.health.reason;
    EXPECT_GE(UpdatedFraction(r), 0.97);
    return r;
  }

  fs::path source_, copy_;
};

TEST_F(DamagedRecording, MalformedFeatureLineChangesNothingThatMatters) {
  const RunOutcome intact = Intact();
  const fs::path csv = copy_ / "mav0/cam0/features.csv";
  std::vector<std::string> lines = ReadLines(csv);
  ASSERT_GT(lines.size(), 1000u);
  // Line 1000 (1-based) cut to its first two fields.
  std::string& l = lines[999];
  const size_t c1 = l.find(',');
  ASSERT_NE(c1, std::string::npos);
  const size_t c2 = l.find(',', c1 + 1);
  ASSERT_NE(c2, std::string::npos);
  l = l.substr(0, c2);
  WriteLines(csv, lines);

  const RunOutcome r = Replay(copy_);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  EXPECT_EQ(r.health.losses, 0) << r.health.reason;
  EXPECT_LT(std::abs(r.final_estimate.td_s - intact.final_estimate.td_s), 1e-5)
      << "td " << r.final_estimate.td_s * 1e3 << " ms, intact " << intact.final_estimate.td_s * 1e3;
  EXPECT_GE(UpdatedFraction(r), 0.97);
  EXPECT_EQ(DiagnoseRun(r.result), "");
  std::cout << "malformed line: td " << 1e3 * r.final_estimate.td_s << " ms (intact "
            << 1e3 * intact.final_estimate.td_s << "), updated after init "
            << 100 * UpdatedFraction(r) << " % (intact " << 100 * UpdatedFraction(intact) << " %)\n";
}

TEST_F(DamagedRecording, TwoSecondImuGapIsALossTheFilterRecoversFrom) {
  const RunOutcome intact = Intact();
  const fs::path csv = copy_ / "mav0/imu0/data.csv";
  std::vector<std::string> lines = ReadLines(csv);
  ASSERT_GT(lines.size(), 3402u);
  // Data rows 3000..3399 (2 s at 200 Hz, t ~ 15 s); line 0 is the header.
  lines.erase(lines.begin() + 1 + 3000, lines.begin() + 1 + 3400);
  WriteLines(csv, lines);

  const RunOutcome r = Replay(copy_);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  EXPECT_GE(r.health.losses, 1);
  EXPECT_EQ(r.health.recoveries, r.health.losses);
  EXPECT_FALSE(r.health.lost) << r.health.reason;
  EXPECT_NE(r.health.reason.find("IMU gap"), std::string::npos) << r.health.reason;
  EXPECT_EQ(r.result.counters.imu_gaps, 1);
  EXPECT_LT(std::abs(r.final_estimate.td_s - intact.final_estimate.td_s), 1e-4)
      << "td " << r.final_estimate.td_s * 1e3 << " ms, intact " << intact.final_estimate.td_s * 1e3;
  EXPECT_EQ(DiagnoseRun(r.result), "");
  std::cout << "2 s IMU gap: " << r.health.losses << " loss(es), " << r.health.recoveries
            << " recovery(ies); td " << 1e3 * r.final_estimate.td_s << " ms (intact "
            << 1e3 * intact.final_estimate.td_s << ")\n";
  const std::vector<std::string> warnings = RunWarnings(r.result);
  EXPECT_TRUE(std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) {
    return w.find("recover") != std::string::npos;
  })) << "the recovery is reported";
}

}  // namespace
}  // namespace tdvio
