#include "update/pnp_consistency.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "tdvio/core/error.h"
#include "core/option_check.h"

namespace tdvio {

std::string PnpConsistencyOptions::validate() const { return CheckOptions(*this); }

bool IsPlanar(const std::vector<Eigen::Vector3d>& p) {
  if (p.size() < 3) return true;
  Eigen::MatrixXd X(p.size(), 3);
  for (size_t i = 0; i < p.size(); ++i) X.row(i) = p[i].transpose();
  const Eigen::MatrixXd Xc = X.rowwise() - X.colwise().mean();
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::MatrixXd>(Xc).singularValues();
  return sv(2) < 1e-6 * std::max(1e-12, sv(0));
}

PnpConsistencyResult CheckPnpConsistency(const std::vector<Eigen::Vector3d>& p_M,
                                         const std::vector<Eigen::Vector2d>& xn,
                                         double focal_px, double pixel_sigma_px,
                                         const PnpConsistencyOptions& options) {
  if (!(std::isfinite(pixel_sigma_px) && pixel_sigma_px > 0.0)) {
    throw InputError("CheckPnpConsistency: pixel_sigma_px must be finite and > 0 (got " +
                     std::to_string(pixel_sigma_px) + ")");
  }
  if (p_M.size() != xn.size()) {
    throw InputError("CheckPnpConsistency: " + std::to_string(p_M.size()) + " landmarks but " +
                     std::to_string(xn.size()) + " observations");
  }
  PnpConsistencyResult out;
  out.inlier.assign(p_M.size(), true);
  const int n = static_cast<int>(p_M.size());
  if (n < options.min_observations || !(focal_px > 0.0)) return out;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  obj.reserve(n);
  img.reserve(n);
  for (int i = 0; i < n; ++i) {
    obj.emplace_back(p_M[i].x(), p_M[i].y(), p_M[i].z());
    img.emplace_back(xn[i].x(), xn[i].y());
  }
  // RANSAC's inlier radius: the gate's radius for pixel noise alone.
  const double gate = -2.0 * std::log(1.0 - options.probability);  // chi2 quantile, 2 dof
  const double threshold = pixel_sigma_px * std::sqrt(gate) / focal_px;
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  bool ok = false;
  try {
    // Planar maps (a board) by IPPE on 5-point samples (its final fit stays IPPE); general
    // maps by AP3P on 4-point samples.
    ok = cv::solvePnPRansac(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec,
                            false, options.max_iterations, static_cast<float>(threshold),
                            options.confidence, inliers,
                            IsPlanar(p_M) ? cv::SOLVEPNP_IPPE : cv::SOLVEPNP_AP3P);
  } catch (const cv::Exception&) {
    ok = false;  // degenerate configuration: no decision
  }
  if (!ok || static_cast<double>(inliers.size()) < options.min_inlier_fraction * n) return out;
  // Refine on the inliers by Levenberg-Marquardt (RANSAC's own refinement after AP3P is EPnP,
  // poor on planar boards), then re-test every observation against that pose.
  std::vector<cv::Point3d> obj_in;
  std::vector<cv::Point2d> img_in;
  for (int i : inliers) {
    obj_in.push_back(obj[i]);
    img_in.push_back(img[i]);
  }
  try {
    cv::solvePnPRefineLM(obj_in, img_in, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec);
  } catch (const cv::Exception&) {
    return out;
  }
  // Test every observation against that pose with the covariance of a prediction: pixel
  // noise plus the pose's own uncertainty from the inliers' fit,
  // S_i = sigma^2 (I + J_i (J_in^T J_in)^-1 J_i^T) (J: d projection / d (rvec, tvec)). With
  // few observations the pose is weakly determined and a good point left out of the fit can
  // be several sigma off; S_i accounts for it.
  std::vector<cv::Point2d> proj;
  cv::Mat J;
  cv::projectPoints(obj, rvec, tvec, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), proj, J);
  std::vector<Eigen::Matrix<double, 2, 6>> Ji(n);
  for (int i = 0; i < n; ++i) {
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 6; ++c) Ji[i](r, c) = J.at<double>(2 * i + r, c);
  }
  Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
  for (int i : inliers) JtJ += Ji[i].transpose() * Ji[i];
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(JtJ);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return out;
  const Eigen::Matrix<double, 6, 6> JtJ_inv = ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
  const double sigma = pixel_sigma_px / focal_px;
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  int outliers = 0;
  for (int i = 0; i < n; ++i) {
    const cv::Mat pc = R * cv::Mat(obj[i]) + tvec;
    const bool in_front = pc.at<double>(2) > 0.0;
    const Eigen::Vector2d r(img[i].x - proj[i].x, img[i].y - proj[i].y);
    const Eigen::Matrix2d S =
        sigma * sigma * (Eigen::Matrix2d::Identity() + Ji[i] * JtJ_inv * Ji[i].transpose());
    const double d2 = r.dot(S.ldlt().solve(r));
    out.inlier[i] = in_front && std::isfinite(d2) && d2 <= gate;
    outliers += out.inlier[i] ? 0 : 1;
  }
  if (static_cast<double>(n - outliers) < options.min_inlier_fraction * n) {
    out.inlier.assign(n, true);
    return out;
  }
  out.checked = true;
  out.outliers = outliers;
  return out;
}

}  // namespace tdvio
