#include "update/triangulation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "core/option_check.h"

namespace tdvio {

std::string TriangulationOptions::validate() const { return CheckOptions(*this); }

namespace {

TriangulationResult Fail(TriangulationResult result, TriangulationStatus status,
                         const std::string& message) {
  result.status = status;
  result.message = message;
  return result;
}

// Largest angle between two rays from the camera centres c[k] to the point p. Rays shorter
// than a tiny length (point at a camera centre) contribute nothing.
double MaxParallax(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& c) {
  std::vector<Eigen::Vector3d> u;
  u.reserve(c.size());
  for (const auto& ck : c) {
    const Eigen::Vector3d d = p - ck;
    const double n = d.norm();
    if (n > 1e-12 * (1.0 + p.norm())) u.push_back(d / n);
  }
  double best = 0.0;
  for (size_t i = 0; i < u.size(); ++i) {
    for (size_t j = i + 1; j < u.size(); ++j) {
      best = std::max(best, std::atan2(u[i].cross(u[j]).norm(), u[i].dot(u[j])));
    }
  }
  return best;
}

// Views relative to the anchor A: point in C_k is h_k / rho with
// h_k = R_Ck_A [alpha, beta, 1]^T + rho p_Ck_A (docs/math/msckf.md, "Triangulation").
struct RelativeView {
  Eigen::Matrix3d R_C_A;
  Eigen::Vector3d p_C_A;
  Eigen::Vector2d xn;
};

// Sum of squared reprojection errors; false if the point is not in front of some view.
bool Cost(const std::vector<RelativeView>& views, const Eigen::Vector3d& x, double* cost,
          Eigen::Matrix3d* JtJ, Eigen::Vector3d* Jte) {
  const Eigen::Vector3d m(x(0), x(1), 1.0);
  double c = 0.0;
  if (JtJ) JtJ->setZero();
  if (Jte) Jte->setZero();
  for (const auto& v : views) {
    const Eigen::Vector3d h = v.R_C_A * m + x(2) * v.p_C_A;
    if (!(h.z() > 1e-12)) return false;
    const double iz = 1.0 / h.z();
    const Eigen::Vector2d e(h.x() * iz - v.xn.x(), h.y() * iz - v.xn.y());
    c += e.squaredNorm();
    if (JtJ) {
      Eigen::Matrix<double, 2, 3> dz_dh;
      dz_dh << iz, 0.0, -h.x() * iz * iz, 0.0, iz, -h.y() * iz * iz;
      Eigen::Matrix3d dh_dx;
      dh_dx.col(0) = v.R_C_A.col(0);
      dh_dx.col(1) = v.R_C_A.col(1);
      dh_dx.col(2) = v.p_C_A;
      const Eigen::Matrix<double, 2, 3> J = dz_dh * dh_dx;
      *JtJ += J.transpose() * J;
      *Jte += J.transpose() * e;
    }
  }
  *cost = c;
  return true;
}

}  // namespace

TriangulationResult TriangulatePoint(const std::vector<Eigen::Isometry3d>& T_G_C,
                                     const std::vector<Eigen::Vector2d>& xn,
                                     const TriangulationOptions& options) {
  TriangulationResult result;
  const int n = static_cast<int>(T_G_C.size());
  if (static_cast<int>(xn.size()) != n) {
    std::ostringstream os;
    os << "TriangulatePoint: " << n << " poses but " << xn.size() << " observations";
    return Fail(result, TriangulationStatus::kTooFewObservations, os.str());
  }
  if (n < std::max(2, options.min_observations)) {
    std::ostringstream os;
    os << "TriangulatePoint: " << n << " observations, need " << std::max(2, options.min_observations);
    return Fail(result, TriangulationStatus::kTooFewObservations, os.str());
  }
  for (int k = 0; k < n; ++k) {
    if (!T_G_C[k].matrix().allFinite() || !xn[k].allFinite()) {
      std::ostringstream os;
      os << "TriangulatePoint: view " << k << " has a non-finite pose or coordinate";
      return Fail(result, TriangulationStatus::kInvalidInput, os.str());
    }
  }

  // Everything in the anchor frame A = C_0 for conditioning.
  result.anchor_index = 0;
  const Eigen::Isometry3d T_A_G = T_G_C[0].inverse();
  std::vector<RelativeView> views(n);
  std::vector<Eigen::Vector3d> centres_A(n);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Isometry3d T_A_Ck = T_A_G * T_G_C[k];
    const Eigen::Matrix3d R_A_C = T_A_Ck.linear();
    const Eigen::Vector3d p_A_C = T_A_Ck.translation();
    views[k].R_C_A = R_A_C.transpose();
    views[k].p_C_A = -R_A_C.transpose() * p_A_C;
    views[k].xn = xn[k];
    centres_A[k] = p_A_C;
    // Midpoint method: minimise sum_k |(I - b b^T)(p - c_k)|^2.
    const Eigen::Vector3d bearing = (R_A_C * Eigen::Vector3d(xn[k].x(), xn[k].y(), 1.0)).normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - bearing * bearing.transpose();
    A += P;
    b += P * p_A_C;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  const Eigen::Vector3d ev = eig.eigenvalues();  // ascending
  if (!(ev(0) > 1e-12 * ev(2))) {
    std::ostringstream os;
    os << "TriangulatePoint: rays are parallel (eigenvalues of the ray system " << ev.transpose()
       << ")";
    return Fail(result, TriangulationStatus::kTooLittleParallax, os.str());
  }
  const Eigen::Vector3d p_A_lin =
      eig.eigenvectors() * (eig.eigenvectors().transpose() * b).cwiseQuotient(ev);

  result.parallax_rad = MaxParallax(p_A_lin, centres_A);
  if (result.parallax_rad < options.min_parallax_rad) {
    std::ostringstream os;
    os << "TriangulatePoint: parallax " << result.parallax_rad << " rad < min_parallax_rad "
       << options.min_parallax_rad << " (linear estimate)";
    return Fail(result, TriangulationStatus::kTooLittleParallax, os.str());
  }
  if (!(p_A_lin.z() >= options.min_depth_m)) {
    std::ostringstream os;
    os << "TriangulatePoint: linear estimate at depth " << p_A_lin.z()
       << " m in the anchor view, min_depth_m " << options.min_depth_m;
    return Fail(result, TriangulationStatus::kBehindCamera, os.str());
  }

  // Levenberg-Marquardt on x = (alpha, beta, rho).
  Eigen::Vector3d x(p_A_lin.x() / p_A_lin.z(), p_A_lin.y() / p_A_lin.z(), 1.0 / p_A_lin.z());
  double cost = 0.0;
  Eigen::Matrix3d JtJ;
  Eigen::Vector3d Jte;
  if (!Cost(views, x, &cost, &JtJ, &Jte)) {
    return Fail(result, TriangulationStatus::kBehindCamera,
                "TriangulatePoint: linear estimate is behind one of the views");
  }
  double lambda = options.initial_lambda;
  bool converged = false;
  int it = 0;
  for (; it < options.max_iterations && !converged; ++it) {
    if (cost < 1e-24 || Jte.lpNorm<Eigen::Infinity>() < 1e-15) {
      converged = true;
      break;
    }
    bool accepted = false;
    while (!accepted && lambda < 1e12) {
      Eigen::Matrix3d Hd = JtJ;
      Hd.diagonal() *= (1.0 + lambda);
      const Eigen::Vector3d dx = Hd.ldlt().solve(-Jte);
      if (!dx.allFinite()) {
        lambda = std::max(1e-6, lambda * 10.0);
        continue;
      }
      const Eigen::Vector3d x_new = x + dx;
      double cost_new = 0.0;
      Eigen::Matrix3d JtJ_new;
      Eigen::Vector3d Jte_new;
      if (Cost(views, x_new, &cost_new, &JtJ_new, &Jte_new) && cost_new <= cost) {
        accepted = true;
        x = x_new;
        cost = cost_new;
        JtJ = JtJ_new;
        Jte = Jte_new;
        lambda = std::max(1e-12, lambda * 0.1);
        if (dx.norm() < options.step_tolerance * (1.0 + x.norm())) converged = true;
      } else {
        lambda = std::max(1e-6, lambda * 10.0);
      }
    }
    if (!accepted) {
      // No descent direction left at any damping: a (numerical) minimum.
      converged = true;
    }
  }
  result.iterations = it;
  result.inverse_depth_A = x;
  if (!converged) {
    std::ostringstream os;
    os << "TriangulatePoint: not converged after " << options.max_iterations
       << " iterations (cost " << cost << ")";
    return Fail(result, TriangulationStatus::kNotConverged, os.str());
  }
  if (!(x(2) > 0.0)) {
    return Fail(result, TriangulationStatus::kBehindCamera,
                "TriangulatePoint: inverse depth in the anchor view is not positive");
  }
  const Eigen::Vector3d p_A = Eigen::Vector3d(x(0), x(1), 1.0) / x(2);
  result.p_G_f = T_G_C[0] * p_A;

  double max_err = 0.0, sum_sq = 0.0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d p_C = views[k].R_C_A * p_A + views[k].p_C_A;
    if (!(p_C.z() >= options.min_depth_m)) {
      std::ostringstream os;
      os << "TriangulatePoint: depth " << p_C.z() << " m in view " << k << " < min_depth_m "
         << options.min_depth_m;
      return Fail(result, TriangulationStatus::kBehindCamera, os.str());
    }
    if (p_C.z() > options.max_depth_m) {
      std::ostringstream os;
      os << "TriangulatePoint: depth " << p_C.z() << " m in view " << k << " > max_depth_m "
         << options.max_depth_m;
      return Fail(result, TriangulationStatus::kTooLittleParallax, os.str());
    }
    const double e = (p_C.head<2>() / p_C.z() - xn[k]).norm();
    max_err = std::max(max_err, e);
    sum_sq += e * e;
  }
  result.max_reprojection_error = max_err;
  result.rms_reprojection_error = std::sqrt(sum_sq / n);

  result.parallax_rad = MaxParallax(p_A, centres_A);
  if (result.parallax_rad < options.min_parallax_rad) {
    std::ostringstream os;
    os << "TriangulatePoint: parallax " << result.parallax_rad << " rad < min_parallax_rad "
       << options.min_parallax_rad;
    return Fail(result, TriangulationStatus::kTooLittleParallax, os.str());
  }
  if (max_err > options.max_reprojection_error) {
    std::ostringstream os;
    os << "TriangulatePoint: reprojection error " << max_err << " > max_reprojection_error "
       << options.max_reprojection_error;
    return Fail(result, TriangulationStatus::kLargeReprojectionError, os.str());
  }
  result.status = TriangulationStatus::kOk;
  return result;
}

}  // namespace tdvio
