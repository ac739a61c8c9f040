// End-to-end tests of the tdvio_replay program on a simulated dataset written to a scratch
// folder (sim::WriteSimulatedRun: EuRoC layout, landmarks.csv, camchain-imucam.yaml,
// imu.yaml): a good run writes the documented outputs (io/run_output.h); bad inputs end with
// exit code 2 and a message naming the file and the key; a malformed features.csv line is
// skipped, counted in summary.json, and the run completes.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/io/kalibr.h"
#include "io/temp_dir.h"
#include "sim/scenarios.h"
#include "sim/sim_io.h"
#include "sim/simulator.h"
#include "test_support/run_command.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::ReadText;
using testing::JsonNumber;
using testing::RunCommand;
using testing::Q;

const std::string kReplay = testing::ToolPath("tdvio_replay");

/// Runs tdvio_replay with `args` (already quoted), stdout and stderr to files in `dir`.
CliRun RunReplay(const std::string& dir, const std::string& args) {
  return RunCommand(Q(kReplay) + " " + args, dir);
}

/// A scratch folder holding an 8 s lm-map simulation (td = 30 ms, world landmarks).
class ReplayCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kReplay)) {
      GTEST_SKIP() << kReplay << " is not built (cmake --build ... --target tdvio_replay)";
    }
    ASSERT_FALSE(tmp_.path().empty());
    sim::SimulationConfig cfg = sim::ScenarioConfig("lm-map");
    cfg.duration_s = 8.0;
    run_ = sim::Simulate(cfg, 5);
    data_ = tmp_.File("run");
    sim::WriteSimulatedRun(data_, run_);
  }

  /// Arguments of a run over `dataset` with the given calibration files, output to `out`.
  std::string Args(const std::string& dataset, const std::string& camchain,
                   const std::string& imu, const std::string& out) const {
    return "--dataset " + Q(dataset) + " --camchain " + Q(camchain) + " --imu " + Q(imu) +
           " --landmark-frame world --init groundtruth --quiet --out " + Q(out);
  }
  std::string GoodArgs(const std::string& out) const {
    return Args(data_, data_ + "/camchain-imucam.yaml", data_ + "/imu.yaml", out);
  }

  /// A copy of the camchain with `from` replaced by `to` (which must occur).
  std::string EditedCamchain(const std::string& from, const std::string& to) const {
    std::string text = ReadText(data_ + "/camchain-imucam.yaml");
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the camchain:\n" << text;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return tmp_.Write("bad-camchain.yaml", text);
  }

  testing::TempDir tmp_;
  sim::SimulatedRun run_;
  std::string data_;
};

// The initial guess of td is 10 ms off (timeshift_cam_imu 0.02 instead of the true 0.03).
TEST_F(ReplayCli, GoodRunWritesTheDocumentedOutputs) {
  const std::string out = tmp_.File("out");
  const std::string cam = EditedCamchain("timeshift_cam_imu: 0.03", "timeshift_cam_imu: 0.02");
  const CliRun r = RunReplay(tmp_.path(), Args(data_, cam, data_ + "/imu.yaml", out));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  for (const char* f : {"trajectory_tum.txt", "td.csv", "calibration.yaml", "summary.json"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  }
  // trajectory_tum.txt: one "t_s tx ty tz qx qy qz qw" line per processed frame.
  std::istringstream tum(ReadText(out + "/trajectory_tum.txt"));
  std::string line;
  int poses = 0;
  while (std::getline(tum, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::vector<double> v;
    double x;
    while (ls >> x) v.push_back(x);
    ASSERT_EQ(v.size(), 8u) << line;
    for (double e : v) EXPECT_TRUE(std::isfinite(e)) << line;
    ++poses;
  }
  EXPECT_GE(poses, static_cast<int>(run_.dataset.frames.size()) - 2);
  // td.csv: t_ns,td_s,td_sigma_s.
  const std::string td = ReadText(out + "/td.csv");
  EXPECT_NE(td.find("t_ns,td_s,td_sigma_s"), std::string::npos) << td.substr(0, 200);
  // calibration.yaml: Kalibr keys.
  const std::string cal = ReadText(out + "/calibration.yaml");
  for (const char* k : {"cam0", "T_cam_imu", "timeshift_cam_imu", "intrinsics",
                        "distortion_coeffs"}) {
    EXPECT_NE(cal.find(k), std::string::npos) << k << " not in calibration.yaml:\n" << cal;
  }
  // summary.json: the documented keys, and sane numbers.
  const std::string js = ReadText(out + "/summary.json");
  for (const char* k : {"status", "td_s", "td_sigma_s", "T_cam_imu", "frames_used",
                        "observations_rejected", "wall_s", "imu_gaps", "input_lines_skipped",
                        "inputs"}) {
    EXPECT_NE(js.find("\"" + std::string(k) + "\""), std::string::npos) << k << " in\n" << js;
  }
  EXPECT_NE(js.find("\"ok\""), std::string::npos) << js;
  const double td_s = JsonNumber(js, "td_s"), td_sigma_s = JsonNumber(js, "td_sigma_s");
  EXPECT_GT(td_sigma_s, 0.0);
  EXPECT_LT(td_sigma_s, 0.003);
  EXPECT_LT(std::abs(td_s - run_.truth.calib.td_s), 3 * td_sigma_s) << td_s;
  // calibration.yaml reads back as a Kalibr camchain with the same td.
  bool has_T = false;
  const CameraImuCalibration c = LoadKalibrCamchain(out + "/calibration.yaml", "cam0", &has_T);
  EXPECT_TRUE(has_T);
  EXPECT_NEAR(c.td_s, td_s, 1e-9);
  EXPECT_LT(Eigen::AngleAxisd(c.q_C_I * run_.truth.calib.q_C_I.conjugate()).angle(), 0.01);
  // Every frame updates, alone or held for the first update (the first window).
  EXPECT_GE(JsonNumber(js, "frames_used") + JsonNumber(js, "frames_held"),
            static_cast<double>(run_.dataset.frames.size()) - 2);
  EXPECT_EQ(JsonNumber(js, "input_lines_skipped"), 0.0);
  EXPECT_EQ(JsonNumber(js, "imu_gaps"), 0.0);
}

// --threaded (the streaming estimator, two producer threads) as fast as the filter goes:
// the same files as the deterministic replay, byte for byte, and the streaming statistics.
TEST_F(ReplayCli, ThreadedAsFastAsPossibleWritesTheDeterministicFiles) {
  const std::string det = tmp_.File("det"), thr = tmp_.File("thr");
  const CliRun a = RunReplay(tmp_.path(), GoodArgs(det));
  ASSERT_EQ(a.exit_code, 0) << a.err << a.out;
  const CliRun b = RunReplay(tmp_.path(), GoodArgs(thr) + " --threaded");
  ASSERT_EQ(b.exit_code, 0) << b.err << b.out;
  for (const char* f : {"trajectory_tum.txt", "td.csv", "extrinsics.csv", "calibration.yaml"}) {
    EXPECT_EQ(ReadText(det + "/" + f), ReadText(thr + "/" + f)) << f;
  }
  EXPECT_NE(b.out.find("frames dropped at the full frame queue: 0"), std::string::npos) << b.out;
  EXPECT_NE(b.out.find("IMU-rate, from the sample's arrival"), std::string::npos) << b.out;
}

// Mode slam, --threaded as fast as the filter goes: landmarks_estimated.csv (the final SLAM
// landmarks, through StreamingEstimator::Landmarks) is the deterministic replay's, byte for
// byte, and not empty.
TEST_F(ReplayCli, ThreadedSlamWritesTheDeterministicLandmarks) {
  const std::string det = tmp_.File("slam_det"), thr = tmp_.File("slam_thr");
  const CliRun a = RunReplay(tmp_.path(), GoodArgs(det) + " --mode slam");
  ASSERT_EQ(a.exit_code, 0) << a.err << a.out;
  const CliRun b = RunReplay(tmp_.path(), GoodArgs(thr) + " --mode slam --threaded");
  ASSERT_EQ(b.exit_code, 0) << b.err << b.out;
  const std::string lm_det = ReadText(det + "/landmarks_estimated.csv");
  std::istringstream lines(lm_det);
  std::string line;
  int rows = 0;
  while (std::getline(lines, line)) rows += !line.empty();
  EXPECT_GT(rows, 5) << lm_det;  // the header and landmarks
  EXPECT_EQ(ReadText(thr + "/landmarks_estimated.csv"), lm_det);
  EXPECT_EQ(ReadText(thr + "/trajectory_tum.txt"), ReadText(det + "/trajectory_tum.txt"));
}

// At 4x real time (2 s for the 8 s run) the filter keeps up with the live options; --rate
// without --threaded is refused.
TEST_F(ReplayCli, ThreadedAtARateRunsAndRateAloneIsRefused) {
  const std::string out = tmp_.File("rate");
  const CliRun r = RunReplay(tmp_.path(), GoodArgs(out) + " --threaded --rate 4");
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const std::string js = ReadText(out + "/summary.json");
  EXPECT_GE(JsonNumber(js, "frames_used") + JsonNumber(js, "frames_held"),
            static_cast<double>(run_.dataset.frames.size()) - 2);
  const CliRun bad = RunReplay(tmp_.path(), GoodArgs(out) + " --rate 4");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--rate"), std::string::npos) << bad.err;
}

TEST_F(ReplayCli, WrongCameraModelNamesFileAndKey) {
  const std::string cam = EditedCamchain("camera_model: pinhole", "camera_model: omni");
  const CliRun r =
      RunReplay(tmp_.path(), Args(data_, cam, data_ + "/imu.yaml", tmp_.File("out")));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(cam), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("camera_model"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("omni"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp_.File("out/summary.json")));
}

TEST_F(ReplayCli, WrongDistortionModelNamesFileAndKey) {
  const std::string cam =
      EditedCamchain("distortion_model: radtan", "distortion_model: fisheye62");
  const CliRun r =
      RunReplay(tmp_.path(), Args(data_, cam, data_ + "/imu.yaml", tmp_.File("out")));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(cam), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("distortion_model"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("fisheye62"), std::string::npos) << r.err;
}

TEST_F(ReplayCli, MissingImuYamlIsNamed) {
  const std::string imu = tmp_.File("no-such-imu.yaml");
  const CliRun r = RunReplay(
      tmp_.path(), Args(data_, data_ + "/camchain-imucam.yaml", imu, tmp_.File("out")));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(imu), std::string::npos) << r.err;
}

// An output folder that cannot be made (under a regular file) is refused before the run,
// not after it.
TEST_F(ReplayCli, OutputFolderThatCannotBeMadeIsRefusedBeforeTheRun) {
  const std::string file = tmp_.Write("a-file", "x\n");
  const CliRun r = RunReplay(tmp_.path(), GoodArgs(file + "/out"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("cannot create directory"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("read "), std::string::npos) << r.out;  // the dataset was not read
}

// The dataset folder has everything but its mav0 folder is misnamed (mav1); and an empty
// folder.
TEST_F(ReplayCli, DatasetWithoutMav0Fails) {
  fs::rename(data_ + "/mav0", data_ + "/mav1");
  const std::string empty = tmp_.File("empty-dataset");
  fs::create_directories(empty);
  for (const std::string& dir : {data_, empty}) {
    const CliRun r = RunReplay(tmp_.path(), Args(dir, data_ + "/camchain-imucam.yaml",
                                                 data_ + "/imu.yaml", tmp_.File("out")));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(dir), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("imu0/data.csv"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp_.File("out/summary.json")));
  }
}

TEST_F(ReplayCli, MalformedFeatureLineIsSkippedAndCounted) {
  const std::string path = data_ + "/mav0/cam0/features.csv";
  std::string text = ReadText(path);
  // A malformed line in the middle of the file (after ~half of the lines).
  size_t at = text.size() / 2;
  at = text.find('\n', at);
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 1, "1600000004000000000,17,not-a-number\n");
  std::ofstream(path, std::ios::binary) << text;

  const std::string out = tmp_.File("out");
  const CliRun r = RunReplay(tmp_.path(), GoodArgs(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The warning names the file and the line.
  EXPECT_NE(r.err.find("features.csv:"), std::string::npos) << r.err;
  const std::string js = ReadText(out + "/summary.json");
  EXPECT_EQ(JsonNumber(js, "input_lines_skipped"), 1.0) << js;
  EXPECT_NE(js.find("\"ok\""), std::string::npos) << js;
  // Every frame updates, alone or held for the first update (the first window).
  EXPECT_GE(JsonNumber(js, "frames_used") + JsonNumber(js, "frames_held"),
            static_cast<double>(run_.dataset.frames.size()) - 2);
}

}  // namespace
}  // namespace tdvio
