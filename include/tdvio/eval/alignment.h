// Alignment of an estimated trajectory to ground truth from matched positions:
// Umeyama (1991) SE(3) / Sim(3), and 4-DOF position + yaw (the unobservable directions of
// VIO: gravity fixes roll and pitch). The result maps estimate -> ground truth:
//   p_gt ~= scale * R * p_est + t,   q_gt ~= q(R) * q_est.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {
namespace eval {

enum class AlignmentType {
  kNone,    ///< identity
  kSe3,     ///< rotation + translation (Umeyama, scale fixed to 1)
  kSim3,    ///< rotation + translation + scale (Umeyama)
  kPosYaw,  ///< rotation about G's z axis + translation (4 DOF)
};

/// "none" | "se3" | "sim3" | "posyaw"; false for an unknown name.
bool ParseAlignmentType(const std::string& name, AlignmentType* type);
std::string AlignmentTypeName(AlignmentType type);

/// A similarity transform taking estimated positions to ground-truth ones.
struct Alignment {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d Apply(const Eigen::Vector3d& p_est) const { return scale * (R * p_est) + t; }
  Eigen::Quaterniond Apply(const Eigen::Quaterniond& q_est) const {
    return (Eigen::Quaterniond(R) * q_est).normalized();
  }
};

/// Least-squares alignment of matched points (p_est[i] <-> p_gt[i]):
/// min sum |p_gt - (s R p_est + t)|^2 over the chosen DOF.
/// Throws InputError when the sizes differ or the points are too few / degenerate for the
/// type (SE3/Sim3: >= 3 points not all collinear; PosYaw: >= 2 points not all on one
/// vertical line; Sim3 also needs non-coincident points).
Alignment AlignPositions(const std::vector<Eigen::Vector3d>& p_est,
                         const std::vector<Eigen::Vector3d>& p_gt, AlignmentType type);

/// Umeyama SE(3) (scale = 1) / Sim(3).
Alignment AlignUmeyama(const std::vector<Eigen::Vector3d>& p_est,
                       const std::vector<Eigen::Vector3d>& p_gt, bool with_scale);

/// Yaw about z + translation, closed form (atan2 of the centred xy cross/dot sums).
Alignment AlignPositionYaw(const std::vector<Eigen::Vector3d>& p_est,
                           const std::vector<Eigen::Vector3d>& p_gt);

}  // namespace eval
}  // namespace tdvio
