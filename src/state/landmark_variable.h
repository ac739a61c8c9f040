// A SLAM landmark in the state (Li & Mourikis 2014 sec. 5.1, the features f_i of the state
// vector): its position p_G_f in G, additive error dp_G_f (3), and the first estimate the
// observability-constrained Jacobians use for its gauge rows (translation I, yaw
// e_z x p_G_f_fej; state/gauge.h). Initialised delayed, from the triangulation over the
// clone window (StateHelper::InitializeLandmark; docs/math/slam.md, "Parametrisation").
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "state/variable.h"

namespace tdvio {

class LandmarkVariable : public Variable {
 public:
  LandmarkVariable(int64_t feature_id, const Eigen::Vector3d& p_G_f)
      : Variable(3, "landmark_" + std::to_string(feature_id)),
        feature_id_(feature_id),
        p_(p_G_f),
        fej_(p_G_f) {}
  void BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) override { p_ += dx.head<3>(); }
  void SaveFirstEstimate() override { fej_ = p_; }
  int64_t feature_id() const { return feature_id_; }
  const Eigen::Vector3d& p_G_f() const { return p_; }
  const Eigen::Vector3d& p_G_f_fej() const { return fej_; }
  void set(const Eigen::Vector3d& p_G_f) { p_ = p_G_f; }

 private:
  int64_t feature_id_;
  Eigen::Vector3d p_, fej_;
};

}  // namespace tdvio
