// Images in, td out: short simulated sequences rendered to PNGs by tdvio_sim --render, then
// calibrated by tdvio_replay from the images alone (AprilGrid detection for the board in map
// mode, KLT tracks on textured walls in MSCKF mode), started at td = 0 with the extrinsics
// 1 deg / 2 cm off. Issue 4: a rendered sequence through front end + filter recovers td
// within 1 ms of the truth.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/io/kalibr.h"
#include "io/temp_dir.h"
#include "sim/sim_io.h"
#include "test_support/run_command.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::JsonNumber;
using testing::ReadText;
using testing::RunCommand;
using testing::Q;

const std::string kSim = testing::ToolPath("tdvio_sim");
const std::string kReplay = testing::ToolPath("tdvio_replay");

/// The simulation's true calibration with td = 0 and T_C_I rotated by 1 deg and moved 2 cm.
std::string WriteGuessCamchain(const std::string& dataset, const std::string& path) {
  CameraImuCalibration c = sim::ReadTruthYaml(dataset + "/truth.yaml").calib;
  c.td_s = 0.0;
  c.q_C_I = (Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 180.0,
                                                  Eigen::Vector3d(1, -1, 1).normalized())) *
             c.q_C_I)
                .normalized();
  c.p_C_I += 0.02 * Eigen::Vector3d(1, 1, -1).normalized();
  WriteKalibrCamchain(path, c, std::nullopt, "cam0");
  return path;
}

class RenderedReplay : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kSim) || !fs::exists(kReplay)) {
      GTEST_SKIP() << "tdvio_sim / tdvio_replay are not built";
    }
    ASSERT_FALSE(tmp_.path().empty());
  }

  /// Renders `sim_args` into tmp/<name>, replays it with `replay_args`; returns the true td
  /// and the summary.json text.
  std::string RenderAndReplay(const std::string& name, const std::string& sim_args,
                              const std::string& replay_args, double* true_td_s) {
    const std::string data = tmp_.File(name), out = tmp_.File(name + "-out");
    const CliRun sim = RunCommand(Q(kSim) + " " + sim_args + " --render --out " + Q(data),
                                  tmp_.path());
    EXPECT_EQ(sim.exit_code, 0) << sim.err;
    if (sim.exit_code != 0) return "";
    EXPECT_GT(std::distance(fs::directory_iterator(data + "/mav0/cam0/data"),
                            fs::directory_iterator{}),
              50);
    *true_td_s = sim::ReadTruthYaml(data + "/truth.yaml").calib.td_s;
    const std::string cam = WriteGuessCamchain(data, tmp_.File(name + "-guess.yaml"));
    const CliRun rep = RunCommand(Q(kReplay) + " --dataset " + Q(data) + " --camchain " +
                                      Q(cam) + " --imu " + Q(data + "/imu.yaml") + " " +
                                      replay_args + " --quiet --out " + Q(out),
                                  tmp_.path());
    EXPECT_EQ(rep.exit_code, 0) << rep.out << rep.err;
    // The images were used, not pre-computed observations.
    EXPECT_NE(rep.out.find("front end:"), std::string::npos) << rep.out;
    const std::string summary = ReadText(out + "/summary.json");
    std::cout << "[" << name << "] td " << 1e3 * JsonNumber(summary, "td_s") << " +- "
              << 1e3 * JsonNumber(summary, "td_sigma_s") << " ms, truth " << 1e3 * *true_td_s
              << " ms; " << JsonNumber(summary, "realtime_factor") << "x real time\n";
    return summary;
  }

  testing::TempDir tmp_;
};

TEST_F(RenderedReplay, BoardImagesThroughAprilGridAndMapMode) {
  double td_true = NAN;
  const std::string data = tmp_.File("board");
  const std::string summary = RenderAndReplay(
      "board", "--scenario ks-board1 --seed 3",
      "--mode map --landmark-frame board --init static --target " + Q(data + "/aprilgrid.yaml"),
      &td_true);
  ASSERT_FALSE(summary.empty());
  const double td = JsonNumber(summary, "td_s"), sigma = JsonNumber(summary, "td_sigma_s");
  EXPECT_NEAR(td, td_true, 1e-3) << summary;
  EXPECT_LT(std::abs(td - td_true), 4.0 * sigma + 1e-4) << summary;
  EXPECT_GT(JsonNumber(summary, "observations_used"), 5000) << summary;
  // The same replay with other options, output to tmp/<out>.
  auto replay_again = [&](const std::string& options, const std::string& out) {
    return RunCommand(
        Q(kReplay) + " --dataset " + Q(data) + " --camchain " +
            Q(tmp_.File("board-guess.yaml")) + " --imu " + Q(data + "/imu.yaml") +
            " --mode map --landmark-frame board --init static --target " +
            Q(data + "/aprilgrid.yaml") + " " + options + " --quiet --out " + Q(tmp_.File(out)),
        tmp_.path());
  };
  const std::string td_csv = ReadText(tmp_.File("board-out") + "/td.csv");
  const std::string trajectory = ReadText(tmp_.File("board-out") + "/trajectory_tum.txt");
  EXPECT_GT(td_csv.size(), 1000u);
  // The default run decodes and detects ahead on worker threads (--prefetch 4); all on one
  // thread gives the same estimates, to the printed digit.
  const CliRun seq = replay_again("--prefetch 0", "board-seq-out");
  ASSERT_EQ(seq.exit_code, 0) << seq.out << seq.err;
  EXPECT_EQ(ReadText(tmp_.File("board-seq-out") + "/td.csv"), td_csv);
  EXPECT_EQ(ReadText(tmp_.File("board-seq-out") + "/trajectory_tum.txt"), trajectory);
  // Through the streaming estimator, the images added by a producer thread and detected on
  // its own front-end thread (--threaded: AddImage), as fast as the filter goes: the same.
  const CliRun thr = replay_again("--threaded", "board-thr-out");
  ASSERT_EQ(thr.exit_code, 0) << thr.out << thr.err;
  EXPECT_NE(thr.out.find("through the front-end thread"), std::string::npos) << thr.out;
  EXPECT_EQ(ReadText(tmp_.File("board-thr-out") + "/td.csv"), td_csv);
  EXPECT_EQ(ReadText(tmp_.File("board-thr-out") + "/trajectory_tum.txt"), trajectory);
}

TEST_F(RenderedReplay, WallImagesThroughKltAndMsckf) {
  const std::string cfg = tmp_.Write("room.yaml", "scenario: lm-room\nduration_s: 8\n");
  double td_true = NAN;
  const std::string summary = RenderAndReplay(
      "walls", "--config " + Q(cfg) + " --seed 2 --td-ms 15",
      "--mode msckf --init groundtruth", &td_true);
  ASSERT_FALSE(summary.empty());
  EXPECT_NEAR(td_true, 0.015, 1e-12);
  const double td = JsonNumber(summary, "td_s"), sigma = JsonNumber(summary, "td_sigma_s");
  EXPECT_NEAR(td, td_true, 1e-3) << summary;
  EXPECT_LT(std::abs(td - td_true), 4.0 * sigma + 1e-4) << summary;
  EXPECT_GT(JsonNumber(summary, "msckf_tracks_used"), 500) << summary;
}

}  // namespace
}  // namespace tdvio
