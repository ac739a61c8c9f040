// Typed state variables of the EKF (OpenVINS-like): each has an error size, an index into
// the state covariance (`id()`, -1 while it is not estimated) and BoxPlus(dx) applying an
// error-state correction, plus a first-estimate copy (for FEJ). Error conventions:
// docs/math/error_state.md — every rotation uses a LEFT perturbation R = Exp(dtheta) R_hat,
// the error expressed in the frame on the left of the name (G for R_G_I, C for R_C_I).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {

class Variable {
 public:
  Variable(int size, std::string name) : size_(size), name_(std::move(name)) {}
  virtual ~Variable() = default;
  Variable(const Variable&) = delete;
  Variable& operator=(const Variable&) = delete;

  /// Index of the first error component in the state covariance; -1 if not in it.
  int id() const { return id_; }
  bool estimated() const { return id_ >= 0; }
  /// Error-state dimension.
  int size() const { return size_; }
  const std::string& name() const { return name_; }

  /// x <- x [+] dx, dx of size(). Rotations stay normalised.
  virtual void BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) = 0;
  /// Copies the current value to the first estimate.
  virtual void SaveFirstEstimate() = 0;

 private:
  friend class State;
  friend class StateHelper;
  int id_ = -1;
  int size_;
  std::string name_;
};

/// Vector variable (additive error), e.g. a landmark position.
class VecVariable : public Variable {
 public:
  VecVariable(const Eigen::VectorXd& value, std::string name)
      : Variable(static_cast<int>(value.size()), std::move(name)), value_(value), fej_(value) {}
  void BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) override { value_ += dx; }
  void SaveFirstEstimate() override { fej_ = value_; }
  const Eigen::VectorXd& value() const { return value_; }
  const Eigen::VectorXd& fej() const { return fej_; }
  void set_value(const Eigen::VectorXd& v) { value_ = v; }

 private:
  Eigen::VectorXd value_, fej_;
};

/// Pose of the IMU in G, [q_G_I, p_G_I]; error [dtheta_G (3), dp_G_I (3)] with
/// R_G_I = Exp(dtheta_G) R_hat_G_I and p_G_I = p_hat_G_I + dp. Used for clones: the
/// clone of a frame stamped t_cam is the IMU pose at IMU time t_cam + td_hat.
class PoseVariable : public Variable {
 public:
  PoseVariable(const Eigen::Quaterniond& q_G_I, const Eigen::Vector3d& p_G_I, std::string name)
      : Variable(6, std::move(name)), q_(q_G_I.normalized()), p_(p_G_I), q_fej_(q_), p_fej_(p_) {}
  void BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) override;
  void SaveFirstEstimate() override { q_fej_ = q_; p_fej_ = p_; }
  const Eigen::Quaterniond& q_G_I() const { return q_; }
  const Eigen::Vector3d& p_G_I() const { return p_; }
  Eigen::Matrix3d R_G_I() const { return q_.toRotationMatrix(); }
  const Eigen::Quaterniond& q_G_I_fej() const { return q_fej_; }
  const Eigen::Vector3d& p_G_I_fej() const { return p_fej_; }
  void set(const Eigen::Quaterniond& q_G_I, const Eigen::Vector3d& p_G_I) {
    q_ = q_G_I.normalized();
    p_ = p_G_I;
  }
  /// Sets the first estimate alone (a clone augmented after an update in the same frame
  /// takes the IMU's first estimate, so both share one gauge: docs/math/slam.md).
  void set_first_estimate(const Eigen::Quaterniond& q_G_I, const Eigen::Vector3d& p_G_I) {
    q_fej_ = q_G_I.normalized();
    p_fej_ = p_G_I;
  }

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d p_;
  Eigen::Quaterniond q_fej_;
  Eigen::Vector3d p_fej_;
};

/// q <- Exp(dtheta) (x) q (Hamilton), normalised: the left perturbation of all rotations.
Eigen::Quaterniond LeftPerturb(const Eigen::Quaterniond& q, const Eigen::Vector3d& dtheta);

}  // namespace tdvio
