#include "calib/two_view_rotation.h"

#include <algorithm>
#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <ceres/sphere_manifold.h>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "math/so3.h"

namespace tdvio {
namespace {

constexpr double kChi2Dof3Bound = 11.34;  ///< chi-square, 3 dof, 99 %

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Information of a rotation from bearings: the residual a - R Exp(d) b has the Jacobian
// R [b]x in d, so (unit bearings) the information is sum (I - b b^T) / sigma^2.
Eigen::Matrix3d BearingCovariance(const std::vector<Eigen::Vector3d>& b, double sigma_rad) {
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& v : b) info += Eigen::Matrix3d::Identity() - v * v.transpose();
  return sigma_rad * sigma_rad * info.inverse();
}

// The epipolar angle of one pair from t and the rotated bearing rf1 = R_C2_C1 f1: the sine
// of f2's angle from the plane they span (the cost below and EpipolarAngle share it).
template <typename T>
T EpipolarSine(const T* t, const T* rf1, const Eigen::Vector3d& f2) {
  T n[3];
  ceres::CrossProduct(t, rf1, n);
  const T norm = ceres::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] + T(1e-300));
  return (n[0] * f2.x() + n[1] * f2.y() + n[2] * f2.z()) / norm;
}

// The epipolar angle of one pair with R_C2_C1 = Exp(phi) R0, over (phi, t) (t on the unit
// sphere), scaled by its sigma: the refinement of the essential matrix's pose.
struct EpipolarCost {
  EpipolarCost(const Eigen::Matrix3d& R0, const Eigen::Vector3d& f1, const Eigen::Vector3d& f2,
               double sigma_rad)
      : g1(R0 * f1), f2(f2), inv_sigma(1.0 / sigma_rad) {}
  template <typename T>
  bool operator()(const T* phi, const T* t, T* r) const {
    const T g[3] = {T(g1.x()), T(g1.y()), T(g1.z())};
    T rg[3];
    ceres::AngleAxisRotatePoint(phi, g, rg);  // Exp(phi) R0 f1
    r[0] = EpipolarSine(t, rg, f2) * inv_sigma;
    return true;
  }
  Eigen::Vector3d g1, f2;
  double inv_sigma;
};

// Refines R_C2_C1 and t over the inlier pairs; false when Ceres or the covariance fail.
bool RefineEssentialPose(const std::vector<Eigen::Vector3d>& f1, const std::vector<Eigen::Vector3d>& f2,
                         double pair_sigma_rad, Eigen::Matrix3d* R_C2_C1, Eigen::Vector3d* t_C2,
                         Eigen::Matrix3d* cov_phi_rad2) {
  Eigen::Vector3d phi = Eigen::Vector3d::Zero();
  Eigen::Vector3d t = t_C2->normalized();
  auto build = [&](ceres::Problem* problem, const Eigen::Matrix3d& R0) {
    for (size_t j = 0; j < f1.size(); ++j) {
      problem->AddResidualBlock(
          new ceres::AutoDiffCostFunction<EpipolarCost, 1, 3, 3>(
              new EpipolarCost(R0, f1[j], f2[j], pair_sigma_rad)),
          new ceres::HuberLoss(2.0), phi.data(), t.data());
    }
    problem->SetManifold(t.data(), new ceres::SphereManifold<3>());
  };
  {
    ceres::Problem problem;
    build(&problem, *R_C2_C1);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 30;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) return false;
  }
  // Re-linearised at the solution (phi = 0): the covariance of phi is that of the left
  // perturbation of R_C2_C1 at the estimate.
  *R_C2_C1 = so3::Exp(phi) * *R_C2_C1;
  phi.setZero();
  ceres::Problem problem;
  build(&problem, *R_C2_C1);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {{phi.data(), phi.data()}};
  if (!covariance.Compute(blocks, &problem)) return false;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> C;
  covariance.GetCovarianceBlock(phi.data(), phi.data(), C.data());
  *cov_phi_rad2 = C;
  *t_C2 = t;
  return cov_phi_rad2->allFinite();
}

}  // namespace

Eigen::Matrix3d FitRotationOnly(const std::vector<Eigen::Vector3d>& a,
                                const std::vector<Eigen::Vector3d>& b) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t j = 0; j < a.size(); ++j) H += a[j] * b[j].transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

double EpipolarAngle(const Eigen::Matrix3d& R_C2_C1, const Eigen::Vector3d& t_C2,
                     const Eigen::Vector3d& f1, const Eigen::Vector3d& f2) {
  const Eigen::Vector3d rf1 = R_C2_C1 * f1;
  return EpipolarSine(t_C2.data(), rf1.data(), f2);
}

TwoViewRotation EstimateTwoViewRotation(const std::vector<Eigen::Vector3d>& f1,
                                        const std::vector<Eigen::Vector3d>& f2, double focal_px,
                                        const TdIcpTracksOptions& options) {
  TwoViewRotation out;
  out.pairs = static_cast<int>(std::min(f1.size(), f2.size()));
  if (out.pairs < options.min_tracks) {
    out.why = "too few common tracks (" + std::to_string(out.pairs) + ")";
    return out;
  }
  const double sigma_rad = options.pixel_sigma_px / focal_px;  // one bearing
  const double pair_sigma_rad = std::sqrt(2.0) * sigma_rad;   // both frames' noise
  // Three sigmas of a point's distance from its epipolar line, at least the option's.
  const double threshold_rad =
      std::max(options.ransac_threshold_px, 3.0 * options.pixel_sigma_px) / focal_px;

  // Rotation only, with the pairs farther than max(threshold, 3 median) rejected once.
  Eigen::Matrix3d R_C1_C2 = FitRotationOnly(f1, f2);
  std::vector<double> dist(f1.size());
  for (size_t j = 0; j < f1.size(); ++j) dist[j] = (f1[j] - R_C1_C2 * f2[j]).norm();
  const double cut = std::max(threshold_rad, 3.0 * Median(dist));
  std::vector<Eigen::Vector3d> a, b;
  for (size_t j = 0; j < f1.size(); ++j) {
    if (dist[j] <= cut) {
      a.push_back(f1[j]);
      b.push_back(f2[j]);
    }
  }
  if (static_cast<int>(a.size()) < options.min_tracks) {
    out.why = "too few pairs agree on a rotation (" + std::to_string(a.size()) + ")";
    return out;
  }
  R_C1_C2 = FitRotationOnly(a, b);
  for (size_t j = 0; j < a.size(); ++j) dist[j] = (a[j] - R_C1_C2 * b[j]).norm();
  dist.resize(a.size());
  const double parallax_rad = Median(dist);
  out.parallax_px = parallax_rad * focal_px;
  const Eigen::Matrix3d bearing_cov = BearingCovariance(b, pair_sigma_rad);
  Eigen::Matrix3d rotation_only_cov = bearing_cov;

  if (out.parallax_px >= options.min_parallax_px) {
    // The essential matrix over normalised image points (z > 0: a pinhole's bearings).
    std::vector<cv::Point2d> p1, p2;
    std::vector<int> index;
    for (size_t j = 0; j < f1.size(); ++j) {
      if (f1[j].z() <= 0 || f2[j].z() <= 0) continue;
      p1.emplace_back(f1[j].x() / f1[j].z(), f1[j].y() / f1[j].z());
      p2.emplace_back(f2[j].x() / f2[j].z(), f2[j].y() / f2[j].z());
      index.push_back(static_cast<int>(j));
    }
    try {
      if (static_cast<int>(p1.size()) >= std::max(options.min_tracks, 5)) {
        cv::Mat mask;
        const cv::Mat E = cv::findEssentialMat(p1, p2, 1.0, cv::Point2d(0, 0), cv::RANSAC,
                                               options.ransac_confidence, threshold_rad, mask);
        if (E.rows >= 3 && E.cols == 3) {
          cv::Mat R_cv, t_cv;
          // The cheirality test with a far distance limit: at a small baseline every point
          // is hundreds of baselines away (recoverPose's default limit, 50, rejects them).
          const int good = cv::recoverPose(E.rowRange(0, 3), p1, p2, cv::Mat::eye(3, 3, CV_64F),
                                           R_cv, t_cv, 1e9, mask);
          std::vector<Eigen::Vector3d> g1, g2;
          for (size_t k = 0; k < p1.size(); ++k) {
            if (mask.at<unsigned char>(static_cast<int>(k)) == 0) continue;
            g1.push_back(f1[static_cast<size_t>(index[k])]);
            g2.push_back(f2[static_cast<size_t>(index[k])]);
          }
          Eigen::Matrix3d R_C2_C1;
          Eigen::Vector3d t_C2;
          for (int r = 0; r < 3; ++r) {
            t_C2(r) = t_cv.at<double>(r);
            for (int c = 0; c < 3; ++c) R_C2_C1(r, c) = R_cv.at<double>(r, c);
          }
          Eigen::Matrix3d cov;
          // Kept when most pairs agree with it (RANSAC inliers in front of both cameras).
          // The rotation-only fit absorbs most of a translation's flow (its residual
          // parallax shows only the flow's spread over depths), so the translation is
          // judged by the two rotations' disagreement against the essential's covariance:
          // beyond the chi-square bound the rotation-only fit is biased and the essential
          // rotation is kept; within it the less uncertain of the two, the rotation-only
          // one with the disagreement added as a bias bound (near a pure rotation the
          // translation's direction is free and the essential rotation ill-conditioned).
          if (good >= options.min_tracks &&
              good >= options.min_inlier_fraction * static_cast<double>(f1.size()) &&
              static_cast<int>(g1.size()) >= options.min_tracks &&
              RefineEssentialPose(g1, g2, pair_sigma_rad, &R_C2_C1, &t_C2, &cov)) {
            // R_C1_C2 = R^T Exp(-phi): the right perturbation is -phi, same covariance.
            cov = 0.5 * (cov + cov.transpose());
            const Eigen::Matrix3d R_ess_C1_C2 = R_C2_C1.transpose();
            const Eigen::Vector3d d = so3::Log(R_ess_C1_C2.transpose() * R_C1_C2);
            const double m2 = d.dot(cov.ldlt().solve(d));
            const Eigen::Matrix3d biased_cov = bearing_cov + d * d.transpose();
            if (m2 > kChi2Dof3Bound || cov.trace() < biased_cov.trace()) {
              out.ok = true;
              out.essential = true;
              out.inliers = static_cast<int>(g1.size());
              out.q_C1_C2 = Eigen::Quaterniond(R_ess_C1_C2).normalized();
              out.cov_rad2 = cov;
              return out;
            }
            rotation_only_cov = biased_cov;
          }
        }
      }
    } catch (const cv::Exception&) {
      // degenerate configuration: the rotation-only fit stands
    }
  }
  if (out.parallax_px > options.max_rotation_only_parallax_px) {
    out.why = "no essential matrix, and a rotation leaves " + std::to_string(out.parallax_px) +
              " px of parallax";
    return out;
  }
  out.ok = true;
  out.inliers = static_cast<int>(a.size());
  out.q_C1_C2 = Eigen::Quaterniond(R_C1_C2).normalized();
  out.cov_rad2 = rotation_only_cov;
  return out;
}

}  // namespace tdvio
