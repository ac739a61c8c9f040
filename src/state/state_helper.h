// The only code that changes the state covariance (OpenVINS StateHelper-like):
// adding variables, propagation (Li & Mourikis eq. 19), EKF update (eq. 28-31, Joseph
// form), clone augmentation (eq. 36-37) and marginalisation. Derivations:
// docs/math/error_state.md. Every function that can break the covariance throws
// tdvio::FilterError with the reason (the Estimator turns it into a clean stop).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "state/covariance_check.h"
#include "state/state.h"

namespace tdvio {

struct UpdateInfo {
  int rows = 0;          ///< measurement rows used
  double chi2 = 0.0;     ///< r^T S^-1 r of the whole update
};

/// The parts of an EKF update that do not change the state (StateHelper::PrepareUpdate), so
/// a caller that needs the correction before deciding to apply it (the iterated MSCKF update's
/// first step) computes the products once. Valid only for the covariance it was computed from.
struct EkfUpdateTerms {
  int dim = 0;            ///< state dimension n it was computed for
  int rows = 0;           ///< measurement rows k
  double chi2 = 0.0;      ///< r^T S^-1 r
  Eigen::VectorXd dx;     ///< K r over the whole error state (n), in covariance order
  Eigen::MatrixXd W;      ///< L^-1 (P H^T)^T (k x n), S = L L^T: P+ = P - W^T W
  // For the Joseph form, when P - W^T W fails the covariance test (ApplyUpdate):
  Eigen::MatrixXd L;      ///< Cholesky factor of S in its lower triangle (k x k; the strict
                          ///< upper triangle holds S's, so read it as triangularView<Lower>)
  Eigen::MatrixXd H;      ///< k x m over the columns idx
  Eigen::MatrixXd R;      ///< k x k
  std::vector<int> idx;   ///< the listed variables' covariance columns
  int held = -1;          ///< covariance index of td when held (State::hold_td), else -1
};

class StateHelper {
 public:
  /// Puts a variable of the state into the covariance with the prior `cov` (size x size,
  /// symmetric PD) and zero cross-covariance. Throws FilterError if it already is, or if
  /// cov is not symmetric PD.
  static void AddToCovariance(State* state, Variable* var, const Eigen::MatrixXd& cov);

  /// Overwrites the joint covariance block of the listed (estimated) variables and sets
  /// their cross-covariance with all others to zero.
  static void SetInitialCovariance(State* state, const std::vector<Variable*>& vars,
                                   const Eigen::MatrixXd& cov);

  /// P[v,v] <- Phi P[v,v] Phi^T + Q and P[v,o] <- Phi P[v,o] for the listed variables v
  /// (eq. 19-20; all other variables are constant). Sets the state's time to t_ns.
  static void Propagate(State* state, const std::vector<Variable*>& vars,
                        const Eigen::MatrixXd& Phi, const Eigen::MatrixXd& Q, int64_t t_ns);

  /// EKF update with r = z - h(x_hat) ~= H dx + n, n ~ N(0, R), H over the listed variables
  /// (in that order; all estimated). Joseph form P+ = (I-KH)P(I-KH)^T + K R K^T with the
  /// optimal gain K = M S^-1, M = P H^T, which equals P - M S^-1 M^T: evaluated as
  /// P - W^T W with W = L^-1 M^T, S = L L^T (one triangular solve and a symmetric rank-k
  /// update, about a third of the flops of the expanded Joseph form; exactly symmetric).
  /// Applies dx = K r to every
  /// estimated variable. The new P must pass the covariance test of covariance_check.h with
  /// state->covariance_check(): the cheap O(n^2) test (finite, diagonal > 0, 2x2 minors) at
  /// every update and, when check_full_pd, the full tolerant test (lambda_min >= -tol
  /// lambda_max; shifted Cholesky, eigenvalues if needed) at every full_check_interval-th
  /// such update; a singular P (just after AugmentClone) passes. When P - W^T W fails it,
  /// the expanded Joseph form (I-KH)P(I-KH)^T + KRK^T (a sum of PSD terms, robust to the
  /// cancellation) is tried. Throws UpdateRejected (state unchanged) if S is not PD, the
  /// input or the correction is not finite, or both forms fail the test; FilterError for
  /// sizes that do not match (a programming error).
  static UpdateInfo EkfUpdate(State* state, const std::vector<Variable*>& vars,
                              const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                              const Eigen::MatrixXd& R, bool check_full_pd = true);

  /// EkfUpdate in two halves: PrepareUpdate computes S, K r and W without touching the state
  /// (throws FilterError as EkfUpdate for bad sizes, non-finite input or S not PD);
  /// ApplyUpdate(state, terms) then does P <- P - W^T W, the covariance checks and dx, exactly
  /// as EkfUpdate (which is ApplyUpdate(state, PrepareUpdate(*state, ...))). The state's
  /// covariance must not change in between (its values may: dx is an increment from them);
  /// ApplyUpdate throws FilterError if the dimension differs.
  static EkfUpdateTerms PrepareUpdate(const State& state, const std::vector<Variable*>& vars,
                                      const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                                      const Eigen::MatrixXd& R);
  static UpdateInfo ApplyUpdate(State* state, const EkfUpdateTerms& terms,
                                bool check_full_pd = true);

  /// Clones the current IMU pose as the pose of the frame stamped t_cam_ns (IMU time
  /// t_cam + td_hat = state->t_ns()). Covariance augmented by eq. 36 with
  /// J = d clone / d [imu, td]: I on (theta, p) and [R_G_I w_I; v_G_I] on td (eq. 37 for
  /// the IMU pose; OpenVINS augment_clone). w_I_rad_s is the bias-corrected rate at
  /// t_ns. Throws FilterError if a clone with that key exists.
  static PoseVariable* AugmentClone(State* state, int64_t t_cam_ns,
                                    const Eigen::Vector3d& w_I_rad_s);

  /// d clone / d td of AugmentClone (6x1), in the error convention.
  static Eigen::Matrix<double, 6, 1> CloneTdJacobian(const ImuStateValue& imu,
                                                     const Eigen::Vector3d& w_I_rad_s);

  /// Re-anchors first estimates (FEJ) at the current values: the IMU state's if `imu`, every
  /// clone's if `clones`. The gauge the updates were constrained to (N at the old first
  /// estimates, gauge.h) then moves to N at the new ones; with `keep_gauge` the covariance
  /// goes with it, P <- T P T^T with T = GaugeTransport(N_old, N_new) over the IMU state and
  /// the clones, so the information gathered orthogonal to the old gauge stays orthogonal
  /// to the new one and no update learns global yaw from the switch (docs/math/msckf.md,
  /// "Re-anchoring the first estimates"). Without it only the first estimates change.
  static void ReanchorFirstEstimates(State* state, bool imu, bool clones, bool keep_gauge);

  /// Delayed initialisation of a SLAM landmark (docs/math/slam.md, "Delayed
  /// initialisation"; OpenVINS StateHelper::initialize_invertible): from the 3 rows of a
  /// track's linearised system that involve the feature error,
  ///   r1 = H_x1 dx + H_f1 df + n1,  n1 ~ N(0, sigma2 I),  H_f1 3x3 invertible,
  /// (FeatureQrInPlace's top rows; H_x1 over the listed, estimated `vars`) the landmark
  /// p_G_f + H_f1^-1 r1 is added with
  ///   P_ff = H_f1^-1 (H_x1 P_xx H_x1^T + sigma2 I) H_f1^-T,  P_f. = -H_f1^-1 H_x1 P_x. .
  /// Its first estimate is p_G_f (the point its OC gauge rows were taken at). The rest of
  /// the track (the null-space rows) is then an ordinary update. Throws FilterError if a
  /// landmark with that id exists, sizes disagree, H_f1 is singular or P_ff is not PD.
  static LandmarkVariable* InitializeLandmark(State* state, int64_t feature_id,
                                              const Eigen::Vector3d& p_G_f,
                                              const std::vector<Variable*>& vars,
                                              const Eigen::MatrixXd& H_x1,
                                              const Eigen::Matrix3d& H_f1,
                                              const Eigen::Vector3d& r1, double sigma2);

  /// Removes an estimated variable from the covariance (rows/cols) and, for a clone, a
  /// landmark or the board gravity, from the state. The IMU state cannot be marginalised.
  static void Marginalize(State* state, Variable* var);

  /// The full tolerant test on request: throws FilterError("<where>: covariance not positive
  /// semi-definite: <why>") unless P is finite, symmetric, with a positive diagonal and
  /// lambda_min >= -tol lambda_max (tol = state.covariance_check().relative_tolerance).
  /// A singular P (e.g. right after AugmentClone) passes.
  static void CheckCovariance(const State& state, const char* where);
  /// Same test, returning the result instead of throwing.
  static CovarianceCheckResult TestCovariance(const State& state);
};

}  // namespace tdvio
