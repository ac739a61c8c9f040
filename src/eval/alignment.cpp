#include "tdvio/eval/alignment.h"

#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "tdvio/core/error.h"

namespace tdvio {
namespace eval {

bool ParseAlignmentType(const std::string& name, AlignmentType* type) {
  if (name == "none") *type = AlignmentType::kNone;
  else if (name == "se3") *type = AlignmentType::kSe3;
  else if (name == "sim3") *type = AlignmentType::kSim3;
  else if (name == "posyaw") *type = AlignmentType::kPosYaw;
  else return false;
  return true;
}

std::string AlignmentTypeName(AlignmentType type) {
  switch (type) {
    case AlignmentType::kNone: return "none";
    case AlignmentType::kSe3: return "se3";
    case AlignmentType::kSim3: return "sim3";
    case AlignmentType::kPosYaw: return "posyaw";
  }
  return "none";
}

namespace {

void CheckSizes(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                size_t min_count, const char* what) {
  if (a.size() != b.size()) {
    throw InputError(std::string(what) + ": " + std::to_string(a.size()) +
                     " estimated vs " + std::to_string(b.size()) + " ground-truth positions");
  }
  if (a.size() < min_count) {
    throw InputError(std::string(what) + ": needs at least " + std::to_string(min_count) +
                     " matched positions, got " + std::to_string(a.size()));
  }
  for (size_t i = 0; i < a.size(); ++i) {
    if (!a[i].allFinite() || !b[i].allFinite()) {
      throw InputError(std::string(what) + ": position " + std::to_string(i) + " is not finite");
    }
  }
}

Eigen::Vector3d Mean(const std::vector<Eigen::Vector3d>& p) {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();
  for (const auto& x : p) m += x;
  return m / static_cast<double>(p.size());
}

}  // namespace

Alignment AlignUmeyama(const std::vector<Eigen::Vector3d>& p_est,
                       const std::vector<Eigen::Vector3d>& p_gt, bool with_scale) {
  const char* what = with_scale ? "AlignUmeyama(sim3)" : "AlignUmeyama(se3)";
  CheckSizes(p_est, p_gt, 3, what);
  const Eigen::Index n = static_cast<Eigen::Index>(p_est.size());
  Eigen::MatrixXd E(3, n), G(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    E.col(i) = p_est[i];
    G.col(i) = p_gt[i];
  }
  // A unique rotation needs the cross-covariance of the centred points to have rank >= 2
  // (points not all collinear or coincident).
  const Eigen::Matrix3d Sigma = (G.colwise() - G.rowwise().mean()) *
                                (E.colwise() - E.rowwise().mean()).transpose() /
                                static_cast<double>(n);
  const Eigen::Vector3d d = Eigen::JacobiSVD<Eigen::Matrix3d>(Sigma).singularValues();
  if (!(d(1) > 1e-12 * std::max(d(0), 1e-300)) || !(d(0) > 0.0)) {
    throw InputError(std::string(what) + ": positions are degenerate (collinear or coincident)");
  }
  // Umeyama 1991: the similarity (or rigid motion) taking E onto G in least squares.
  const Eigen::Matrix4d T = Eigen::umeyama(E, G, with_scale);
  Alignment a;
  a.scale = with_scale ? T.topLeftCorner<3, 3>().col(0).norm() : 1.0;
  a.R = T.topLeftCorner<3, 3>() / a.scale;
  a.t = T.topRightCorner<3, 1>();
  return a;
}

Alignment AlignPositionYaw(const std::vector<Eigen::Vector3d>& p_est,
                           const std::vector<Eigen::Vector3d>& p_gt) {
  CheckSizes(p_est, p_gt, 2, "AlignPositionYaw");
  const Eigen::Vector3d me = Mean(p_est), mg = Mean(p_gt);
  // min sum |dg - Rz(psi) de|^2  <=>  max sum dg^T Rz de
  //  = cos(psi) sum (ex gx + ey gy) + sin(psi) sum (ex gy - ey gx).
  double c = 0.0, s = 0.0, spread = 0.0;
  for (size_t i = 0; i < p_est.size(); ++i) {
    const Eigen::Vector3d de = p_est[i] - me, dg = p_gt[i] - mg;
    c += de.x() * dg.x() + de.y() * dg.y();
    s += de.x() * dg.y() - de.y() * dg.x();
    spread += de.head<2>().squaredNorm();
  }
  if (!(spread > 1e-18 * static_cast<double>(p_est.size())) || (c == 0.0 && s == 0.0)) {
    throw InputError("AlignPositionYaw: positions are degenerate (no horizontal motion)");
  }
  const double yaw = std::atan2(s, c);
  Alignment a;
  a.R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  a.t = mg - a.R * me;
  return a;
}

Alignment AlignPositions(const std::vector<Eigen::Vector3d>& p_est,
                         const std::vector<Eigen::Vector3d>& p_gt, AlignmentType type) {
  switch (type) {
    case AlignmentType::kNone:
      CheckSizes(p_est, p_gt, 0, "AlignPositions(none)");
      return Alignment{};
    case AlignmentType::kSe3: return AlignUmeyama(p_est, p_gt, false);
    case AlignmentType::kSim3: return AlignUmeyama(p_est, p_gt, true);
    case AlignmentType::kPosYaw: return AlignPositionYaw(p_est, p_gt);
  }
  return Alignment{};
}

}  // namespace eval
}  // namespace tdvio
