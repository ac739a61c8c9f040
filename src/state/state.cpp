#include "state/state.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

#include "tdvio/core/error.h"

namespace tdvio {

State::State(const ImuStateValue& imu, const Eigen::Quaterniond& q_C_I,
             const Eigen::Vector3d& p_C_I, double td_s, int64_t t_ns)
    : t_ns_(t_ns),
      imu_(std::make_unique<ImuState>(imu)),
      extrinsics_(std::make_unique<Extrinsics>(q_C_I, p_C_I)),
      td_(std::make_unique<TimeOffset>(td_s)) {}

void State::set_covariance_check(const CovarianceCheckOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("CovarianceCheckOptions: " + why);
  check_options_ = options;
}

BoardGravity& State::CreateBoardGravity(const Eigen::Matrix3d& R_G_B) {
  if (board_ && board_->estimated()) {
    throw FilterError("State::CreateBoardGravity: the board gravity is already estimated");
  }
  board_ = std::make_unique<BoardGravity>(R_G_B);
  return *board_;
}

PoseVariable* State::clone(int64_t t_cam_ns) {
  auto it = clones_.find(t_cam_ns);
  return it == clones_.end() ? nullptr : it->second.get();
}

const PoseVariable* State::clone(int64_t t_cam_ns) const {
  auto it = clones_.find(t_cam_ns);
  return it == clones_.end() ? nullptr : it->second.get();
}

LandmarkVariable* State::landmark(int64_t feature_id) {
  auto it = landmarks_.find(feature_id);
  return it == landmarks_.end() ? nullptr : it->second.get();
}

const LandmarkVariable* State::landmark(int64_t feature_id) const {
  auto it = landmarks_.find(feature_id);
  return it == landmarks_.end() ? nullptr : it->second.get();
}

Eigen::MatrixXd State::Covariance(const std::vector<const Variable*>& vars) const {
  std::vector<int> idx;
  for (const Variable* v : vars) {
    if (!v->estimated()) {
      throw FilterError("State::Covariance: variable '" + v->name() + "' is not estimated");
    }
    for (int i = 0; i < v->size(); ++i) idx.push_back(v->id() + i);
  }
  return P_(idx, idx);
}

double State::td_sigma_s() const {
  if (!td_->estimated()) return 0.0;
  const int i = td_->id();
  return std::sqrt(std::max(P_(i, i), 0.0));
}

Eigen::MatrixXd State::Covariance(const Variable& var) const {
  if (!var.estimated()) {
    throw FilterError("State::Covariance: variable '" + var.name() + "' is not estimated");
  }
  return P_.block(var.id(), var.id(), var.size(), var.size());
}

}  // namespace tdvio
