// Camera frame generation (docs/math/simulator.md, "Camera"): true capture times in IMU
// time first, then stamps t_cam = capture - td(capture) (+ jitter); landmarks projected with
// the true T_C_I through CameraModel::Project; visibility = in front (depth >= min_depth_m)
// and inside the image (border_px) and inside the undistortable field of view; pixel noise;
// spawned feature tracks of limited length (feature id = landmark id).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tdvio/core/types.h"
#include "sim/sim_config.h"
#include "sim/trajectory.h"

namespace tdvio {
namespace sim {

struct CameraSimOutput {
  std::vector<CameraFrame> frames;
  std::vector<double> frame_td_s;       ///< true td of each frame
  std::vector<double> frame_capture_s;  ///< true capture time (trajectory time) of each frame
  std::vector<Landmark> landmarks;      ///< fixed and spawned, in `landmark_frame`
  std::string landmark_frame = "world";
  Eigen::Isometry3d T_G_B = Eigen::Isometry3d::Identity();
};

/// Throws InputError if the stamps come out not strictly increasing.
CameraSimOutput SimulateCamera(const Trajectory& trajectory, const SimulationConfig& config,
                               uint64_t seed);

}  // namespace sim
}  // namespace tdvio
