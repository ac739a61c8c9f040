// Modified Rodrigues parameters (MRPs) as used by Kelly & Sukhatme 2010 (TD-ICP),
// sec. 3, eq. 3-7 and the kinematics eq. 11. Derivations: docs/math/mrp.md.
//
// Convention: an MRP rho encodes the same rotation as the Hamilton quaternion
// q = [q0, q] (Eigen) with rho = q / (1 + q0) (eq. 3) = u tan(theta/4) (eq. 4), and
// C(rho) is the active rotation matrix of that quaternion (C(rho) = q.toRotationMatrix()).
// With this convention eq. 6 holds as printed: C(rho) C(zeta) = C(rho . zeta), and eq. 11
// gives the rate of rho for R' = R [w x], i.e. w is the body rate expressed in the rotated
// (target/IMU) frame, as in Kelly & Sukhatme (omega^I).
//
// Each rotation has two MRPs, rho and its shadow -rho / |rho|^2. Functions returning an MRP
// return the one with |rho| <= 1 (rotation angle <= pi) unless noted.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {
namespace mrp {

/// Eq. 3: rho = q_vec / (1 + q0), using -q when q0 < 0 so that |rho| <= 1. Normalises q.
Eigen::Vector3d FromQuaternion(const Eigen::Quaterniond& q);

/// Inverse of eq. 3: q0 = (1 - |rho|^2) / (1 + |rho|^2), q_vec = 2 rho / (1 + |rho|^2).
Eigen::Quaterniond ToQuaternion(const Eigen::Vector3d& rho);

/// C(rho) = I + (8 [rho x]^2 + 4 (1 - |rho|^2) [rho x]) / (1 + |rho|^2)^2.
Eigen::Matrix3d ToRotationMatrix(const Eigen::Vector3d& rho);

/// MRP (|rho| <= 1) of a rotation matrix (through the quaternion).
Eigen::Vector3d FromRotationMatrix(const Eigen::Matrix3d& R);

/// The shadow set -rho / |rho|^2: the same rotation, the other way round. rho must be
/// non-zero (the shadow of the identity is at infinity); returns +inf components for 0.
Eigen::Vector3d Shadow(const Eigen::Vector3d& rho);

/// rho if |rho| <= 1, else its shadow (the switching rule used while integrating eq. 11).
Eigen::Vector3d Canonical(const Eigen::Vector3d& rho);

/// Eq. 7: C^T(rho) = C(-rho).
inline Eigen::Vector3d Inverse(const Eigen::Vector3d& rho) { return -rho; }

/// Eq. 6: rho . zeta, rotation by zeta then by rho: C(rho) C(zeta) = C(rho . zeta).
/// Near the singular denominator (a composed rotation of 2 pi in this set) the shadow of
/// zeta is used instead. The result is canonical (|.| <= 1).
Eigen::Vector3d Compose(const Eigen::Vector3d& rho, const Eigen::Vector3d& zeta);

/// Eq. 11 matrix: B(rho) = 1/4 ((1 - |rho|^2) I + 2 [rho x] + 2 rho rho^T), rho' = B w.
Eigen::Matrix3d KinematicsMatrix(const Eigen::Vector3d& rho);

/// Eq. 11: rate of rho for body rate w (rad/s, in the rotated frame).
Eigen::Vector3d Rate(const Eigen::Vector3d& rho, const Eigen::Vector3d& w_rad_s);

}  // namespace mrp
}  // namespace tdvio
