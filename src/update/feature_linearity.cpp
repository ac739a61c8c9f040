#include "update/feature_linearity.h"

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace tdvio {

double FeatureRelativeSigma(const State& state, const MsckfFeatureSystem& system,
                            double sigma_px) {
  // docs/math/msckf.md, "Low-parallax tracks": the feature's covariance from the pixel
  // noise alone is sigma^2 (H_f^T H_f)^-1; its largest axis is sigma / sqrt(lambda_min).
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (system.clone_keys.empty()) return kInf;
  const double lambda_min = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(
                                system.H_f_gram, Eigen::EigenvaluesOnly)
                                .eigenvalues()(0);
  if (!(lambda_min > 0.0)) return kInf;
  Eigen::Matrix3d R_C_G;
  Eigen::Vector3d p_G_C;
  if (!CameraOfClone(state, system.clone_keys.back(), &R_C_G, &p_G_C)) return kInf;
  const double distance_m = (system.p_G_f - p_G_C).norm();
  if (!(distance_m > 0.0)) return kInf;
  return sigma_px / std::sqrt(lambda_min) / distance_m;
}

bool PixelHessianWrtCameraPoint(const CameraModel& camera, const Eigen::Vector3d& p_C,
                                std::vector<Eigen::Matrix3d>* d2uv_dpc2, double min_depth_m) {
  const double h = 1e-4 * std::abs(p_C.z());
  d2uv_dpc2->assign(2, Eigen::Matrix3d::Zero());
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J_plus, J_minus;
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3d p = p_C;
    p(a) += h;
    if (!camera.Project(p, &uv, &J_plus, min_depth_m)) return false;
    p(a) -= 2.0 * h;
    if (!camera.Project(p, &uv, &J_minus, min_depth_m)) return false;
    // Column a of the Hessian of each coordinate: d/dp_a of the Jacobian's row.
    const Eigen::Matrix<double, 2, 3> dJ = (J_plus - J_minus) / (2.0 * h);
    for (int j = 0; j < 2; ++j) (*d2uv_dpc2)[j].row(a) = dJ.row(j);
  }
  for (Eigen::Matrix3d& A : *d2uv_dpc2) A = 0.5 * (A + A.transpose()).eval();
  return true;
}

Eigen::MatrixXd SecondOrderRestCovariance(const std::vector<Eigen::Matrix3d>& A,
                                          const Eigen::Matrix3d& P) {
  const int n = static_cast<int>(A.size());
  std::vector<Eigen::Matrix3d> AP(n);
  Eigen::VectorXd tr(n);
  for (int i = 0; i < n; ++i) {
    AP[i] = A[i] * P;
    tr(i) = AP[i].trace();
  }
  Eigen::MatrixXd S(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) {
      // tr(A_i P A_j P) = sum of the elementwise product of AP_i and (AP_j)^T.
      const double t2 = AP[i].cwiseProduct(AP[j].transpose()).sum();
      S(i, j) = S(j, i) = 0.25 * (tr(i) * tr(j) + 2.0 * t2);
    }
  }
  return S;
}

bool FeaturePixelHessians(const State& state, const CameraModel& camera,
                          const MsckfFeatureSystem& system,
                          std::vector<Eigen::Matrix3d>* d2uv_dpf2, double min_depth_m) {
  d2uv_dpf2->clear();
  d2uv_dpf2->reserve(2 * system.clone_keys.size());
  std::vector<Eigen::Matrix3d> A_C;
  for (int64_t t : system.clone_keys) {
    Eigen::Matrix3d R_C_G;
    Eigen::Vector3d p_G_C;
    if (!CameraOfClone(state, t, &R_C_G, &p_G_C)) return false;
    // p_C = R_C_G (p_G_f - p_G_C): d^2 uv / dp_G_f^2 = R_C_G^T (d^2 uv / dp_C^2) R_C_G.
    if (!PixelHessianWrtCameraPoint(camera, R_C_G * (system.p_G_f - p_G_C), &A_C, min_depth_m)) {
      return false;
    }
    for (const Eigen::Matrix3d& A : A_C) d2uv_dpf2->push_back(R_C_G.transpose() * A * R_C_G);
  }
  return true;
}

bool WhitenBySecondOrderRest(const State& state, const CameraModel& camera, double sigma_px,
                             double scale, MsckfFeatureSystem* system, double min_depth_m) {
  const int rows = static_cast<int>(system->r.size());
  if (rows != 2 * static_cast<int>(system->clone_keys.size())) return false;
  Eigen::LDLT<Eigen::Matrix3d> gram(system->H_f_gram);
  if (gram.info() != Eigen::Success || !(gram.vectorD().minCoeff() > 0.0)) return false;
  const double sigma2 = sigma_px * sigma_px;
  const Eigen::Matrix3d P_f = sigma2 * gram.solve(Eigen::Matrix3d::Identity());
  std::vector<Eigen::Matrix3d> A;
  if (!FeaturePixelHessians(state, camera, *system, &A, min_depth_m)) return false;
  Eigen::MatrixXd R = scale * SecondOrderRestCovariance(A, P_f);
  R.diagonal().array() += sigma2;
  Eigen::LLT<Eigen::MatrixXd> llt(R);
  if (llt.info() != Eigen::Success) return false;
  // W = sigma L^-1 (R = L L^T): W R W^T = sigma^2 I.
  const auto L = llt.matrixL();
  system->H_x = sigma_px * L.solve(system->H_x);
  system->H_f = sigma_px * L.solve(system->H_f);
  system->r = sigma_px * L.solve(system->r);
  return true;
}

}  // namespace tdvio
