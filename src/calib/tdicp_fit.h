// The alignment step of TD-ICP (Kelly & Sukhatme 2010, sec. 5.2, eq. 15-20): the rotations
// rho_w^D0 (R_D0_W) and rho_D^S (R_S_D) that minimise the total least squares cost of eq. 15
// under the constraints of eq. 18, solved as eq. 19 does: Gauss-Newton (Ceres, autodiff for
// the Jacobian of eq. 20) on the constraint residuals weighted by the effective covariance
// M_i = P_D + H_i P_S H_i^T, with M_i evaluated at the current estimate inside the cost (the
// fixed point of the paper's "iterated nonlinear total least squares", reached in one solve;
// weights held per pass made the cost depend on a direction a one-axis target does not
// observe, along which the fit then drifted ~2 deg per TD-ICP iteration). Optionally a gyro bias correction of the
// target curve (through its d_delta_d_bg). Derivation: docs/math/tdicp.md ("The fit").
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {

/// One correspondence {i, f(i)}.
struct TdIcpPair {
  Eigen::Quaterniond q_W_S = Eigen::Quaterniond::Identity();   ///< source point
  Eigen::Matrix3d cov_S_rad2 = Eigen::Matrix3d::Identity();    ///< its right perturbation
  Eigen::Quaterniond q_D0_D = Eigen::Quaterniond::Identity();  ///< matched target point
  Eigen::Matrix3d cov_D_rad2 = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d d_delta_d_bg = Eigen::Matrix3d::Zero();
  /// The target's body rate at the matched point [rad/s]: a shift dtau of tau moves the
  /// matched point to R_D0_D(t - dtau) = R_D0_D Exp(-rate dtau) (the joint refinement).
  Eigen::Vector3d rate_D_rad_s = Eigen::Vector3d::Zero();
};

/// Residual of eq. 18 as a rotation: r = 4 MRP(R_pred^T R_meas) (eq. 13, 4 sigma ~ the
/// rotation vector), R_pred = C(rho_w) R_W_S C(rho_sd),
/// R_meas = R_D0_D Exp(d_delta_d_bg dbg - rate_D dtau) (dtau: a shift of tau, nullptr = 0).
template <typename T>
Eigen::Matrix<T, 3, 1> TdIcpPairResidual(const TdIcpPair& pair, const T* rho_w, const T* rho_sd,
                                         const T* dbg, const T* dtau = nullptr);

struct TdIcpFit {
  bool ok = false;
  Eigen::Quaterniond q_D0_W = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q_S_D = Eigen::Quaterniond::Identity();
  Eigen::Vector3d dbg_rad_s = Eigen::Vector3d::Zero();
  /// Covariance of R_S_D's right perturbation [rad^2] (ceres::Covariance; zero if it failed).
  Eigen::Matrix3d rot_cov_S_D_rad2 = Eigen::Matrix3d::Zero();
  /// With estimate_dtau: the shift of tau and its variance (from the same covariance).
  double dtau_s = 0;
  double dtau_var_s2 = 0;
};

/// The fit from the given start. estimate_bias: dbg free (else held at its start);
/// estimate_dtau: a common shift of the pairs' time along the target curve estimated
/// jointly (the joint refinement of tdicp.h), else none.
TdIcpFit FitTdIcpRotations(const std::vector<TdIcpPair>& pairs, const Eigen::Quaterniond& q_D0_W,
                           const Eigen::Quaterniond& q_S_D, const Eigen::Vector3d& dbg_rad_s,
                           bool estimate_bias, int max_iterations, bool estimate_dtau = false);

/// The effective covariance M_i of the residual (eq. 19) at R_S_D.
Eigen::Matrix3d EffectiveCovariance(const TdIcpPair& pair, const Eigen::Quaterniond& q_S_D);

}  // namespace tdvio
