// Issue 17 end to end with the real LCM tools over tcpq:// on loopback (never udpm://): LCM's
// Java hub (TCPService), lcm-logplayer playing a log that tdvio_to_lcmlog made, the node on
// the same URL, lcm-logger recording everything; the recorded estimates' final td against the
// offline replay (tdvio_replay) of the same data. Every process a test starts is stopped by
// ChildProcess (its destructor; the kernel if the test dies).
//   - features of ../shared/data/euroc_imu_april, map mode (board), live queue defaults;
//   - the same log damaged: 1% of messages corrupted, IMU bursts and gaps;
//   - images of a rendered sequence (tdvio_sim --render), KLT + MSCKF; and at 5x speed with
//     the live defaults (drops counted; what is left of 140 images does not make td converge,
//     so only the accounting and the IMU-rate output are checked there).
#include <signal.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/io/kalibr.h"
#include "io/temp_dir.h"
#include "lcm/live_tools.h"
#include "lcm/recorded_run.h"
#include "test_support/run_command.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;
using testing::ChildProcess;
using testing::JsonNumber;
using testing::ReadText;
using testing::RunCommand;
using testing::Q;

const std::string kBin = TDVIO_BINARY_DIR;
const std::string kSrc = TDVIO_SOURCE_DIR;
const std::string kLcmJar = "/usr/share/java/lcm.jar";

bool OnPath(const std::string& program) {
  return std::system(("command -v " + program + " > /dev/null 2>&1").c_str()) == 0;
}

struct LiveResult {
  RecordedRun recorded;
  std::string node_log;
  int node_exit = -1;
};

class LiveTools : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(tmp_.path().empty());
    for (const char* p : {"java", "lcm-logger", "lcm-logplayer"}) {
      if (!OnPath(p)) GTEST_SKIP() << p << " is not installed (Debian liblcm-bin, default-jre)";
    }
    if (!fs::exists(kLcmJar)) GTEST_SKIP() << kLcmJar << " is missing (Debian liblcm-java)";
  }

  /// Offline: tdvio_replay `args` --out tmp/<name>; its final td.
  double OfflineTd(const std::string& name, const std::string& args) {
    const testing::CliRun r = RunCommand(
        Q(kBin + "/tdvio_replay") + " " + args + " --quiet --out " + Q(tmp_.File(name)), tmp_.path());
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    return JsonNumber(ReadText(tmp_.File(name) + "/summary.json"), "td_s");
  }

  /// tdvio_to_lcmlog `args` --out tmp/<name>.lcmlog; its output line.
  std::string MakeLog(const std::string& name, const std::string& args) {
    const testing::CliRun r = RunCommand(
        Q(kBin + "/tdvio_to_lcmlog") + " " + args + " --out " + Q(tmp_.File(name + ".lcmlog")),
        tmp_.path());
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    return r.out;
  }

  /// Hub, logger, node (`node_args`), then lcm-logplayer -s `speed` on tmp/<log>.lcmlog; the
  /// node stopped by SIGINT once the player is done, then the logger; what it recorded.
  void RunLive(const std::string& name, const std::string& log,
               const std::vector<std::string>& node_args, double speed, LiveResult* out) {
    const int port = testing::FreeLoopbackPort();
    ASSERT_GT(port, 0);
    const std::string url = "tcpq://127.0.0.1:" + std::to_string(port);
    ChildProcess hub({"java", "-cp", kLcmJar, "lcm.lcm.TCPService", std::to_string(port)},
                     tmp_.File(name + "-hub.log"));
    ASSERT_TRUE(hub.started());
    ASSERT_TRUE(testing::WaitForPort(port, 30)) << ReadText(tmp_.File(name + "-hub.log"));
    const std::string recorded = tmp_.File(name + "-recorded.lcmlog");
    ChildProcess logger({"lcm-logger", "--lcm-url=" + url, "-f", recorded},
                        tmp_.File(name + "-logger.log"));
    std::vector<std::string> node_argv = {kBin + "/tdvio_lcm_node", "--lcm-url", url};
    node_argv.insert(node_argv.end(), node_args.begin(), node_args.end());
    const std::string node_log = tmp_.File(name + "-node.log");
    ChildProcess node(node_argv, node_log);
    ASSERT_TRUE(testing::WaitForText(node_log, "ready:", 60)) << ReadText(node_log);
    std::this_thread::sleep_for(std::chrono::seconds(1));  // the logger's subscription
    ChildProcess player({"lcm-logplayer", "--lcm-url=" + url, "-s", std::to_string(speed),
                         tmp_.File(log + ".lcmlog")},
                        tmp_.File(name + "-player.log"));
    ASSERT_EQ(player.Wait(600), 0) << ReadText(tmp_.File(name + "-player.log"));
    std::this_thread::sleep_for(std::chrono::seconds(2));  // the last frames through the filter
    node.Signal(SIGINT);
    out->node_exit = node.Wait(60);
    out->node_log = ReadText(node_log);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    logger.Signal(SIGINT);
    EXPECT_GE(logger.Wait(20), 0);
    hub.Signal(SIGTERM);
    hub.Wait(10);
    out->recorded = ReadRecordedRun(recorded, LcmChannels());
    std::cout << "[" << name << "] ";
    PrintRecordedRun(std::cout, out->recorded);
  }

  /// The map-mode (board) arguments of euroc_imu_april, from the demo's initial guess.
  std::vector<std::string> AprilArgs(const std::string& data) const {
    return {"--camchain", testing::RepoDataPath("euroc_imu_april/initial-camchain-imucam.yaml"),
            "--imu", data + "/imu.yaml", "--config", kSrc + "/config/map_board.yaml",
            "--mode", "map", "--landmark-frame", "board"};
  }
  static std::string Joined(const std::vector<std::string>& v) {
    std::string s;
    for (const std::string& a : v) s += Q(a) + " ";
    return s;
  }

  testing::TempDir tmp_;
};

TEST_F(LiveTools, EurocImuAprilFeaturesMapBoardMatchTheOfflineReplay) {
  TDVIO_SHARED_DATA_OR_RETURN(data, "euroc_imu_april");
  const std::vector<std::string> args = AprilArgs(data);
  const double td_offline = OfflineTd("offline", Joined(args) + "--dataset " + Q(data));
  MakeLog("april", "--dataset " + Q(data) + " --features");
  std::vector<std::string> node_args = args;
  for (const std::string& a : {std::string("--landmarks"), data + "/landmarks.csv",
                               std::string("--calibration-out"), tmp_.File("calib.yaml")}) {
    node_args.push_back(a);
  }
  LiveResult live;
  RunLive("april", "april", node_args, 4.0, &live);
  EXPECT_EQ(live.node_exit, 0) << live.node_log;
  const RecordedRun& r = live.recorded;
  // Everything played reached the logger, and the node got it all.
  EXPECT_EQ(r.imu_inputs, 14374);
  EXPECT_EQ(r.frame_inputs, 1439);
  ASSERT_TRUE(r.last_status.has_value());
  const status_t& s = *r.last_status;
  EXPECT_FALSE(s.running);  // the final status, published after the stop, arrived
  EXPECT_EQ(s.imu_received, 14374);
  EXPECT_EQ(s.features_received, 1439);
  EXPECT_EQ(s.decode_truncated + s.decode_wrong_type + s.decode_wrong_size + s.decode_non_finite, 0);
  // Every estimate the node published was recorded; every frame has an output or a counted drop.
  EXPECT_EQ(r.estimates, s.estimates_published);
  EXPECT_EQ(s.outputs + s.frames_dropped_queue_full, 1439);
  EXPECT_EQ(r.imu_rate, 14374);
  ASSERT_TRUE(r.last.has_value());
  std::cout << "live td " << 1e3 * r.last->td_s << " ms, offline " << 1e3 * td_offline
            << " ms; frames dropped at the full queue " << s.frames_dropped_queue_full << "\n";
  EXPECT_NEAR(r.last->td_s, td_offline, 1e-4);
  // The final calibration, with its sigmas.
  const KalibrCamchainEntry cal = ReadKalibrCamchainEntry(tmp_.File("calib.yaml"));
  ASSERT_TRUE(cal.sigmas.has_value());
  EXPECT_EQ(cal.calib.td_s, r.last->td_s);
  EXPECT_GT(cal.sigmas->td_sigma_s, 0.0);
}

TEST_F(LiveTools, DamagedStreamIsCountedAndStillConverges) {
  TDVIO_SHARED_DATA_OR_RETURN(data, "euroc_imu_april");
  const std::vector<std::string> args = AprilArgs(data);
  const double td_offline = OfflineTd("offline", Joined(args) + "--dataset " + Q(data));
  const std::string made = MakeLog(
      "damaged", "--dataset " + Q(data) + " --features --corrupt 0.01 --seed 7 "
                 "--imu-burst-period-s 3 --imu-burst-samples 20 --imu-gap-period-s 10 --imu-gap-s 0.1");
  const size_t at = made.find(" corrupted on purpose");
  ASSERT_NE(at, std::string::npos) << made;
  const int64_t corrupted = std::stoll(made.substr(made.rfind("; ", at) + 2));
  EXPECT_GT(corrupted, 100);  // 1% of 15,813
  std::vector<std::string> node_args = args;
  node_args.push_back("--landmarks");
  node_args.push_back(data + "/landmarks.csv");
  LiveResult live;
  RunLive("damaged", "damaged", node_args, 4.0, &live);
  EXPECT_EQ(live.node_exit, 0) << live.node_log;  // stayed up
  const RecordedRun& r = live.recorded;
  ASSERT_TRUE(r.last_status.has_value());
  const status_t& s = *r.last_status;
  // Every corrupted message counted by its cause, none fed to the filter.
  EXPECT_EQ(s.decode_truncated + s.decode_wrong_type + s.decode_wrong_size + s.decode_non_finite,
            corrupted);
  EXPECT_GT(s.decode_truncated, 0);
  EXPECT_GT(s.decode_wrong_type, 0);
  EXPECT_GT(s.decode_wrong_size, 0);
  EXPECT_GT(s.decode_non_finite, 0);
  EXPECT_GE(s.imu_gaps, 6);  // 7 cut gaps of 0.1 s (over max_imu_gap_s)
  ASSERT_TRUE(r.last.has_value());
  std::cout << "damaged: live td " << 1e3 * r.last->td_s << " +- " << 1e3 * r.last->td_sigma_s
            << " ms, offline (clean) " << 1e3 * td_offline << " ms\n";
  EXPECT_FALSE(r.last->lost);
  EXPECT_NEAR(r.last->td_s, td_offline, 1e-4);
  EXPECT_LT(r.last->td_sigma_s, 1e-4);
}

class LiveToolsRendered : public LiveTools {
 protected:
  /// lm-room 8 s, seed 2, td 15 ms, rendered (tdvio_sim --render) into tmp/rendered.
  std::string Render() {
    const std::string cfg = tmp_.Write("room8.yaml", "scenario: lm-room\nduration_s: 8\n");
    const std::string data = tmp_.File("rendered");
    const testing::CliRun r = RunCommand(Q(kBin + "/tdvio_sim") + " --config " + Q(cfg) +
                                             " --seed 2 --td-ms 15 --render --out " + Q(data),
                                         tmp_.path());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return data;
  }
  std::vector<std::string> MsckfArgs(const std::string& data) const {
    return {"--camchain", kSrc + "/config/camchains/euroc_v1_01_1deg_2cm.yaml", "--imu",
            data + "/imu.yaml", "--mode", "msckf", "--init", "groundtruth"};
  }
};

// The MSCKF's td depends on every image (the map mode's, after 1,400 frames, does not on a
// few early ones): the node runs with config/lcm_lossless.yaml (block instead of drop, LCM
// queues that hold the log), so that a loaded machine cannot make it drop one.
TEST_F(LiveToolsRendered, ImagesThroughKltAndMsckfMatchTheOfflineReplay) {
  const std::string data = Render();
  const std::vector<std::string> args = MsckfArgs(data);
  const double td_offline = OfflineTd("offline", Joined(args) + "--dataset " + Q(data));
  MakeLog("images", "--dataset " + Q(data) + " --images");
  std::vector<std::string> node_args = args;
  for (const std::string& a : {std::string("--groundtruth"), data, std::string("--config"),
                               kSrc + "/config/lcm_lossless.yaml"}) {
    node_args.push_back(a);
  }
  LiveResult live;
  RunLive("rendered", "images", node_args, 2.0, &live);
  EXPECT_EQ(live.node_exit, 0) << live.node_log;
  const RecordedRun& r = live.recorded;
  ASSERT_TRUE(r.last_status.has_value());
  EXPECT_EQ(r.last_status->images_received, r.frame_inputs);
  EXPECT_GT(r.frame_inputs, 100);
  EXPECT_EQ(r.last_status->images_dropped_queue_full, 0);
  EXPECT_EQ(r.last_status->outputs, r.frame_inputs);
  ASSERT_TRUE(r.last.has_value());
  std::cout << "rendered: live td " << 1e3 * r.last->td_s << " ms, offline " << 1e3 * td_offline
            << " ms, truth 15 ms; images dropped " << r.last_status->images_dropped_queue_full
            << "\n";
  EXPECT_NEAR(r.last->td_s, td_offline, 1e-4);
  EXPECT_NEAR(r.last->td_s, 0.015, 1e-3);
}

TEST_F(LiveToolsRendered, AtFiveTimesSpeedDropsAreCountedAndImuRateNeverStops) {
  const std::string data = Render();
  MakeLog("images", "--dataset " + Q(data) + " --images");
  std::vector<std::string> node_args = MsckfArgs(data);
  node_args.push_back("--groundtruth");
  node_args.push_back(data);
  LiveResult live;
  RunLive("fast", "images", node_args, 5.0, &live);
  EXPECT_EQ(live.node_exit, 0) << live.node_log;
  const RecordedRun& r = live.recorded;
  ASSERT_TRUE(r.last_status.has_value());
  const status_t& s = *r.last_status;
  // Each image is either through the filter (one estimate each) or dropped and counted.
  EXPECT_EQ(s.images_received, r.frame_inputs);
  EXPECT_EQ(s.outputs + s.images_dropped_queue_full + s.frames_dropped_queue_full +
                s.images_refused_by_frontend,
            s.images_received);
  // One IMU-rate state per IMU sample, and no long silence on its channel: at 5x the IMU
  // (100 Hz) arrives every 2 ms.
  EXPECT_EQ(r.imu_rate, s.imu_received);
  std::cout << "5x: images dropped " << s.images_dropped_queue_full << " of " << s.images_received
            << "; IMU-rate largest gap " << r.imu_rate_max_receive_gap_ms << " ms (received), "
            << s.imu_rate_max_gap_ms << " ms (node)\n";
  EXPECT_LT(s.imu_rate_max_gap_ms, 250.0);
  EXPECT_LT(r.imu_rate_max_receive_gap_ms, 1000.0);
}

}  // namespace
}  // namespace tdvio
