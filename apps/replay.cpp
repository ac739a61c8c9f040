// tdvio_replay: runs the filter over an EuRoC-layout dataset in timestamp order
// (deterministic: the image decoding and front end may run ahead on worker threads, with the
// same results) and writes trajectory, td, calibration and a summary. --threaded feeds it
// through the StreamingEstimator from two producer threads instead (--rate R: R x real time).
// A thin program: everything it does is a library call.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "tdvio/calib/tdicp_bootstrap.h"
#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "tdvio/pipeline/streaming_estimator.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "pipeline/image_frontend.h"
#include "pipeline/progress.h"
#include "pipeline/replay.h"
#include "pipeline/run_output.h"
#include "pipeline/streamed_replay.h"

namespace {

// Single-quoted for /bin/sh (a quote inside becomes '\'').
std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// tools/plot_run.py: installed at <prefix>/share/tdvio/tools next to <prefix>/bin, else the
// source tree's tools/ (running from a build tree).
std::string FindPlotScript() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path installed =
        exe.parent_path().parent_path() / "share" / "tdvio" / "tools" / "plot_run.py";
    if (std::filesystem::exists(installed, ec)) return installed.string();
  }
  return std::string(TDVIO_TOOLS_DIR) + "/plot_run.py";
}

// --bootstrap tdicp: TD-ICP's td and rotation as the filter's start, its sigmas (inflated)
// as the priors; the configured guess when it cannot answer. Prints what it did.
tdvio::RunBootstrap Bootstrap(const tdvio::Dataset& dataset, const tdvio::ImuNoise& noise,
                              double window_s, tdvio::CameraImuCalibration* calib,
                              tdvio::EstimatorOptions* options) {
  tdvio::RunBootstrap rb;
  rb.method = "tdicp";
  tdvio::TdIcpBootstrapOptions bo;
  bo.window_s = window_s;
  tdvio::SetBootstrapSourceFor(*options, &bo);
  rb.source = tdvio::TdIcpSourceName(bo.calibration.source);
  const tdvio::TdIcpBootstrap b =
      tdvio::BootstrapTdIcp(dataset, *calib, noise.gyro_noise_density, bo);
  rb.ok = b.ok;
  rb.message = b.message;
  rb.wall_s = b.wall_s;
  rb.prior_inflation = bo.prior_inflation;
  const tdvio::TdIcpCalibration& c = b.calibration;
  rb.td_s = b.seeded.td_s;
  rb.td_sigma_s = c.td_sigma_s;
  rb.rotation_change_deg = c.rotation_change_deg;
  rb.window_start_s = 1e-9 * static_cast<double>(c.window_start_ns - dataset.frames.front().t_ns);
  rb.window_end_s = 1e-9 * static_cast<double>(c.window_end_ns - dataset.frames.front().t_ns);
  rb.iterations = c.result.iterations;
  tdvio::ApplyTdIcpBootstrap(b, calib, options);
  if (b.ok) {
    rb.td_prior_sigma_s = b.td_prior_sigma_s;
    rb.rotation_prior_sigma_deg = b.rotation_prior_sigma_rad * tdvio::kRadToDeg;
  }
  std::cout << "bootstrap: " << b.message << "\n";
  if (b.ok) {
    std::cout << "bootstrap: td " << 1e3 * b.seeded.td_s << " ms (prior sigma "
              << 1e3 * b.td_prior_sigma_s << " ms), rotation changed by " << c.rotation_change_deg
              << " deg (prior sigma " << rb.rotation_prior_sigma_deg << " deg per axis), "
              << c.result.iterations << " iterations, " << b.wall_s << " s\n";
  }
  return rb;
}

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_replay");
  args.Option("dataset", "EuRoC-layout dataset folder", "", true)
      .Option("camchain", "Kalibr camchain-imucam yaml: intrinsics and the initial T_cam_imu, "
                          "timeshift_cam_imu", "", true)
      .Option("imu", "Kalibr imu yaml (noise densities)", "", true)
      .Option("config", "estimator options yaml (priors, gating, td model)", "")
      .Option("mode", "map | msckf | slam", "map")
      .Option("landmark-frame", "map landmarks in: board | world", "board")
      .Option("init", "static | groundtruth", "static")
      .Option("out", "output folder", "out/replay")
      .Option("target", "Kalibr aprilgrid yaml: map mode from images (corners detected in the PNGs)", "")
      .Flag("features", "use cam0/features.csv even when the dataset has PNGs")
      .Option("td-shift-ms", "add this shift to every camera timestamp (injection test)", "0")
      .Option("end-s", "stop after this many seconds of data (0: all)", "0")
      .Option("prefetch", "images decoded and run through the front end up to this many frames "
                          "ahead of the filter, on two worker threads (0: all on one thread; "
                          "the results are the same)", "4")
      .Flag("threaded", "feed the streaming estimator from two producer threads (IMU, frames; "
                        "images go through its own front-end thread) instead of the "
                        "deterministic replay")
      .Option("rate", "with --threaded: R x real time (1: live pace; frames are dropped "
                      "oldest-first if the filter falls behind); 0: as fast as the filter goes, "
                      "nothing dropped, the deterministic replay's results", "0")
      .Option("bootstrap", "none | tdicp: start the filter from TD-ICP's td and camera-IMU "
                           "rotation (map: board source; msckf, slam: tracks source)", "none")
      .Option("bootstrap-s", "length of the TD-ICP window [s] (the first with enough rotation)",
              "20")
      .Flag("plots", "write PNG plots with tools/plot_run.py (Debian python3-matplotlib)")
      .Flag("quiet", "no progress output");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;

  tdvio::EstimatorOptions options;
  if (!args.Get("config").empty()) options = tdvio::LoadEstimatorOptions(args.Get("config"));
  if (!tdvio::ParseFilterMode(args.Get("mode"), &options.mode)) {
    throw tdvio::InputError("--mode: expected map, msckf or slam, got '" + args.Get("mode") + "'");
  }
  if (!tdvio::ParseInitMode(args.Get("init"), &options.init.mode)) {
    throw tdvio::InputError("--init: expected static or groundtruth, got '" + args.Get("init") + "'");
  }
  const std::string lf = args.Get("landmark-frame");
  if (lf != "board" && lf != "world") {
    throw tdvio::InputError("--landmark-frame: expected board or world, got '" + lf + "'");
  }
  if (lf == "board" && options.mode == tdvio::FilterMode::kMap &&
      options.init.mode == tdvio::InitMode::kGroundTruth) {
    // The ground truth is in its own world frame; the board's pose in it (which the filter
    // would need: its world frame has the board's origin) is not an input of the replay.
    throw tdvio::InputError("--init groundtruth with --landmark-frame board: the ground truth's "
                            "frame is not the board's; use --init static (or landmarks in G "
                            "with --landmark-frame world)");
  }
  const std::string why_opts = options.validate();
  if (!why_opts.empty()) throw tdvio::InputError("estimator options: " + why_opts);

  tdvio::CameraImuCalibration calib = tdvio::LoadInitialCamchain(args.Get("camchain"));
  const tdvio::ImuNoise noise = tdvio::LoadKalibrImu(args.Get("imu"));

  tdvio::csv::MakeDirectories(args.Get("out"));  // before the run: a bad path loses nothing
  std::cout << "# tdvio_replay effective configuration\n";
  options.Print(std::cout);
  std::cout << "# dataset: " << args.Get("dataset") << "\n";

  tdvio::Dataset dataset = tdvio::ReadDataset(args.Get("dataset"));
  std::cout << "read " << dataset.imu.size() << " IMU samples, " << dataset.frames.size()
            << " frames, " << dataset.landmarks.size() << " landmarks, "
            << dataset.groundtruth.size() << " ground-truth samples\n";
  for (const std::string& m : dataset.report.messages) std::cerr << "warning: " << m << "\n";
  if (dataset.report.messages_dropped > 0) {
    std::cerr << "warning: " << dataset.report.messages_dropped << " more skipped lines\n";
  }
  const double shift_s = args.GetDouble("td-shift-ms") * 1e-3;
  if (shift_s != 0.0) {
    tdvio::ShiftCameraStamps(&dataset, shift_s);
    std::cout << "injected a shift of " << shift_s * 1e3 << " ms into every camera stamp\n";
  }

  if (options.mode == tdvio::FilterMode::kMap && !args.Get("target").empty()) {
    dataset.landmarks = tdvio::LoadAprilGrid(args.Get("target")).CornerLandmarks();
  }
  std::optional<tdvio::RunBootstrap> bootstrap;
  if (args.Get("bootstrap") == "tdicp") {
    bootstrap = Bootstrap(dataset, noise, args.GetDouble("bootstrap-s"), &calib, &options);
  } else if (args.Get("bootstrap") != "none") {
    throw tdvio::InputError("--bootstrap: expected none or tdicp, got '" + args.Get("bootstrap") + "'");
  }

  const bool threaded = args.FlagSet("threaded");
  const double rate = args.GetDouble("rate");
  if (!threaded && rate != 0.0) throw tdvio::InputError("--rate: only with --threaded");
  if (options.mode == tdvio::FilterMode::kMap && dataset.landmarks.empty()) {
    throw tdvio::InputError(args.Get("dataset") +
                            "/landmarks.csv: map mode needs landmarks (or --target)");
  }
  // The same configuration for either estimator.
  auto configure = [&](auto& est) {
    if (options.mode == tdvio::FilterMode::kMap) {
      est.SetMapLandmarks(dataset.landmarks, lf == "board" ? tdvio::LandmarkFrame::kBoard
                                                           : tdvio::LandmarkFrame::kWorld);
    }
    if (options.init.mode == tdvio::InitMode::kGroundTruth) {
      est.SetGroundTruthInit(
          tdvio::GroundTruthInitSample(dataset, calib.td_s, args.Get("dataset")));
    }
  };
  tdvio::Estimator estimator(options, calib, noise);
  configure(estimator);

  const long long prefetch = args.GetInt("prefetch");
  if (prefetch < 0 || prefetch > 1000) {
    throw tdvio::InputError("--prefetch: expected 0 to 1000 frames, got " + args.Get("prefetch"));
  }
  // Images win over features.csv unless --features says otherwise.
  std::unique_ptr<tdvio::ImageFrontend> frontend;
  tdvio::ReplayOptions ro;
  if (dataset.has_images && !args.FlagSet("features")) {
    if (options.mode == tdvio::FilterMode::kMap) {
      if (args.Get("target").empty()) {
        throw tdvio::InputError(args.Get("dataset") +
                                ": map mode from images needs --target aprilgrid.yaml (or "
                                "--features to use cam0/features.csv)");
      }
      frontend = std::make_unique<tdvio::ImageFrontend>(
          calib.intrinsics, tdvio::LoadAprilGrid(args.Get("target")));
    } else {
      frontend = std::make_unique<tdvio::ImageFrontend>(calib.intrinsics,
                                                        tdvio::KltTrackerOptions{});
    }
    std::cout << "front end: " << (options.mode == tdvio::FilterMode::kMap ? "AprilGrid" : "KLT")
              << " on the dataset's images\n";
    // Runs on RunReplay's worker thread when prefetching (the front end reads no filter state).
    ro.prepare_frame = [&](tdvio::CameraFrame* f, std::string* why) {
      return frontend->Process(f, why);
    };
    if (prefetch > 0 && !threaded) {  // --threaded: its frame producer decodes
      frontend->PrefetchImages(dataset.frames, static_cast<size_t>(prefetch));
      ro.prepare_ahead = static_cast<int>(prefetch);
    }
  } else if (!dataset.has_features) {
    throw tdvio::InputError(args.Get("dataset") +
                            ": neither images (mav0/cam0/data/*.png) nor cam0/features.csv");
  }
  if (args.GetDouble("end-s") > 0 && !dataset.imu.empty()) {
    ro.end_t_ns = dataset.imu.front().t_ns + tdvio::SecondsToNs(args.GetDouble("end-s"));
  }
  const double span_s = dataset.imu.empty()
                            ? 0.0
                            : tdvio::DtSeconds(dataset.imu.back().t_ns, dataset.imu.front().t_ns);
  tdvio::ProgressReporter progress(&std::cerr, static_cast<int64_t>(dataset.frames.size()), span_s,
                                   tdvio::ProgressReporter::IsTerminal(2));
  if (!args.FlagSet("quiet")) {
    ro.on_progress = [&](int64_t done, int64_t) { progress.Update(done); };
  }
  tdvio::ReplayResult result;
  std::optional<tdvio::StreamingStatus> streaming;
  if (threaded) {
    tdvio::StreamingEstimator streamer(tdvio::StreamedReplayStreamingOptions(rate, dataset),
                                       options, calib, noise);
    configure(streamer);
    tdvio::StreamedReplayOptions so;
    so.rate = rate;
    if (frontend) {
      // Images through AddImage: the streaming estimator's own front-end thread.
      if (options.mode == tdvio::FilterMode::kMap) {
        streamer.SetImageFrontend(tdvio::StreamingEstimator::ImageFrontendKind::kAprilGrid,
                                  tdvio::LoadAprilGrid(args.Get("target")));
      } else {
        streamer.SetImageFrontend(tdvio::StreamingEstimator::ImageFrontendKind::kKlt);
      }
      so.images = true;
    }
    so.on_progress = ro.on_progress;
    so.end_t_ns = ro.end_t_ns;
    std::cout << "streaming estimator, " << (rate > 0 ? std::to_string(rate) + " x real time"
                                                       : std::string("as fast as the filter goes"))
              << "\n";
    tdvio::StreamedReplayResult sr = tdvio::RunStreamedReplay(dataset, &streamer, so);
    result = std::move(sr.replay);
    streaming = sr.status;
  } else {
    result = tdvio::RunReplay(dataset, &estimator, ro);
  }
  if (!args.FlagSet("quiet")) progress.Finish();

  tdvio::RunInfo info{args.Get("dataset"), args.Get("camchain"), args.Get("imu"),
                      args.Get("config"), args.Get("mode"), lf, args.Get("init"), shift_s,
                      bootstrap};
  tdvio::WriteRunOutputs(args.Get("out"), info, dataset, calib, result);
  tdvio::PrintRunSummary(std::cout, dataset, result);
  if (streaming) tdvio::PrintStreamingStatus(std::cout, *streaming);
  if (frontend && !threaded) {  // --threaded: the streaming statistics say it
    const bool ahead = prefetch > 0;
    const tdvio::ImageFrontendCounters& fc = frontend->counters();
    const double n = static_cast<double>(std::max<int64_t>(fc.images_processed, 1));
    std::cout << "front end: " << fc.images_processed << " images, decoding "
              << 1e3 * fc.read_s / n << " ms/image"
              << (ahead ? " (on the prefetch thread)" : "") << ", front end "
              << 1e3 * (fc.wall_s - (ahead ? 0.0 : fc.read_s)) / n << " ms/image"
              << (ahead ? " (on the front-end thread, including waits for decoding)" : "")
              << "\n";
  }
  std::cout << "outputs: " << args.Get("out") << "\n";

  if (args.FlagSet("plots")) {
    const std::string script = FindPlotScript();
    std::string cmd = "/usr/bin/python3 " + ShellQuote(script) + " " + ShellQuote(args.Get("out"));
    if (!dataset.groundtruth.empty()) {
      cmd += " --groundtruth " +
             ShellQuote(args.Get("dataset") + "/mav0/state_groundtruth_estimate0/data.csv");
    }
    if (std::system(cmd.c_str()) != 0) std::cerr << "warning: plotting failed: " << cmd << "\n";
  }
  // 3: no trustworthy result (stopped, or lost track: see the summary's diagnosis).
  return tdvio::DiagnoseRun(result).empty() ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_replay", [&] { return Run(argc, argv); });
}
