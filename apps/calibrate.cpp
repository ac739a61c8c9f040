// tdvio_calibrate: batch (maximum-likelihood) camera-IMU calibration of a board recording:
// td, T_cam_imu with sigmas, Kalibr-style report and camchain yaml (README, "Tools";
// docs/math/batch_calibration.md). The logic is in the library (tdvio/calib/); this
// program reads the inputs, seeds (TD-ICP, a map-filter replay, or the camchain), and writes
// the outputs.
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "tdvio/calib/batch_calibration.h"
#include "tdvio/calib/batch_report.h"
#include "tdvio/calib/tdicp_bootstrap.h"
#include "tdvio/core/error.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/filter/estimator_options.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "pipeline/image_frontend.h"
#include "pipeline/replay.h"

namespace {

// --seed filter: the map-mode filter (board frame, static init) over the recording.
// With a TD-ICP bootstrap: started from its answer, with its priors.
tdvio::BatchSeed FilterSeed(const tdvio::Dataset& dataset, const tdvio::CameraImuCalibration& input,
                            const tdvio::ImuNoise& noise, const std::string& config,
                            const tdvio::TdIcpBootstrap* bootstrap) {
  tdvio::EstimatorOptions options;
  if (!config.empty()) options = tdvio::LoadEstimatorOptions(config);
  options.mode = tdvio::FilterMode::kMap;
  options.init.mode = tdvio::InitMode::kStatic;
  const std::string why = options.validate();
  if (!why.empty()) throw tdvio::InputError("--filter-config: " + why);
  tdvio::CameraImuCalibration calib = input;
  if (bootstrap != nullptr) tdvio::ApplyTdIcpBootstrap(*bootstrap, &calib, &options);
  tdvio::Estimator estimator(options, calib, noise);
  estimator.SetMapLandmarks(dataset.landmarks, tdvio::LandmarkFrame::kBoard);
  const tdvio::ReplayResult replay = tdvio::RunReplay(dataset, &estimator);
  std::vector<tdvio::EstimateSnapshot> states;
  for (const tdvio::ReplayRecord& r : replay.records) states.push_back(r.estimate);
  const std::string diagnosis = tdvio::DiagnoseRun(replay);
  if (!diagnosis.empty()) std::cerr << "warning: filter seed: " << diagnosis << "\n";
  std::cout << "filter seed: " << states.size() << " states in " << replay.wall_s << " s, td "
            << (states.empty() ? 0.0 : states.back().td_s * 1e3) << " ms\n";
  return tdvio::BatchSeedFromFilter(calib, states);
}

// --seed tdicp*: TD-ICP's td and camera-IMU rotation on the first window that answers (the
// replay's bootstrap); when none does, the input calibration stands (said on stderr).
tdvio::TdIcpBootstrap TdIcpSeed(const tdvio::Dataset& dataset, const tdvio::CameraImuCalibration& calib,
                                const tdvio::ImuNoise& noise) {
  tdvio::TdIcpBootstrap b =
      tdvio::BootstrapTdIcp(dataset, calib, noise.gyro_noise_density, tdvio::TdIcpBootstrapOptions{});
  if (!b.ok) {
    std::cerr << "warning: TD-ICP seed: " << b.message << "; starting from the camchain\n";
    return b;
  }
  std::cout << "TD-ICP seed: td " << b.seeded.td_s * 1e3 << " ms, rotation changed by "
            << b.calibration.rotation_change_deg << " deg (" << b.message << ", " << b.wall_s
            << " s)\n";
  return b;
}

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_calibrate");
  args.Option("dataset", "EuRoC-layout folder (IMU; cam0 features.csv or PNGs; landmarks.csv)", "", true)
      .Option("camchain", "Kalibr camchain: intrinsics and (camchain seed) T_cam_imu, timeshift", "", true)
      .Option("imu", "Kalibr imu.yaml (noise densities)", "", true)
      .Option("target", "Kalibr aprilgrid yaml: the board (and, with PNGs, the detector's target)", "")
      .Option("out", "calibration yaml to write (Kalibr camchain keys plus sigmas)", "", true)
      .Option("summary", "JSON summary to write (optional)", "")
      .Option("seed",
              "tdicp-filter | tdicp | filter | camchain: where the batch starts (tdicp-filter: "
              "TD-ICP's td and rotation, then the map filter from there)",
              "tdicp-filter")
      .Option("filter-config", "estimator options yaml for --seed filter", "")
      .Option("td-shift-ms", "add this shift to every camera stamp (injection tests)", "0")
      .Option("corner-sigma-px", "corner noise per axis [px]", "1")
      .Option("imu-noise-scale", "factor on the IMU white-noise densities", "1")
      .Option("robust-loss", "none | huber | cauchy", "huber")
      .Option("imu-model", "calibrated | scale-misalignment | scale-misalignment-size-effect",
              "calibrated")
      .Option("linear-solver", "sparse_normal_cholesky | sparse_schur (Ceres, SuiteSparse)",
              "sparse_normal_cholesky")
      .Option("imu-samples", "point | average: an IMU sample is the value at its stamp or its "
                             "period's mean", "point")
      .Option("motion", "discrete | spline: IMU states at the frames with preintegration, or a "
                        "continuous-time B-spline pose (Kalibr's model)", "discrete")
      .Option("knots-per-s", "motion spline: pose knots per second", "100")
      .Option("bias-knots-per-s", "motion spline: bias knots per second", "50")
      .Option("spline-order", "motion spline: order (degree + 1) of the splines, 4 or 6", "6")
      .Option("threads", "solver threads", "2")
      .Flag("fix-td", "hold td at the seed's value")
      .Flag("features", "use cam0/features.csv even when PNGs exist");
  if (const std::optional<int> code = args.ParseForMain(argc, argv)) return *code;

  bool has_T = false;
  const tdvio::CameraImuCalibration calib =
      tdvio::LoadKalibrCamchain(args.Get("camchain"), "cam0", &has_T);
  if (!has_T) {
    throw tdvio::InputError(args.Get("camchain") + ": key 'cam0/T_cam_imu': an initial guess is needed");
  }
  const tdvio::ImuNoise noise = tdvio::LoadKalibrImu(args.Get("imu"));
  tdvio::BatchCalibrationOptions options;
  options.corner_sigma_px = args.GetDouble("corner-sigma-px");
  options.imu_noise_scale = args.GetDouble("imu-noise-scale");
  options.threads = static_cast<int>(args.GetInt("threads"));
  options.estimate_td = !args.FlagSet("fix-td");
  options.robust_loss = args.GetChoice("robust-loss", tdvio::kBatchRobustLossChoices);
  options.linear_solver = args.GetChoice("linear-solver", tdvio::kBatchLinearSolverChoices);
  options.imu_samples = args.GetChoice("imu-samples", tdvio::kBatchImuSamplesChoices);
  options.imu_model = args.GetChoice("imu-model", tdvio::kBatchImuModelChoices);
  options.motion = args.GetChoice("motion", tdvio::kBatchMotionModelChoices);
  options.spline_knots_per_s = args.GetDouble("knots-per-s");
  options.spline_bias_knots_per_s = args.GetDouble("bias-knots-per-s");
  options.spline_order = static_cast<int>(args.GetInt("spline-order"));
  const std::string why = options.validate();
  if (!why.empty()) throw tdvio::InputError("options: " + why);
  // The outputs' folders before the work, so a path that cannot be made loses nothing.
  tdvio::csv::MakeParentDirectories(args.Get("out"));
  if (!args.Get("summary").empty()) tdvio::csv::MakeParentDirectories(args.Get("summary"));
  const std::string seed_kind = args.Get("seed");
  if (seed_kind != "tdicp-filter" && seed_kind != "tdicp" && seed_kind != "filter" &&
      seed_kind != "camchain") {
    throw tdvio::InputError("--seed: expected tdicp-filter, tdicp, filter or camchain, got '" +
                            seed_kind + "'");
  }

  tdvio::Dataset dataset = tdvio::ReadDataset(args.Get("dataset"));
  for (const std::string& m : dataset.report.messages) std::cerr << "warning: " << m << "\n";
  std::cout << "read " << dataset.imu.size() << " IMU samples, " << dataset.frames.size()
            << " frames, " << dataset.landmarks.size() << " board corners\n";
  if (!args.Get("target").empty()) {
    const tdvio::AprilGridTarget target = tdvio::LoadAprilGrid(args.Get("target"));
    dataset.landmarks = target.CornerLandmarks();
    if (dataset.has_images && !args.FlagSet("features")) {
      tdvio::ImageFrontend frontend(calib.intrinsics, target);
      int64_t refused = 0;
      for (tdvio::CameraFrame& f : dataset.frames) {
        std::string why_frame;
        if (!frontend.Process(&f, &why_frame)) ++refused;
      }
      std::cout << "AprilGrid front end on the images: " << refused << " frames without corners\n";
    }
  } else if (dataset.has_images && !dataset.has_features) {
    throw tdvio::InputError(args.Get("dataset") + ": images without features.csv need --target");
  }
  const double shift_s = args.GetDouble("td-shift-ms") * 1e-3;
  if (shift_s != 0.0) {
    tdvio::ShiftCameraStamps(&dataset, shift_s);
    std::cout << "injected a shift of " << shift_s * 1e3 << " ms into every camera stamp\n";
  }
  std::cout << "# effective options\n";
  std::cout << "seed: " << seed_kind << "\ncorner_sigma_px: " << options.corner_sigma_px
            << "\nimu_noise_scale: " << options.imu_noise_scale << "\nrobust_loss: "
            << tdvio::ChoiceName(tdvio::kBatchRobustLossChoices, options.robust_loss)
            << "\nimu_model: " << tdvio::ChoiceName(tdvio::kBatchImuModelChoices, options.imu_model)
            << "\nmotion: " << tdvio::ChoiceName(tdvio::kBatchMotionModelChoices, options.motion)
            << (options.motion == tdvio::BatchMotionModel::kSpline
                    ? "\nspline_order: " + std::to_string(options.spline_order) +
                          "\nspline_knots_per_s: " + std::to_string(options.spline_knots_per_s) +
                          "\nspline_bias_knots_per_s: " +
                          std::to_string(options.spline_bias_knots_per_s)
                    : std::string())
            << "\nestimate_td: " << options.estimate_td << "\n";

  const bool tdicp = seed_kind == "tdicp-filter" || seed_kind == "tdicp";
  std::optional<tdvio::TdIcpBootstrap> bootstrap;
  if (tdicp) bootstrap = TdIcpSeed(dataset, calib, noise);
  const tdvio::BatchSeed seed =
      seed_kind == "tdicp-filter" || seed_kind == "filter"
          ? FilterSeed(dataset, calib, noise, args.Get("filter-config"),
                       bootstrap ? &*bootstrap : nullptr)
          : tdvio::BatchSeedFromCamchain(bootstrap && bootstrap->ok ? bootstrap->seeded : calib);
  const tdvio::BatchCalibrationResult result = tdvio::CalibrateBatch(
      dataset, noise, seed, options, [](const std::string& s) { std::cout << s << std::endl; });
  tdvio::PrintBatchReport(std::cout, result);
  tdvio::WriteBatchCalibrationYaml(args.Get("out"), result);
  std::cout << "wrote " << args.Get("out") << "\n";
  if (!args.Get("summary").empty()) {
    tdvio::WriteBatchSummaryJson(args.Get("summary"), result);
    std::cout << "wrote " << args.Get("summary") << "\n";
  }
  return result.converged ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_calibrate", [&] { return Run(argc, argv); });
}
