// tdvio_lcm_node: the live node on LCM (src/lcm/lcm_node.h). Subscribes to IMU samples and
// images or pre-tracked features, feeds the streaming estimator, publishes the camera-rate
// estimate, the IMU-rate state and a 1 Hz status; on SIGINT/SIGTERM it stops cleanly and
// writes the final calibration (Kalibr keys plus sigmas) to --calibration-out.
// A thin program: everything it does is a library call.
//
// Exit codes: 0 stopped with an estimate, 2 bad input, 3 stopped without any estimate.
// Signals: SIGINT and SIGTERM are blocked before any thread starts (every thread inherits
// the mask) and polled by the handler loop with sigtimedwait: no signal handler, no global.
#include <signal.h>

#include <cstring>
#include <ctime>
#include <iostream>
#include <optional>
#include <string>

#include "tdvio/core/error.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "tdvio/pipeline/streaming_estimator.h"
#include "core/cli_args.h"
#include "lcm/lcm_node.h"
#include "lcm/node_options.h"
#include "lcm/node_report.h"

namespace {

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_lcm_node");
  args.Option("lcm-url", "LCM provider URL (tcpq://HOST:PORT through a hub, memq://, udpm://...)",
              "", true)
      .Option("camchain", "Kalibr camchain-imucam yaml: intrinsics, initial T_cam_imu, "
                          "timeshift_cam_imu", "", true)
      .Option("imu", "Kalibr imu yaml (noise densities)", "", true)
      .Option("config", "estimator options yaml, with the node's options under lcm_node: "
                        "(channels, queues, status period)", "")
      .Option("mode", "map | msckf | slam", "map")
      .Option("target", "Kalibr aprilgrid yaml: the board's corners as the map (map mode), "
                        "and the AprilGrid front end for images", "")
      .Option("landmarks", "landmarks.csv (id,x,y,z): the map (map mode)", "")
      .Option("landmark-frame", "map landmarks in: board | world", "board")
      .Option("init", "static | groundtruth (needs --groundtruth)", "static")
      .Option("groundtruth", "EuRoC-layout folder whose ground truth gives the initial state "
                             "(--init groundtruth; simulations)", "")
      .Option("calibration-out", "write the final calibration here on shutdown (Kalibr keys "
                                 "plus sigmas)", "");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;

  // Signals are polled, not handled: block them before the estimator's threads start.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  if (pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr) != 0) {
    throw std::runtime_error("cannot block SIGINT/SIGTERM");
  }

  tdvio::LcmNodeConfig config;
  if (!args.Get("config").empty()) config = tdvio::LoadLcmNodeConfig(args.Get("config"));
  tdvio::EstimatorOptions& options = config.estimator;
  if (!tdvio::ParseFilterMode(args.Get("mode"), &options.mode)) {
    throw tdvio::InputError("--mode: expected map, msckf or slam, got '" + args.Get("mode") + "'");
  }
  if (!tdvio::ParseInitMode(args.Get("init"), &options.init.mode)) {
    throw tdvio::InputError("--init: expected static or groundtruth, got '" + args.Get("init") + "'");
  }
  const std::string why = options.validate();
  if (!why.empty()) throw tdvio::InputError("estimator options: " + why);
  const std::string lf = args.Get("landmark-frame");
  if (lf != "board" && lf != "world") {
    throw tdvio::InputError("--landmark-frame: expected board or world, got '" + lf + "'");
  }
  const tdvio::CameraImuCalibration calib = tdvio::LoadInitialCamchain(args.Get("camchain"));
  const tdvio::ImuNoise noise = tdvio::LoadKalibrImu(args.Get("imu"));

  tdvio::StreamingEstimator estimator(config.node.streaming, options, calib, noise);
  const bool map = options.mode == tdvio::FilterMode::kMap;
  std::optional<tdvio::AprilGridTarget> target;
  if (!args.Get("target").empty()) target = tdvio::LoadAprilGrid(args.Get("target"));
  if (map) {
    std::vector<tdvio::Landmark> landmarks;
    if (!args.Get("landmarks").empty()) {
      landmarks = tdvio::ReadLandmarksCsv(args.Get("landmarks"));
    } else if (target) {
      landmarks = target->CornerLandmarks();
    } else {
      throw tdvio::InputError("--mode map: needs --landmarks landmarks.csv or --target aprilgrid.yaml");
    }
    estimator.SetMapLandmarks(landmarks, lf == "board" ? tdvio::LandmarkFrame::kBoard
                                                       : tdvio::LandmarkFrame::kWorld);
  }
  if (options.init.mode == tdvio::InitMode::kGroundTruth) {
    if (args.Get("groundtruth").empty()) {
      throw tdvio::InputError("--init groundtruth: needs --groundtruth DATASET_DIR");
    }
    const tdvio::Dataset gt = tdvio::ReadDataset(args.Get("groundtruth"));
    estimator.SetGroundTruthInit(tdvio::GroundTruthInitSample(gt, calib.td_s, args.Get("groundtruth")));
  }
  // Images go through the estimator's front-end thread: AprilGrid corners in map mode (with
  // --target), KLT tracks otherwise. Map mode from a landmarks.csv takes features only.
  if (map && target) {
    estimator.SetImageFrontend(tdvio::StreamingEstimator::ImageFrontendKind::kAprilGrid, *target);
  } else if (!map) {
    estimator.SetImageFrontend(tdvio::StreamingEstimator::ImageFrontendKind::kKlt);
  }

  std::cout << "# tdvio_lcm_node effective configuration\n";
  options.Print(std::cout);
  config.node.Print(std::cout);
  tdvio::LcmNode node(args.Get("lcm-url"), config.node, &estimator);
  const timespec no_wait{0, 0};
  int signal_number = 0;
  auto stop_requested = [&] {
    const int s = sigtimedwait(&stop_signals, nullptr, &no_wait);
    if (s > 0) signal_number = s;
    return s > 0;
  };
  node.Run(stop_requested, [&] {
    std::cout << "ready: subscribed on " << args.Get("lcm-url") << std::endl;
  });
  std::cout << "stopped" << (signal_number ? " by " + std::string(strsignal(signal_number)) : "")
            << "\n";
  tdvio::PrintNodeReport(std::cout, node, estimator);
  const std::optional<tdvio::StreamOutput> latest = estimator.Latest();
  if (!args.Get("calibration-out").empty()) {
    if (!latest) {
      std::cerr << "tdvio_lcm_node: no estimate: " << args.Get("calibration-out")
                << " not written\n";
      return 3;
    }
    tdvio::WriteNodeCalibration(args.Get("calibration-out"), calib, *latest);
    std::cout << "calibration: " << args.Get("calibration-out") << "\n";
  }
  return latest ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_lcm_node", [&] { return Run(argc, argv); });
}
