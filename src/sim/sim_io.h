// Writing a simulated run to disk in the dataset layout of docs/DESIGN.md, plus its truth:
//   DIR/mav0/...               via tdvio::WriteDataset (imu, frames, features, groundtruth)
//   DIR/landmarks.csv          (G or B frame: see truth.yaml landmark_frame)
//   DIR/truth.yaml             timeshift_cam_imu, T_cam_imu (4x4), intrinsics, biases,
//                              noise, landmark_frame, T_G_B, td model, frame_td_s, t0_ns
//   DIR/camera-intrinsics.yaml Kalibr cam0 (no extrinsics)
//   DIR/camchain-imucam.yaml   Kalibr cam0 with the TRUE T_cam_imu and timeshift_cam_imu
//   DIR/imu.yaml               Kalibr IMU noise
//   DIR/mav0/wheel0/data.csv   (config.encoder: wheel) t_ns,yaw_rad, or
//   DIR/mav0/pantilt0/data.csv (pantilt) t_ns,pan_rad,tilt_rad; truth.yaml "encoder" then
//                              has its kind, file, sigma, clock offset td_s,
//                              timeshift_cam_encoder and T_cam_encoder (rotation only)
#pragma once

#include <string>

#include "sim/simulator.h"

namespace tdvio {
namespace sim {

/// Writes everything above; creates DIR. Throws InputError when a file cannot be written.
void WriteSimulatedRun(const std::string& dir, const SimulatedRun& run);

/// truth.yaml as text (numbers in shortest round-trip form).
std::string TruthToYaml(const SimTruth& truth);

/// Reads a truth.yaml written by WriteSimulatedRun. Throws InputError naming file and key.
SimTruth ReadTruthYaml(const std::string& path);

}  // namespace sim
}  // namespace tdvio
