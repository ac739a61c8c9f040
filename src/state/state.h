// The filter state: IMU state, camera-IMU extrinsics, time offset, optional board gravity,
// IMU-pose clones keyed by the camera stamp of their frame, SLAM landmarks, and the covariance of the
// estimated variables (private; only StateHelper changes it). Li & Mourikis eq. 1, 35.
// Error conventions: docs/math/error_state.md.
#pragma once

#include <cstdint>
#include <experimental/propagate_const>
#include <map>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "state/calibration_variables.h"
#include "state/covariance_check.h"
#include "state/imu_state.h"
#include "state/landmark_variable.h"
#include "state/variable.h"

namespace tdvio {

class State {
 public:
  /// Creates the IMU state, extrinsics and td, none in the covariance yet
  /// (StateHelper::AddToCovariance puts them in).
  State(const ImuStateValue& imu, const Eigen::Quaterniond& q_C_I, const Eigen::Vector3d& p_C_I,
        double td_s, int64_t t_ns);

  /// IMU time of the IMU state.
  int64_t t_ns() const { return t_ns_; }

  ImuState& imu() { return *imu_; }
  const ImuState& imu() const { return *imu_; }
  Extrinsics& extrinsics() { return *extrinsics_; }
  const Extrinsics& extrinsics() const { return *extrinsics_; }
  TimeOffset& td() { return *td_; }
  const TimeOffset& td() const { return *td_; }

  /// Creates the board-gravity variable (not yet in the covariance). Replaces a previous one
  /// only if that one is not estimated.
  BoardGravity& CreateBoardGravity(const Eigen::Matrix3d& R_G_B);
  BoardGravity* board_gravity() { return board_.get(); }
  const BoardGravity* board_gravity() const { return board_.get(); }

  /// Clones keyed by the camera stamp t_cam_ns of their frame (pose at t_cam + td_hat).
  /// A clone pointer propagates constness: a const State hands out const clones only.
  using ClonePtr = std::experimental::propagate_const<std::unique_ptr<PoseVariable>>;
  using Clones = std::map<int64_t, ClonePtr>;
  const Clones& clones() const { return clones_; }
  Clones& clones() { return clones_; }
  PoseVariable* clone(int64_t t_cam_ns);
  const PoseVariable* clone(int64_t t_cam_ns) const;

  /// SLAM landmarks keyed by their feature id (StateHelper::InitializeLandmark adds them,
  /// StateHelper::Marginalize removes them).
  using LandmarkPtr = std::experimental::propagate_const<std::unique_ptr<LandmarkVariable>>;
  using Landmarks = std::map<int64_t, LandmarkPtr>;
  const Landmarks& landmarks() const { return landmarks_; }
  Landmarks& landmarks() { return landmarks_; }
  LandmarkVariable* landmark(int64_t feature_id);
  const LandmarkVariable* landmark(int64_t feature_id) const;

  /// Dimension of the covariance.
  int dim() const { return static_cast<int>(P_.rows()); }
  const Eigen::MatrixXd& covariance() const { return P_; }
  /// Joint covariance of the listed variables, in that order (all must be estimated).
  Eigen::MatrixXd Covariance(const std::vector<const Variable*>& vars) const;
  /// Marginal covariance of one estimated variable.
  Eigen::MatrixXd Covariance(const Variable& var) const;
  /// td's sigma [s] from the covariance (0 when td is not estimated).
  double td_sigma_s() const;
  /// Variables in the covariance, by increasing id.
  const std::vector<Variable*>& estimated_variables() { return order_; }
  std::vector<const Variable*> estimated_variables() const {
    return std::vector<const Variable*>(order_.begin(), order_.end());
  }

  /// How StateHelper checks this covariance (tolerance, full-check interval); see
  /// covariance_check.h. Throws InputError naming the option if `options` is invalid.
  void set_covariance_check(const CovarianceCheckOptions& options);
  const CovarianceCheckOptions& covariance_check() const { return check_options_; }
  /// EkfUpdate calls with check_full_pd since the last full covariance test.
  int updates_since_full_check() const { return updates_since_full_check_; }
  /// Hold td in the updates (a Schmidt-Kalman "consider" update: td's value and variance
  /// stay, its correlations are updated as they must be; docs/math/identifiability.md).
  void set_hold_td(bool hold) { hold_td_ = hold; }
  bool hold_td() const { return hold_td_; }

 private:
  friend class StateHelper;
  bool hold_td_ = false;
  int64_t t_ns_;
  std::unique_ptr<ImuState> imu_;
  std::unique_ptr<Extrinsics> extrinsics_;
  std::unique_ptr<TimeOffset> td_;
  std::unique_ptr<BoardGravity> board_;
  Clones clones_;
  Landmarks landmarks_;
  std::vector<Variable*> order_;
  Eigen::MatrixXd P_;
  CovarianceCheckOptions check_options_;
  int updates_since_full_check_ = 0;
};

}  // namespace tdvio
