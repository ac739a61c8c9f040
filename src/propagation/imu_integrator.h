// One IMU propagation step between two samples with linearly varying rate and specific
// force (Li & Mourikis sec. 4.2): orientation by numerically integrating eq. 14 (two RK4
// half steps), velocity and position by eq. 15-18 with Simpson's rule, the error-state
// transition matrix Phi_I (eq. 19-20) in the G-frame orientation error of
// docs/math/error_state.md, and the discrete noise Qd from Kalibr densities.
// Derivation: docs/math/propagation.md.
#pragma once

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "state/imu_state.h"

namespace tdvio {

using Matrix15d = Eigen::Matrix<double, 15, 15>;

/// Propagates x0 (at s0.t_ns) to s1.t_ns (> s0.t_ns) with biases held at x0's. Phi and Qd
/// are optional outputs. g_G is gravity in G, e.g. (0, 0, -9.81).
void PropagateImuStep(const ImuStateValue& x0, const ImuSample& s0, const ImuSample& s1,
                      const ImuNoise& noise, const Eigen::Vector3d& g_G, ImuStateValue* x1,
                      Matrix15d* Phi = nullptr, Matrix15d* Qd = nullptr);

/// First-estimate Jacobians (FEJ; Huang, Mourikis & Roumeliotis, and the observability
/// argument of Li & Mourikis; OpenVINS `do_fej`) for Phi over an interval of T_s seconds
/// propagated to x1: overwrites the only blocks of Phi that depend on the linearisation
/// point through the 4-dof gauge (global position, yaw about g),
///   Phi_p_theta = -[p1 - p0_fej - v0_fej T - g T^2/2]x,  Phi_v_theta = -[v1 - v0_fej - g T]x,
/// so that Phi N(x0_fej) = N(x1) exactly for the null space
/// N(x) = [[0, e_z], [I, [e_z]x p], [0, [e_z]x v], 0, 0] (rows theta, p, v, bg, ba).
/// With x0_fej = x0 (the start of the propagation) this is the composed Phi up to rounding.
/// observability_constrained (Hesch et al. 2014, OC-EKF): instead, the current-estimate
/// Phi is changed minimally (Frobenius norm) so that Phi N(x0_fej) = N(x1): a rank-one
/// correction along the yaw direction of N without its position part; the translation
/// columns are mapped exactly already (docs/math/msckf.md, "Observability-constrained
/// propagation").
/// Derivation: docs/math/propagation.md ("First-estimate Jacobians").
void ApplyFirstEstimates(const ImuStateValue& x0_fej, const ImuStateValue& x1, double T_s,
                         const Eigen::Vector3d& g_G, Matrix15d* Phi,
                         bool observability_constrained = false);

/// Delta rotation of eq. 14 over dt for a body rate varying linearly from w0 to w1:
/// returns q_k_t, rotating I(t_k + dt) to I(t_k). One RK4 step (error O(|w|^5 dt^5)).
Eigen::Quaterniond IntegrateRotation(const Eigen::Vector3d& w0, const Eigen::Vector3d& w1,
                                     double dt_s);

}  // namespace tdvio
