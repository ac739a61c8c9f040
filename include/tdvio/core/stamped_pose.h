// A timestamped pose of the IMU (or any body) in a world frame, as read from / written to
// TUM trajectory files (tdvio/io/tum.h) and compared by tdvio/eval/trajectory_error.h.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {

struct StampedPose {
  int64_t t_ns = 0;
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();             ///< origin of I in G [m].
  Eigen::Quaterniond q_G_I = Eigen::Quaterniond::Identity();   ///< Hamilton, rotates I -> G.
};

using Trajectory = std::vector<StampedPose>;

}  // namespace tdvio
