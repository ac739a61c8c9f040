// tdvio_dataset_montecarlo: a Monte Carlo over measurement-noise draws on one recorded
// simulated dataset (features.csv + landmarks.csv + ground truth + the true calibration):
// each trial replaces every feature observation by its true pixel plus N(0, sigma^2) per
// axis and replays the filter over the same trajectory and IMU record. Prints the
// measurement-model check, one row per trial (and one for the recorded data) and the
// distribution of the errors; writes them as JSON.
// A thin program over eval/dataset_monte_carlo.h: it parses, loads and prints.
#include <climits>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "tdvio/core/error.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "tdvio/io/true_calibration.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "eval/dataset_monte_carlo.h"

namespace {

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_dataset_montecarlo");
  args.Option("dataset", "EuRoC-layout dataset with mav0/cam0/features.csv, landmarks.csv (G) "
                         "and ground truth", "", true)
      .Option("camchain", "Kalibr camchain-imucam yaml: intrinsics and the initial T_cam_imu, "
                          "timeshift_cam_imu (the estimator's initial guess)", "", true)
      .Option("imu", "Kalibr imu yaml (noise densities)", "", true)
      .Option("config", "estimator options yaml", "")
      .Option("mode", "map | msckf | slam", "msckf")
      .Option("init", "static | groundtruth", "groundtruth")
      .Option("truth", "true calibration (truth.yaml, or a camchain); default <dataset>/truth.yaml",
              "")
      .Option("trials", "number of re-noised trials", "20")
      .Option("seed", "seed of the noise draws (trial i: SplitMix64(seed * phi + i))", "1")
      .Option("threads", "worker threads (joined; each trial has its own data and estimator)", "2")
      .Option("pixel-sigma-px", "sigma of the new pixel noise per axis [px]", "1")
      .Option("gt-interpolation", "ground-truth pose at t_cam + td for the true pixels: cubic | "
                                  "linear", "cubic")
      .Option("end-s", "stop each replay after this many seconds of data (0: all)", "0")
      .Option("out", "JSON output file (none when empty)", "");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  auto get_int = [&args](const std::string& key) {
    const long long v = args.GetInt(key);
    if (v < INT_MIN || v > INT_MAX) throw tdvio::InputError("--" + key + ": out of range");
    return static_cast<int>(v);
  };

  tdvio::eval::DatasetMonteCarloOptions o;
  o.sources = {args.Get("dataset"), args.Get("camchain"), args.Get("imu"), args.Get("config"),
               args.Get("truth").empty() ? args.Get("dataset") + "/truth.yaml" : args.Get("truth")};
  if (!o.sources.config.empty()) o.estimator = tdvio::LoadEstimatorOptions(o.sources.config);
  if (!tdvio::ParseFilterMode(args.Get("mode"), &o.estimator.mode)) {
    throw tdvio::InputError("--mode: expected map, msckf or slam, got '" + args.Get("mode") + "'");
  }
  if (!tdvio::ParseInitMode(args.Get("init"), &o.estimator.init.mode)) {
    throw tdvio::InputError("--init: expected static or groundtruth, got '" + args.Get("init") +
                            "'");
  }
  o.trials = get_int("trials");
  o.threads = get_int("threads");
  if (args.GetInt("seed") < 0) {
    throw tdvio::InputError("--seed: expected >= 0, got " + args.Get("seed"));
  }
  o.seed = static_cast<uint64_t>(args.GetInt("seed"));
  o.pixel_sigma_px = args.GetDouble("pixel-sigma-px");
  o.end_s = args.GetDouble("end-s");
  if (args.Get("gt-interpolation") == "linear") {
    o.truth_pixels.interpolation = tdvio::eval::GroundTruthInterpolation::kLinear;
  } else if (args.Get("gt-interpolation") != "cubic") {
    throw tdvio::InputError("--gt-interpolation: expected cubic or linear, got '" +
                            args.Get("gt-interpolation") + "'");
  }

  bool has_T = false;
  o.guess = tdvio::LoadKalibrCamchain(o.sources.camchain, "cam0", &has_T);
  if (!has_T) {
    throw tdvio::InputError(o.sources.camchain +
                            ": key 'cam0/T_cam_imu': an initial guess of T_cam_imu is needed");
  }
  o.noise = tdvio::LoadKalibrImu(o.sources.imu);
  o.truth = tdvio::LoadTrueCalibration(o.sources.truth);  // throws naming the file / key
  // The true pixels use the true intrinsics when the truth file has them, else the
  // camchain's (a minimal truth.yaml has only T_cam_imu and td).
  const bool truth_has_intrinsics = o.truth.intrinsics.validate().empty();
  if (!truth_has_intrinsics) o.truth.intrinsics = o.guess.intrinsics;
  const std::string why_opts = o.validate();
  if (!why_opts.empty()) throw tdvio::InputError("options: " + why_opts);

  std::cout << "# tdvio_dataset_montecarlo effective configuration\n";
  o.estimator.Print(std::cout);
  std::cout << "# dataset: " << o.sources.dataset << "\n# truth: " << o.sources.truth << " (td "
            << 1e3 * o.truth.td_s << " ms; intrinsics from "
            << (truth_has_intrinsics ? o.sources.truth : o.sources.camchain) << ")\n"
            << "# trials " << o.trials << ", seed " << o.seed << ", threads " << o.threads
            << ", pixel sigma " << o.pixel_sigma_px << " px\n";

  if (!args.Get("out").empty()) tdvio::csv::MakeParentDirectories(args.Get("out"));  // before the trials
  const tdvio::Dataset recorded = tdvio::ReadDataset(o.sources.dataset);
  for (const std::string& m : recorded.report.messages) std::cerr << "warning: " << m << "\n";
  std::cout << "read " << recorded.imu.size() << " IMU samples, " << recorded.frames.size()
            << " frames, " << recorded.landmarks.size() << " landmarks, "
            << recorded.groundtruth.size() << " ground-truth samples\n";

  const tdvio::eval::DatasetMonteCarloSummary s = tdvio::eval::RunDatasetMonteCarlo(recorded, o);
  tdvio::eval::PrintDatasetMonteCarlo(s, std::cout);
  if (!args.Get("out").empty()) {
    std::ofstream f(args.Get("out"));
    if (!f) throw tdvio::InputError(args.Get("out") + ": cannot open for writing");
    tdvio::eval::WriteDatasetMonteCarloJson(s, f);
    if (!f) throw tdvio::InputError(args.Get("out") + ": write failed");
    std::cout << "wrote " << args.Get("out") << "\n";
  }
  return s.trials_ok == o.trials && s.recorded.ok ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_dataset_montecarlo", [&] { return Run(argc, argv); });
}
