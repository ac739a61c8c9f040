// tdvio_eval: ATE (SE3 / Sim3 / position-yaw aligned) and RPE of a TUM trajectory against
// EuRoC (a dataset folder) or TUM ground truth, and td / extrinsic error of a calibration
// against a truth.yaml (or a reference camchain). Prints a table; writes JSON with --out.
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/eval/calibration_error.h"
#include "tdvio/eval/trajectory_error.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "tdvio/io/true_calibration.h"
#include "tdvio/io/tum.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "io/json_writer.h"

namespace {


tdvio::Trajectory LoadGroundTruth(const std::string& path) {
  if (tdvio::csv::IsDirectory(path)) {
    tdvio::DatasetReadOptions o;
    o.read_features = false;
    o.read_landmarks = false;
    const tdvio::Dataset ds = tdvio::ReadDataset(path, o);
    tdvio::Trajectory t;
    for (const auto& g : ds.groundtruth) t.push_back({g.t_ns, g.p_G_I, g.q_G_I});
    if (t.empty()) throw tdvio::InputError(path + ": no ground truth in the dataset");
    return t;
  }
  return tdvio::ReadTumTrajectory(path);
}

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_eval");
  args.Option("estimate", "estimated trajectory (TUM)", "")
      .Option("groundtruth", "EuRoC dataset folder or TUM file", "")
      .Option("align", "se3 | sim3 | posyaw | none", "se3")
      .Option("max-dt-ms", "association tolerance [ms]", "10")
      .Option("rpe-delta-s", "RPE time delta [s]", "1")
      .Option("calibration", "estimated calibration (Kalibr camchain)", "")
      .Option("truth", "truth.yaml of a simulated run, or a reference Kalibr camchain", "")
      .Option("out", "JSON output file", "");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  // JSON is built in memory and written only when every part succeeded.
  std::ostringstream json_text;
  std::unique_ptr<tdvio::JsonWriter> json;
  if (!args.Get("out").empty()) {
    json = std::make_unique<tdvio::JsonWriter>(&json_text);
    json->BeginObject();
  }
  bool did_something = false;
  std::cout << std::fixed;
  if (!args.Get("estimate").empty() && !args.Get("groundtruth").empty()) {
    did_something = true;
    tdvio::eval::TrajectoryErrorOptions o;
    if (!tdvio::eval::ParseAlignmentType(args.Get("align"), &o.alignment)) {
      throw tdvio::InputError("--align: expected se3, sim3, posyaw or none, got '" +
                              args.Get("align") + "'");
    }
    o.max_time_diff_ns = tdvio::SecondsToNs(args.GetDouble("max-dt-ms") * 1e-3);
    o.rpe_delta_ns = tdvio::SecondsToNs(args.GetDouble("rpe-delta-s"));
    const std::string v = o.validate();
    if (!v.empty()) throw tdvio::InputError("evaluation options: " + v);
    const tdvio::Trajectory est = tdvio::ReadTumTrajectory(args.Get("estimate"));
    const tdvio::Trajectory gt = LoadGroundTruth(args.Get("groundtruth"));
    const auto ate = tdvio::eval::ComputeAte(est, gt, o);
    const auto rpe = tdvio::eval::ComputeRpe(est, gt, o);
    std::cout << std::setprecision(4) << "ATE (" << args.Get("align") << ", " << ate.num_matched
              << " poses): " << ate.trans_rmse_m << " m, " << tdvio::kRadToDeg * ate.rot_rmse_rad
              << " deg\n";
    std::cout << "RPE (" << args.Get("rpe-delta-s") << " s, " << rpe.num_pairs
              << " pairs): " << rpe.trans_rmse_m << " m, " << tdvio::kRadToDeg * rpe.rot_rmse_rad
              << " deg\n";
    if (json) {
      json->String("alignment", args.Get("align"));
      json->BeginObject("ate").Integer("matched", static_cast<long long>(ate.num_matched));
      json->Number("trans_rmse_m", ate.trans_rmse_m)
          .Number("rot_rmse_deg", tdvio::kRadToDeg * ate.rot_rmse_rad)
          .EndObject();
      json->BeginObject("rpe").Integer("pairs", static_cast<long long>(rpe.num_pairs));
      json->Number("delta_s", args.GetDouble("rpe-delta-s"))
          .Number("trans_rmse_m", rpe.trans_rmse_m)
          .Number("rot_rmse_deg", tdvio::kRadToDeg * rpe.rot_rmse_rad)
          .EndObject();
    }
  }
  if (!args.Get("calibration").empty() && !args.Get("truth").empty()) {
    did_something = true;
    const tdvio::CameraImuCalibration est = tdvio::LoadKalibrCamchain(args.Get("calibration"));
    const tdvio::CameraImuCalibration truth = tdvio::LoadTrueCalibration(args.Get("truth"));
    const auto e = tdvio::eval::CompareCalibration(est, truth);
    std::cout << std::setprecision(4) << "td error: " << 1e3 * e.td_error_s << " ms\n"
              << "T_cam_imu rotation error: " << tdvio::kRadToDeg * e.rotation_error_rad << " deg\n"
              << "T_cam_imu translation error: " << 1e3 * e.translation_error_m.norm()
              << " mm (" << 1e3 * e.translation_error_m.transpose() << ")\n";
    if (json) {
      json->Number("td_error_ms", 1e3 * e.td_error_s)
          .Number("rot_error_deg", tdvio::kRadToDeg * e.rotation_error_rad)
          .Number("trans_error_mm", 1e3 * e.translation_error_m.norm());
    }
  }
  if (!did_something) {
    std::cerr << "tdvio_eval: give --estimate and --groundtruth, and/or --calibration and "
                 "--truth\n"
              << args.Usage();
    return 2;
  }
  if (json) {
    json->EndObject();
    std::ofstream f(args.Get("out"));
    f << json_text.str();
    if (!f) throw tdvio::InputError(args.Get("out") + ": cannot write");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_eval", [&] { return Run(argc, argv); });
}
