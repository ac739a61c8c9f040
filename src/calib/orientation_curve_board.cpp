#include "calib/orientation_curve_board.h"

#include <cmath>
#include <unordered_map>

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "tdvio/core/error.h"
#include "core/option_check.h"
#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {
namespace {

// Analytic cost of one corner (BoardCornerResidual), whitened by the pixel sigma.
class CornerCost final : public ceres::SizedCostFunction<2, 6> {
 public:
  CornerCost(const CameraModel* camera, const Eigen::Matrix3d& R0, const Eigen::Vector3d& p_B,
             const Eigen::Vector2d& uv, double sigma)
      : camera_(camera), R0_(R0), p_B_(p_B), uv_(uv), inv_sigma_(1.0 / sigma) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Matrix<double, 6, 1>> x(parameters[0]);
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 6> J;
    if (!BoardCornerResidual(*camera_, R0_, p_B_, uv_, x, &r, &J)) return false;
    Eigen::Map<Eigen::Vector2d> r_out(residuals);
    r_out = inv_sigma_ * r;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> J_out(jacobians[0]);
      J_out = inv_sigma_ * J;
    }
    return true;
  }

 private:
  const CameraModel* camera_;
  Eigen::Matrix3d R0_;
  Eigen::Vector3d p_B_;
  Eigen::Vector2d uv_;
  double inv_sigma_;
};

}  // namespace

bool BoardCornerResidual(const CameraModel& camera, const Eigen::Matrix3d& R0_C_B,
                         const Eigen::Vector3d& p_B, const Eigen::Vector2d& uv_px,
                         const Eigen::Matrix<double, 6, 1>& x, Eigen::Vector2d* r_px,
                         Eigen::Matrix<double, 2, 6>* d_r_d_x) {
  const Eigen::Vector3d phi = x.head<3>();
  const Eigen::Vector3d v = so3::Exp(phi) * (R0_C_B * p_B);
  const Eigen::Vector3d p_C = v + x.tail<3>();
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> duv_dpc;
  if (!camera.Project(p_C, &uv, d_r_d_x ? &duv_dpc : nullptr)) return false;
  *r_px = uv_px - uv;
  if (d_r_d_x != nullptr) {
    // d(Exp(phi) w)/d phi = -[Exp(phi) w]x J_l(phi) (docs/math/so3.md).
    Eigen::Matrix<double, 3, 6> dpc_dx;
    dpc_dx.leftCols<3>() = -so3::Skew(v) * so3::LeftJacobian(phi);
    dpc_dx.rightCols<3>().setIdentity();
    *d_r_d_x = -duv_dpc * dpc_dx;
  }
  return true;
}

BoardPose EstimateBoardPose(const CameraModel& camera, const std::vector<FeatureObservation>& obs,
                            const std::vector<Landmark>& landmarks,
                            const BoardCurveOptions& options) {
  BoardPose pose;
  std::unordered_map<int64_t, Eigen::Vector3d> by_id;
  for (const Landmark& l : landmarks) by_id[l.id] = l.p_m;
  std::vector<Eigen::Vector3d> p_B;
  std::vector<Eigen::Vector2d> uv;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const FeatureObservation& o : obs) {
    const auto it = by_id.find(o.feature_id);
    Eigen::Vector2d xn;
    if (it == by_id.end() || !camera.Undistort(o.uv_px, &xn)) continue;
    p_B.push_back(it->second);
    uv.push_back(o.uv_px);
    obj.emplace_back(it->second.x(), it->second.y(), it->second.z());
    img.emplace_back(xn.x(), xn.y());
  }
  pose.corners = static_cast<int>(p_B.size());
  if (pose.corners < options.min_corners) return pose;
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                      cv::SOLVEPNP_IPPE)) {
      return pose;
    }
  } catch (const cv::Exception&) {
    return pose;
  }
  const Eigen::Vector3d rv(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Eigen::Matrix3d R0 = so3::Exp(rv);
  Eigen::Matrix<double, 6, 1> x;
  x.setZero();
  x.tail<3>() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  if (!x.allFinite()) return pose;

  auto build = [&](ceres::Problem* problem, const Eigen::Matrix3d& R) {
    for (size_t k = 0; k < p_B.size(); ++k) {
      problem->AddResidualBlock(new CornerCost(&camera, R, p_B[k], uv[k], options.pixel_sigma_px),
                                nullptr, x.data());
    }
  };
  ceres::Problem::Options problem_options;
  {
    ceres::Problem problem(problem_options);
    build(&problem, R0);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = 20;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) return pose;
  }
  // Re-linearise at the solution (phi = 0) so that the covariance of phi is that of the
  // left perturbation of R_C_B at the estimate, i.e. of R_B_C's right perturbation (-phi).
  const Eigen::Matrix3d R_C_B = so3::Exp(x.head<3>()) * R0;
  x.head<3>().setZero();
  ceres::Problem problem(problem_options);
  build(&problem, R_C_B);
  double cost = 0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  pose.rms_px = options.pixel_sigma_px * std::sqrt(2.0 * cost / (2.0 * pose.corners));
  if (!(pose.rms_px <= options.max_rms_px)) return pose;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{x.data(), x.data()}};
  if (!covariance.Compute(blocks, &problem)) return pose;
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> C;
  covariance.GetCovarianceBlock(x.data(), x.data(), C.data());
  pose.q_C_B = Eigen::Quaterniond(R_C_B);
  pose.p_C_B = x.tail<3>();
  pose.rot_cov_rad2 = C.topLeftCorner<3, 3>();
  pose.ok = pose.rot_cov_rad2.allFinite();
  return pose;
}

BoardCurve BuildBoardCurve(const CameraModel& camera, const std::vector<CameraFrame>& frames,
                           const std::vector<Landmark>& landmarks,
                           const BoardCurveOptions& options) {
  const std::string why = CheckOptions(options, "board");
  if (!why.empty()) throw InputError("board curve options: " + why);
  BoardCurve out;
  for (size_t i = 0; i < frames.size(); ++i) {
    const CameraFrame& f = frames[i];
    const BoardPose pose = EstimateBoardPose(camera, f.features, landmarks, options);
    if (!pose.ok) {
      ++out.frames_skipped;
      continue;
    }
    OrientationSample s;
    s.t_ns = f.t_ns;
    s.rho = mrp::FromQuaternion(pose.q_C_B.conjugate());
    s.cov_rad2 = pose.rot_cov_rad2;
    out.curve.push_back(s);
    out.frame_index.push_back(i);
    out.p_C_B_m.push_back(pose.p_C_B);
    ++out.frames_used;
  }
  return out;
}

}  // namespace tdvio
