// Quaternion helpers: Hamilton orientation integration with a gyro rate that varies
// linearly over a step (the Hamilton equivalent of Li & Mourikis 2014, eq. 14), and
// conversion to/from the JPL quaternions used in the papers. Derivation:
// docs/math/quaternion.md.
//
// Conventions (docs/DESIGN.md): Eigen, Hamilton, q_G_I rotates vectors I -> G and evolves as
//   d/dt q_G_I = 1/2 q_G_I (x) [0, w_I]           (w_I: body rate of I wrt G, in I).
// Li & Mourikis write the same motion with the JPL quaternion ^I_G q (rotates G -> I):
//   d/dt ^I_G q = 1/2 Omega(w_I) ^I_G q            (eq. 7, 13, 14).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {
namespace quat {

/// Rotation vector of one step with w(t) = w0 + (w1 - w0) t / dt on [0, dt], by the
/// 4th-order Magnus expansion ("zeroth order + commutator"):
///   theta = (w0 + w1) dt / 2 + (w0 x w1) dt^2 / 12,
/// so that R(t+dt) = R(t) Exp(theta). Exact for a fixed rotation axis; otherwise the
/// first neglected Magnus term is a triple commutator, O(dt^3 |w|^2 |w1 - w0|) per step
/// (< 1e-8 rad per 5 ms step at |w| ~ 6 rad/s and ~50 rad/s^2; tests/math/quaternion_test).
Eigen::Vector3d LinearGyroRotationVector(const Eigen::Vector3d& w0_rad_s,
                                         const Eigen::Vector3d& w1_rad_s, double dt_s);

/// One step of q_G_I with the gyro rate varying linearly from w0 (at t) to w1 (at t+dt):
/// q(t+dt) = q(t) (x) ExpQuat(LinearGyroRotationVector(w0, w1, dt)), normalised.
Eigen::Quaterniond IntegrateLinearGyro(const Eigen::Quaterniond& q_G_I,
                                       const Eigen::Vector3d& w0_rad_s,
                                       const Eigen::Vector3d& w1_rad_s, double dt_s);

/// The same step by classic RK4 of q' = 1/2 q (x) [0, w(t)] with `substeps` equal
/// sub-steps (>= 1), normalised at the end. Used as an independent reference.
Eigen::Quaterniond IntegrateLinearGyroRk4(const Eigen::Quaterniond& q_G_I,
                                          const Eigen::Vector3d& w0_rad_s,
                                          const Eigen::Vector3d& w1_rad_s, double dt_s,
                                          int substeps = 1);

/// JPL quaternion as stored by Li & Mourikis / Trawny & Roumeliotis: [qx, qy, qz, q4]
/// (vector first, scalar last), with C(q) = (2 q4^2 - 1) I - 2 q4 [q x] + 2 q q^T.
using JplQuaternion = Eigen::Vector4d;

/// JPL ^A_B q (C(q) maps B coordinates to A) -> Hamilton q_B_A (maps A coordinates to B).
/// The components are unchanged: the Hamilton quaternion with the same components has
/// R = C(q)^T. So JPL ^I_G q (rotates G -> I) becomes Hamilton q_G_I (rotates I -> G),
/// i.e. the frame indices stay in the same places, ^I_G q_jpl == q_G_I_hamilton.
Eigen::Quaterniond JplToHamilton(const JplQuaternion& q_jpl);

/// Inverse of JplToHamilton (Hamilton q_G_I -> JPL ^I_G q), same components.
JplQuaternion HamiltonToJpl(const Eigen::Quaterniond& q_hamilton);

/// JPL rotation matrix C(q) (Trawny & Roumeliotis 2005, eq. 78), for tests and checks.
Eigen::Matrix3d JplToRotationMatrix(const JplQuaternion& q_jpl);

/// JPL product p (x) q (Trawny & Roumeliotis eq. 8), with C(p (x) q) = C(p) C(q).
JplQuaternion JplMultiply(const JplQuaternion& p, const JplQuaternion& q);

/// Li & Mourikis eq. 13, Omega(w) in JPL form [[-[w x], w], [-w^T, 0]] (see
/// docs/math/quaternion.md for the sign; the markdown copy of the paper lost the minus).
Eigen::Matrix4d JplOmega(const Eigen::Vector3d& w_rad_s);

}  // namespace quat
}  // namespace tdvio
