// The initial node states of the batch calibration (docs/math/batch_calibration.md,
// "Seeding"): from a seed trajectory (interpolated at the node times), else from a PnP of
// every frame through the seed's T_C_I; gravity in B from the seed or from the mean
// specific force rotated into B.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tdvio/calib/batch_calibration.h"
#include "calib/batch_residuals.h"
#include "camera/camera_model.h"

namespace tdvio {
namespace calib {

/// A frame's corners matched to the board.
struct BoardFrame {
  int64_t t_cam_ns = 0;
  std::vector<Eigen::Vector3d> p_B;
  std::vector<Eigen::Vector2d> uv_px;
};

/// The camera pose T_B_C of a frame by PnP (IPPE on the undistorted corners, then a
/// Levenberg-Marquardt refinement). False when it fails.
bool BoardPoseFromCorners(const CameraModel& camera, const BoardFrame& frame,
                          Eigen::Isometry3d* T_B_C);

/// The state of `trajectory` (sorted, non-empty) at t_ns: rotation by slerp, the rest
/// linearly; clamped at the ends.
NodeState InterpolateSeed(const std::vector<BatchSeedState>& trajectory, int64_t t_ns);

/// Node states at `node_t_ns` (one per frame of `frames`): from seed.trajectory when it
/// is not empty, else by PnP through seed.calib.T_C_I() (a frame whose PnP fails takes
/// its neighbour's pose; *pnp_failures counts them). Velocities of PnP poses by central
/// differences, biases 0.
std::vector<NodeState> InitialNodes(const CameraModel& camera, const BatchSeed& seed,
                                    const std::vector<BoardFrame>& frames,
                                    const std::vector<int64_t>& node_t_ns,
                                    int* pnp_failures);

/// Gravity in B from the nodes: -mean(R_B_I f) with f the specific force at the node
/// times (the mean acceleration of a bounded motion is ~0), scaled to gravity_mps2.
Eigen::Vector3d GravityFromSpecificForce(const std::vector<ImuSample>& imu,
                                         const std::vector<NodeState>& nodes,
                                         const std::vector<int64_t>& node_t_ns,
                                         double gravity_mps2);

}  // namespace calib
}  // namespace tdvio
