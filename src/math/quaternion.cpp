// Quaternion integration and JPL <-> Hamilton conversion (docs/math/quaternion.md).
#include "math/quaternion.h"

#include <algorithm>

#include "math/so3.h"

namespace tdvio {
namespace quat {

Eigen::Vector3d LinearGyroRotationVector(const Eigen::Vector3d& w0, const Eigen::Vector3d& w1,
                                         double dt) {
  // Magnus expansion of R' = R [w(t) x] with w linear in t: the integral of w plus the
  // commutator term -1/2 int int_{t1>t2} w(t1) x w(t2) = (w0 x w1) dt^2 / 12
  // (sign for right multiplication; derivation in docs/math/quaternion.md).
  return 0.5 * (w0 + w1) * dt + (dt * dt / 12.0) * w0.cross(w1);
}

Eigen::Quaterniond IntegrateLinearGyro(const Eigen::Quaterniond& q_G_I, const Eigen::Vector3d& w0,
                                       const Eigen::Vector3d& w1, double dt) {
  return (q_G_I * so3::ExpQuat(LinearGyroRotationVector(w0, w1, dt))).normalized();
}

namespace {
// q' = 1/2 q (x) [0, w] as a 4-vector derivative in Eigen's coeffs() order (x, y, z, w).
Eigen::Vector4d QuatDerivative(const Eigen::Vector4d& q_xyzw, const Eigen::Vector3d& w) {
  const Eigen::Quaterniond q(q_xyzw(3), q_xyzw(0), q_xyzw(1), q_xyzw(2));
  const Eigen::Quaterniond wq(0.0, w.x(), w.y(), w.z());
  return 0.5 * (q * wq).coeffs();
}
}  // namespace

Eigen::Quaterniond IntegrateLinearGyroRk4(const Eigen::Quaterniond& q_G_I,
                                          const Eigen::Vector3d& w0, const Eigen::Vector3d& w1,
                                          double dt, int substeps) {
  const int n = std::max(1, substeps);
  const double h = dt / n;
  auto w_at = [&](double t) -> Eigen::Vector3d {
    return dt == 0.0 ? w0 : Eigen::Vector3d(w0 + (w1 - w0) * (t / dt));
  };
  Eigen::Vector4d q = q_G_I.coeffs();
  for (int i = 0; i < n; ++i) {
    const double t = i * h;
    const Eigen::Vector4d k1 = QuatDerivative(q, w_at(t));
    const Eigen::Vector4d k2 = QuatDerivative(q + 0.5 * h * k1, w_at(t + 0.5 * h));
    const Eigen::Vector4d k3 = QuatDerivative(q + 0.5 * h * k2, w_at(t + 0.5 * h));
    const Eigen::Vector4d k4 = QuatDerivative(q + h * k3, w_at(t + h));
    q += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return Eigen::Quaterniond(q(3), q(0), q(1), q(2)).normalized();
}

Eigen::Quaterniond JplToHamilton(const JplQuaternion& q) {
  return Eigen::Quaterniond(q(3), q(0), q(1), q(2));
}

JplQuaternion HamiltonToJpl(const Eigen::Quaterniond& q) {
  return JplQuaternion(q.x(), q.y(), q.z(), q.w());
}

Eigen::Matrix3d JplToRotationMatrix(const JplQuaternion& q) {
  // Trawny & Roumeliotis (2005) eq. 78: C(q) = (2 q4^2 - 1) I - 2 q4 [q x] + 2 q q^T.
  const Eigen::Vector3d v = q.head<3>();
  const double q4 = q(3);
  return (2.0 * q4 * q4 - 1.0) * Eigen::Matrix3d::Identity() - 2.0 * q4 * so3::Skew(v) +
         2.0 * v * v.transpose();
}

JplQuaternion JplMultiply(const JplQuaternion& p, const JplQuaternion& q) {
  // Trawny & Roumeliotis eq. 8: p (x) q = [p4 q + q4 p - p x q ; p4 q4 - p . q].
  const Eigen::Vector3d pv = p.head<3>(), qv = q.head<3>();
  JplQuaternion r;
  r.head<3>() = p(3) * qv + q(3) * pv - pv.cross(qv);
  r(3) = p(3) * q(3) - pv.dot(qv);
  return r;
}

Eigen::Matrix4d JplOmega(const Eigen::Vector3d& w) {
  Eigen::Matrix4d O = Eigen::Matrix4d::Zero();
  O.topLeftCorner<3, 3>() = -so3::Skew(w);
  O.topRightCorner<3, 1>() = w;
  O.bottomLeftCorner<1, 3>() = -w.transpose();
  return O;
}

}  // namespace quat
}  // namespace tdvio
