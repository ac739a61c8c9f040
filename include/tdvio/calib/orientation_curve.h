// Orientation curves of TD-ICP (Kelly & Sukhatme 2010, sec. 4): a sensor's orientation at
// each of its stamps, as MRP points (eq. 3) with covariance. Derivation: docs/math/tdicp.md.
//
//  - source curve (camera, frame S, against the world / board W): rho = MRP of R_W_S;
//  - target curve (IMU, frame D, against its first sample D0): rho = MRP of R_D0_D.
// The covariance is that of the right perturbation in radians: R_true = R(rho) Exp(delta),
// delta ~ N(0, cov_rad2). A target point also carries d_delta_d_bg, the Jacobian of its
// right perturbation with respect to the gyro bias used to integrate it (zero for a source
// point), so that the fit can estimate the bias (docs/math/tdicp.md, "Gyro bias").
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace tdvio {

struct OrientationSample {
  int64_t t_ns = 0;                                      ///< the sensor's own stamp
  Eigen::Vector3d rho = Eigen::Vector3d::Zero();         ///< MRP (|rho| <= 1)
  Eigen::Matrix3d cov_rad2 = Eigen::Matrix3d::Identity() * 1e-6;
  Eigen::Matrix3d d_delta_d_bg = Eigen::Matrix3d::Zero();  ///< target curves only [s]
};

/// Strictly increasing t_ns.
using OrientationCurve = std::vector<OrientationSample>;

}  // namespace tdvio
