// tdvio_tdicp: offline camera-IMU time offset and rotation by TD-ICP (Kelly & Sukhatme 2010)
// from the motion of a window of a dataset. Writes a Kalibr camchain (td, the estimated
// rotation, the input's translation; the file says so) and tdicp.json beside it. With
// --target-sensor wheel | pantilt the camera is calibrated against that encoder's CSV file.
// A thin program: everything it does is a library call.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/calib/tdicp_encoder.h"
#include "tdvio/calib/tdicp_output.h"
#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "core/cli_args.h"
#include "io/csv.h"
#include "math/so3.h"
#include "pipeline/board_detections.h"

int main(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_tdicp");
  args.Option("dataset", "EuRoC-layout dataset folder", "", true)
      .Option("camchain", "Kalibr camchain-imucam yaml: intrinsics, the initial T_cam_imu and "
                          "timeshift_cam_imu", "", true)
      .Option("imu", "Kalibr imu yaml (gyroscope_noise_density; needed with --target-sensor imu)", "")
      .Option("target", "Kalibr aprilgrid yaml: detect the corners in the PNGs (else "
                        "features.csv + landmarks.csv)", "")
      .Option("source", "board (corners + landmarks.csv) | tracks (feature tracks, any scene)", "board")
      .Option("target-sensor", "what the camera is calibrated against: imu | wheel (yaw "
                               "odometry) | pantilt; with an encoder the camchain's T_cam_imu "
                               "is the guess of R_cam_encoder", "imu")
      .Option("target-csv", "the encoder's file (t_ns,yaw_rad or t_ns,pan_rad,tilt_rad); "
                            "default: DATASET/mav0/wheel0/data.csv or mav0/pantilt0/data.csv", "")
      .Option("encoder-sigma-mrad", "wheel / pan-tilt angle noise [mrad]", "1")
      .Option("start-s", "window start after the first frame [s]", "0")
      .Option("duration-s", "window length [s] (0: to the end)", "0")
      .Option("max-delay-s", "largest |td| expected [s]", "0.2")
      .Option("min-rotation-deg", "least rotation of the camera in the window [deg] (default: "
                                  "the options' min_rotation_rad)")
      .Option("variant", "paper | interpolated", "interpolated")
      .Option("pixel-sigma-px", "corner / track noise per coordinate [px] (default: board "
                                "0.5, tracks 1.0)", "")
      .Option("refine-corners", "board source: refine td and the rotation over the corners, 1 | 0 "
                                "(a rotation-only maximum-likelihood fit; default: "
                                "board.refine_corners)", "")
      .Option("td-shift-ms", "add this shift to every camera timestamp (injection test)", "0")
      .Option("rotation-offset-deg", "rotate the input T_cam_imu by this angle about the "
                                     "axis (1, -1, 1)/sqrt(3) of the camera first (basin test)", "0")
      .Option("out", "output camchain yaml (tdicp.json is written beside it)", "", true);
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  return tdvio::GuardedMain(args.program(), [&] {
    const tdvio::TdIcpSensor sensor = args.GetChoice("target-sensor", tdvio::kTdIcpSensorChoices);
    const bool encoder = sensor != tdvio::TdIcpSensor::kImu;
    if (!encoder && args.Get("imu").empty()) {
      throw tdvio::InputError("--imu: needed with --target-sensor imu");
    }
    if (!encoder && !args.Get("target-csv").empty()) {
      throw tdvio::InputError("--target-csv: only with --target-sensor wheel or pantilt");
    }
    if (!encoder && args.Has("encoder-sigma-mrad")) {
      throw tdvio::InputError("--encoder-sigma-mrad: only with --target-sensor wheel or pantilt "
                              "(the gyro's noise comes from --imu)");
    }
    tdvio::TdIcpCalibrationOptions options;
    options.source = args.GetChoice("source", tdvio::kTdIcpSourceChoices);
    options.start_s = args.GetDouble("start-s");
    options.duration_s = args.GetDouble("duration-s");
    options.tdicp.max_delay_s = args.GetDouble("max-delay-s");
    if (args.Has("min-rotation-deg")) {
      options.min_rotation_rad = args.GetDouble("min-rotation-deg") * tdvio::kDegToRad;
    }
    if (!args.Get("pixel-sigma-px").empty()) {
      options.board.pixel_sigma_px = args.GetDouble("pixel-sigma-px");
      options.tracks.pixel_sigma_px = options.board.pixel_sigma_px;
    }
    if (!args.Get("refine-corners").empty()) {
      const std::string v = args.Get("refine-corners");
      if (v != "0" && v != "1") {
        throw tdvio::InputError("--refine-corners: expected 1 or 0, got '" + v + "'");
      }
      options.board.refine_corners = v == "1";
    }
    if (!tdvio::ParseTdIcpVariant(args.Get("variant"), &options.tdicp.variant)) {
      throw tdvio::InputError("--variant: expected paper or interpolated, got '" +
                              args.Get("variant") + "'");
    }
    const std::string why = options.validate();
    if (!why.empty()) throw tdvio::InputError("options: " + why);
    tdvio::PrintTdIcpOptions(std::cout, options);

    tdvio::CameraImuCalibration calib = tdvio::LoadKalibrCamchain(args.Get("camchain"));
    tdvio::TdIcpRunInfo info;
    info.dataset = args.Get("dataset");
    info.camchain = args.Get("camchain");
    info.imu = args.Get("imu");
    info.source = tdvio::TdIcpSourceName(options.source);
    info.target_sensor = args.Get("target-sensor");
    if (encoder) {
      info.target_csv = args.Get("target-csv").empty()
                            ? (std::filesystem::path(args.Get("dataset")) /
                               tdvio::DefaultEncoderCsv(sensor)).string()
                            : args.Get("target-csv");
    }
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

    // The output's folder before the work, so a path that cannot be made loses nothing.
    const std::filesystem::path out(args.Get("out"));
    tdvio::csv::MakeParentDirectories(out.string());
    const tdvio::TdIcpCalibration c =
        encoder ? tdvio::CalibrateTdIcpEncoder(dataset, sensor, info.target_csv,
                                               1e-3 * args.GetDouble("encoder-sigma-mrad"),
                                               calib, options)
                : tdvio::CalibrateTdIcp(dataset, calib,
                                        tdvio::LoadKalibrImu(args.Get("imu")).gyro_noise_density,
                                        options);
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
    tdvio::WriteTdIcpCamchain(out.string(), c, info.target_sensor);
    if (c.refinement.ran) {
      const tdvio::TdIcpCornerRefinement& r = c.refinement;
      std::cout << "corner refinement: ";
      if (r.ok) {
        std::cout << "td " << 1e3 * r.td_s << " ms (sigma " << 1e3 * r.td_sigma_s
                  << " ms; TD-ICP's " << 1e3 * r.tdicp_td_s << " ms), rotation moved "
                  << r.rotation_change_deg << " deg, " << r.corners << " corners of " << r.frames
                  << " frames, RMS " << r.rms_px << " px, " << r.outer_iterations
                  << " re-linearisations, wall " << r.wall_s << " s\n";
      } else {
        std::cout << r.message << "\n";
      }
    }
    std::cout << "td " << 1e3 * c.calib.td_s << " ms (sigma " << 1e3 * c.td_sigma_s
              << " ms), rotation changed by " << c.rotation_change_deg << " deg, "
              << c.result.iterations << " iterations, " << c.result.inliers << "/"
              << c.result.pairs << " inliers, residual " << c.result.residual_rms_rad * tdvio::kRadToDeg
              << " deg RMS, wall " << c.wall_s << " s (registration " << c.result.wall_s
              << " s)\nwrote " << out.string() << " and " << json.string() << "\n";
    return 0;
  });
}
