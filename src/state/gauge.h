// The 4-dof gauge of visual-inertial odometry: a global translation and a rotation about
// gravity (G's z axis) leave every image and every IMU reading unchanged, so the linearised
// system must not gain information along these directions (Hesch et al., IEEE T-RO 2014;
// docs/math/msckf.md, "Observability-constrained Jacobians" and "Re-anchoring the first
// estimates").
#pragma once

#include <vector>

#include <Eigen/Core>

#include "state/variable.h"

namespace tdvio {

class ImuState;

/// The rows of N (columns: translation x, y, z, yaw) for one IMU-pose error [dθ, dp] (a
/// clone, or the pose part of the IMU state) at position p_G_I:
///   dθ = ε e_z,  dp = t + ε e_z x p_G_I.
Eigen::Matrix<double, 6, 4> PoseGaugeRows(const Eigen::Vector3d& p_G_I);

/// The rows of N for the 15-dim IMU error (ImuState layout) at p_G_I, v_G_I: the pose rows
/// above, dv = ε e_z x v_G_I, biases 0.
Eigen::Matrix<double, 15, 4> ImuGaugeRows(const Eigen::Vector3d& p_G_I,
                                          const Eigen::Vector3d& v_G_I);

/// The rows of N for a landmark position error dp_G_f at p_G_f: dp_f = t + ε e_z x p_G_f.
Eigen::Matrix<double, 3, 4> LandmarkGaugeRows(const Eigen::Vector3d& p_G_f);

/// The gauge N (rows: the error components of `vars`, in that order; columns: translation
/// x, y, z and yaw) at the variables' FIRST estimates, in the left-perturbation error
/// convention of docs/math/error_state.md:
///   IMU state:  dθ = ε e_z,  dp = t + ε e_z x p_fej,  dv = ε e_z x v_fej,  biases 0;
///   clone:      dθ = ε e_z,  dp = t + ε e_z x p_fej;
///   landmark:   dp_f = t + ε e_z x p_f_fej;
///   any other variable (extrinsics, td): 0.
/// `imu` identifies the IMU state among `vars` (may be null); clones are recognised as
/// PoseVariable.
Eigen::MatrixXd GaugeAtFirstEstimates(const std::vector<Variable*>& vars, const ImuState* imu);

/// The smallest change (Frobenius norm) of the identity that maps the gauge N0 onto N1:
/// T = I + (N1 - N0) (N0^T N0)^-1 N0^T, so T N0 = N1. N0 and N1 are n x 4, N0 of full
/// column rank (throws InputError otherwise or on a size mismatch).
Eigen::MatrixXd GaugeTransport(const Eigen::MatrixXd& N0, const Eigen::MatrixXd& N1);

}  // namespace tdvio
