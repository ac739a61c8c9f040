// Modified Rodrigues parameters, Kelly & Sukhatme 2010 eq. 3-7, 11 (docs/math/mrp.md).
#include "math/mrp.h"

#include <cmath>
#include <limits>

#include "math/so3.h"

namespace tdvio {
namespace mrp {

Eigen::Vector3d FromQuaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // same rotation, |rho| <= 1
  return q.vec() / (1.0 + q.w());              // eq. 3
}

Eigen::Quaterniond ToQuaternion(const Eigen::Vector3d& rho) {
  const double n2 = rho.squaredNorm();
  const double d = 1.0 + n2;
  const Eigen::Vector3d v = (2.0 / d) * rho;
  return Eigen::Quaterniond((1.0 - n2) / d, v.x(), v.y(), v.z());
}

Eigen::Matrix3d ToRotationMatrix(const Eigen::Vector3d& rho) {
  const double n2 = rho.squaredNorm();
  const Eigen::Matrix3d S = so3::Skew(rho);
  const double d = 1.0 + n2;
  return Eigen::Matrix3d::Identity() + (8.0 * S * S + 4.0 * (1.0 - n2) * S) / (d * d);
}

Eigen::Vector3d FromRotationMatrix(const Eigen::Matrix3d& R) {
  return FromQuaternion(Eigen::Quaterniond(R));
}

Eigen::Vector3d Shadow(const Eigen::Vector3d& rho) {
  const double n2 = rho.squaredNorm();
  if (n2 == 0.0) return Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  return -rho / n2;
}

Eigen::Vector3d Canonical(const Eigen::Vector3d& rho) {
  return rho.squaredNorm() > 1.0 ? Shadow(rho) : rho;
}

namespace {
// Eq. 6 as printed; returns false when the denominator vanishes.
bool ComposeRaw(const Eigen::Vector3d& rho, const Eigen::Vector3d& zeta, Eigen::Vector3d* out) {
  const double r2 = rho.squaredNorm(), z2 = zeta.squaredNorm();
  const double den = 1.0 + r2 * z2 - 2.0 * rho.dot(zeta);
  if (std::abs(den) < 1e-6) return false;
  *out = ((1.0 - r2) * zeta + (1.0 - z2) * rho - 2.0 * zeta.cross(rho)) / den;
  return true;
}
}  // namespace

Eigen::Vector3d Compose(const Eigen::Vector3d& rho, const Eigen::Vector3d& zeta) {
  Eigen::Vector3d out;
  if (ComposeRaw(rho, zeta, &out)) return Canonical(out);
  // den = |q_rho (x) q_zeta|-related term vanishes only when the product is a 2 pi rotation
  // in this MRP set; with the shadow of zeta (zeta != 0 here) it is the identity instead.
  if (ComposeRaw(rho, Shadow(zeta), &out)) return Canonical(out);
  return FromQuaternion(ToQuaternion(rho) * ToQuaternion(zeta));
}

Eigen::Matrix3d KinematicsMatrix(const Eigen::Vector3d& rho) {
  return 0.25 * ((1.0 - rho.squaredNorm()) * Eigen::Matrix3d::Identity() + 2.0 * so3::Skew(rho) +
                 2.0 * rho * rho.transpose());
}

Eigen::Vector3d Rate(const Eigen::Vector3d& rho, const Eigen::Vector3d& w) {
  return KinematicsMatrix(rho) * w;  // eq. 11
}

}  // namespace mrp
}  // namespace tdvio
