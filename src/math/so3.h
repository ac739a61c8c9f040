// SO(3) on Eigen, Hamilton convention. R = Exp(phi) rotates vectors by angle |phi| about
// phi/|phi| (active). Derivations and conventions: docs/math/so3.md.
//
// Right Jacobian Jr(phi): Exp(phi + dphi) ~= Exp(phi) * Exp(Jr(phi) dphi).
// Left Jacobian  Jl(phi): Exp(phi + dphi) ~= Exp(Jl(phi) dphi) * Exp(phi);  Jl(phi) = Jr(-phi).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {
namespace so3 {

/// [v]x such that Skew(a) * b = a.cross(b).
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

/// Rodrigues' formula, accurate near zero (Taylor series below 1e-6 rad).
Eigen::Matrix3d Exp(const Eigen::Vector3d& phi_rad);
Eigen::Quaterniond ExpQuat(const Eigen::Vector3d& phi_rad);

/// Inverse of Exp with |result| in [0, pi]; well defined near zero and near pi.
Eigen::Vector3d Log(const Eigen::Matrix3d& R);
Eigen::Vector3d LogQuat(const Eigen::Quaterniond& q);

Eigen::Matrix3d RightJacobian(const Eigen::Vector3d& phi_rad);
Eigen::Matrix3d RightJacobianInverse(const Eigen::Vector3d& phi_rad);
Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& phi_rad);
Eigen::Matrix3d LeftJacobianInverse(const Eigen::Vector3d& phi_rad);

/// Projects a nearly orthonormal matrix onto SO(3) (SVD).
Eigen::Matrix3d Orthonormalize(const Eigen::Matrix3d& R);

}  // namespace so3
}  // namespace tdvio
