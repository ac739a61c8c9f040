// Fixed landmark layouts of the simulator: points on the walls of a box room (in G), or
// the corners of an AprilGrid-like board (in B, id = 4 * tag + corner, layout of
// tdvio::AprilGridTarget::Corner), with the board pose T_G_B.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tdvio/core/types.h"
#include "tdvio/frontend/aprilgrid_target.h"
#include "sim/random.h"
#include "sim/sim_config.h"

namespace tdvio {
namespace sim {

struct FixedLandmarks {
  std::vector<Landmark> landmarks;  ///< in G ("world") or B ("board")
  std::string frame = "world";
  Eigen::Isometry3d T_G_B = Eigen::Isometry3d::Identity();
};

/// Board pose: upright facing -x_G at board_center_G_m (x_B = -y_G, y_B = +z_G, z_B = -x_G,
/// so the camera looking along +x_G sees x right and y up), rotated about its centre by
/// Rz(yaw) Ry(pitch) Rx(roll) of board_tilt_ypr_deg.
Eigen::Isometry3d BoardPose(const LandmarkConfig& config);

/// The board of a 'board' layout as a Kalibr AprilGrid (tag_rows, tag_cols, tag_size_m,
/// tag_spacing): its CornerLandmarks() are the board layout's landmarks.
AprilGridTarget BoardTarget(const LandmarkConfig& config);

/// Walls: wall_landmarks points uniform over the four walls' area (not floor or ceiling),
/// ids 0..N-1, drawn from `rng`. Board: all corners. None: empty.
FixedLandmarks MakeFixedLandmarks(const LandmarkConfig& config, SimRng* rng);

}  // namespace sim
}  // namespace tdvio
