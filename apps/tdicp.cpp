// tdvio_tdicp: offline camera-IMU time offset and rotation by TD-ICP (Kelly & Sukhatme 2010)
// from the motion of a window of a dataset. Writes a Kalibr camchain (td, the estimated
// rotation, the input's translation; the file says so) and tdicp.json beside it.
// A thin program: everything it does is a library call.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/calib/tdicp_output.h"
#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "core/cli_args.h"
#include "math/so3.h"
#include "pipeline/board_detections.h"

int main(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_tdicp");
  args.Option("dataset", "EuRoC-layout dataset folder", "", true)
      .Option("camchain", "Kalibr camchain-imucam yaml: intrinsics, the initial T_cam_imu and "
                          "timeshift_cam_imu", "", true)
      .Option("imu", "Kalibr imu yaml (gyroscope_noise_density)", "", true)
      .Option("target", "Kalibr aprilgrid yaml: detect the corners in the PNGs (else "
                        "features.csv + landmarks.csv)", "")
      .Option("source", "board (corners + landmarks.csv) | tracks (feature tracks, any scene)", "board")
      .Option("start-s", "window start after the first frame [s]", "0")
      .Option("duration-s", "window length [s] (0: to the end)", "0")
      .Option("max-delay-s", "largest |td| expected [s]", "0.2")
      .Option("variant", "paper | interpolated", "interpolated")
      .Option("pixel-sigma-px", "corner / track noise per coordinate [px] (default: board "
                                "0.5, tracks 1.0)", "")
      .Option("td-shift-ms", "add this shift to every camera timestamp (injection test)", "0")
      .Option("rotation-offset-deg", "rotate the input T_cam_imu by this angle about the "
                                     "axis (1, -1, 1)/sqrt(3) of the camera first (basin test)", "0")
      .Option("out", "output camchain yaml (tdicp.json is written beside it)", "", true);
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  return tdvio::GuardedMain(args.program(), [&] {
    tdvio::TdIcpCalibrationOptions options;
    options.source = args.GetChoice("source", tdvio::kTdIcpSourceChoices);
    options.start_s = args.GetDouble("start-s");
    options.duration_s = args.GetDouble("duration-s");
    options.tdicp.max_delay_s = args.GetDouble("max-delay-s");
    if (!args.Get("pixel-sigma-px").empty()) {
      options.board.pixel_sigma_px = args.GetDouble("pixel-sigma-px");
      options.tracks.pixel_sigma_px = options.board.pixel_sigma_px;
    }
    if (!tdvio::ParseTdIcpVariant(args.Get("variant"), &options.tdicp.variant)) {
      throw tdvio::InputError("--variant: expected paper or interpolated, got '" +
                              args.Get("variant") + "'");
    }
    const std::string why = options.validate();
    if (!why.empty()) throw tdvio::InputError("options: " + why);
    tdvio::PrintTdIcpOptions(std::cout, options);

    tdvio::CameraImuCalibration calib = tdvio::LoadKalibrCamchain(args.Get("camchain"));
    const tdvio::ImuNoise noise = tdvio::LoadKalibrImu(args.Get("imu"));
    tdvio::TdIcpRunInfo info;
    info.dataset = args.Get("dataset");
    info.camchain = args.Get("camchain");
    info.imu = args.Get("imu");
    info.source = tdvio::TdIcpSourceName(options.source);
    info.rotation_offset_deg = args.GetDouble("rotation-offset-deg");
    // On the camera side, as data/euroc_imu_april/initial-camchain-imucam.yaml is made.
    calib.q_C_I = tdvio::so3::ExpQuat(Eigen::Vector3d(1, -1, 1).normalized() *
                                      info.rotation_offset_deg * tdvio::kDegToRad) * calib.q_C_I;
    tdvio::Dataset dataset = tdvio::ReadDataset(args.Get("dataset"));
    if (!args.Get("target").empty()) {
      tdvio::DetectBoardCorners(&dataset, calib.intrinsics, tdvio::LoadAprilGrid(args.Get("target")));
    }
    info.injected_shift_s = 1e-3 * args.GetDouble("td-shift-ms");
    if (info.injected_shift_s != 0.0) tdvio::ShiftCameraStamps(&dataset, info.injected_shift_s);

    const tdvio::TdIcpCalibration c =
        tdvio::CalibrateTdIcp(dataset, calib, noise.gyro_noise_density, options);
    const std::filesystem::path out(args.Get("out"));
    if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
    const std::filesystem::path json = out.parent_path() / "tdicp.json";
    {
      std::ofstream f(json);
      if (!f) throw tdvio::InputError("cannot write " + json.string());
      tdvio::WriteTdIcpJson(f, info, options, c);
    }
    if (!c.ok) {
      std::cerr << "tdvio_tdicp: no answer: " << c.message << " (" << json.string() << ")\n";
      return 3;
    }
    tdvio::WriteTdIcpCamchain(out.string(), c);
    std::cout << "td " << 1e3 * c.calib.td_s << " ms (sigma " << 1e3 * c.result.td_sigma_s
              << " ms), rotation changed by " << c.rotation_change_deg << " deg, "
              << c.result.iterations << " iterations, " << c.result.inliers << "/"
              << c.result.pairs << " inliers, residual " << c.result.residual_rms_rad * tdvio::kRadToDeg
              << " deg RMS, wall " << c.wall_s << " s (registration " << c.result.wall_s
              << " s)\nwrote " << out.string() << " and " << json.string() << "\n";
    return 0;
  });
}
