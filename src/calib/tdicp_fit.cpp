#include "calib/tdicp_fit.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <Eigen/Cholesky>

#include "math/mrp.h"

namespace tdvio {
namespace {

// C(rho) as a quaternion (inverse of eq. 3), for any scalar type.
template <typename T>
Eigen::Quaternion<T> MrpQuaternion(const T* rho) {
  const T s = rho[0] * rho[0] + rho[1] * rho[1] + rho[2] * rho[2];
  const T k = T(2) / (T(1) + s);
  return Eigen::Quaternion<T>((T(1) - s) / (T(1) + s), k * rho[0], k * rho[1], k * rho[2]);
}

// Eq. 19's weighted constraint residual with M_i = P_D + H_i P_S H_i^T evaluated at the
// current R_S_D inside the cost (H_i = R_D_S), so that the cost is exactly invariant along
// directions the pairs do not observe (docs/math/tdicp.md, "The fit").
struct PairCost {
  explicit PairCost(const TdIcpPair* pair) : pair(pair) {}
  template <typename T>
  bool operator()(const T* rho_w, const T* rho_sd, const T* dbg, const T* dtau, T* residual) const {
    const Eigen::Matrix<T, 3, 1> r = TdIcpPairResidual(*pair, rho_w, rho_sd, dbg, dtau);
    const Eigen::Matrix<T, 3, 3> H = MrpQuaternion(rho_sd).toRotationMatrix().transpose();
    const Eigen::Matrix<T, 3, 3> M =
        pair->cov_D_rad2.template cast<T>() + H * pair->cov_S_rad2.template cast<T>() * H.transpose();
    // M = L L^T: the residual L^-1 r has the cost r^T M^-1 r.
    const Eigen::LLT<Eigen::Matrix<T, 3, 3>> llt(M);
    Eigen::Map<Eigen::Matrix<T, 3, 1>> out(residual);
    out = llt.matrixL().solve(r);
    return true;
  }
  const TdIcpPair* pair;
};

}  // namespace

template <typename T>
Eigen::Matrix<T, 3, 1> TdIcpPairResidual(const TdIcpPair& pair, const T* rho_w, const T* rho_sd,
                                         const T* dbg, const T* dtau) {
  const Eigen::Quaternion<T> q_pred =
      MrpQuaternion(rho_w) * pair.q_W_S.cast<T>() * MrpQuaternion(rho_sd);
  Eigen::Matrix<T, 3, 1> d = pair.d_delta_d_bg.cast<T>() * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(dbg);
  // Both corrections are small (first order): Exp(a) Exp(b) ~ Exp(a + b).
  if (dtau != nullptr) d -= pair.rate_D_rad_s.cast<T>() * dtau[0];
  T q_corr[4];  // ceres order w x y z
  ceres::AngleAxisToQuaternion(d.data(), q_corr);
  const Eigen::Quaternion<T> q_meas =
      pair.q_D0_D.cast<T>() * Eigen::Quaternion<T>(q_corr[0], q_corr[1], q_corr[2], q_corr[3]);
  Eigen::Quaternion<T> e = q_pred.conjugate() * q_meas;
  if (e.w() < T(0)) e.coeffs() = -e.coeffs();
  return T(4) * e.vec() / (T(1) + e.w());  // 4 x eq. 3 of the error (eq. 13)
}

template Eigen::Matrix<double, 3, 1> TdIcpPairResidual<double>(const TdIcpPair&, const double*,
                                                               const double*, const double*,
                                                               const double*);

Eigen::Matrix3d EffectiveCovariance(const TdIcpPair& pair, const Eigen::Quaterniond& q_S_D) {
  // R_W_S Exp(delta_S) R_S_D = R_W_S R_S_D Exp(R_D_S delta_S): H = R_D_S.
  const Eigen::Matrix3d H = q_S_D.conjugate().toRotationMatrix();
  return pair.cov_D_rad2 + H * pair.cov_S_rad2 * H.transpose();
}

TdIcpFit FitTdIcpRotations(const std::vector<TdIcpPair>& pairs, const Eigen::Quaterniond& q_D0_W,
                           const Eigen::Quaterniond& q_S_D, const Eigen::Vector3d& dbg_rad_s,
                           bool estimate_bias, int max_iterations, bool estimate_dtau) {
  TdIcpFit fit;
  double dtau = 0.0;
  Eigen::Vector3d rho_w = mrp::FromQuaternion(q_D0_W);
  Eigen::Vector3d rho_sd = mrp::FromQuaternion(q_S_D);
  Eigen::Vector3d dbg = dbg_rad_s;
  if (pairs.size() < 3) return fit;
  ceres::Problem problem;
  for (const TdIcpPair& p : pairs) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PairCost, 3, 3, 3, 3, 1>(new PairCost(&p)),
                             nullptr, rho_w.data(), rho_sd.data(), dbg.data(), &dtau);
  }
  if (!estimate_bias) problem.SetParameterBlockConstant(dbg.data());
  if (!estimate_dtau) problem.SetParameterBlockConstant(&dtau);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.num_threads = 1;
  so.function_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable() || !rho_w.allFinite() || !rho_sd.allFinite()) return fit;
  // Canonical (|rho| <= 1): the same rotations, hence the same cost.
  rho_w = mrp::Canonical(rho_w);
  rho_sd = mrp::Canonical(rho_sd);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;  // a one-axis target leaves a direction unobserved
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{rho_sd.data(), rho_sd.data()}};
  if (estimate_dtau) blocks.push_back({&dtau, &dtau});
  if (covariance.Compute(blocks, &problem)) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> C_rho;
    covariance.GetCovarianceBlock(rho_sd.data(), rho_sd.data(), C_rho.data());
    // Right perturbation from the MRP: delta = B(rho)^-1 d_rho = 16 / (1 + |rho|^2)^2
    // B(rho)^T d_rho (eq. 11 inverted; docs/math/tdicp.md).
    const double n2 = rho_sd.squaredNorm();
    const Eigen::Matrix3d G =
        16.0 / ((1.0 + n2) * (1.0 + n2)) * mrp::KinematicsMatrix(rho_sd).transpose();
    fit.rot_cov_S_D_rad2 = G * Eigen::Matrix3d(C_rho) * G.transpose();
    if (estimate_dtau) covariance.GetCovarianceBlock(&dtau, &dtau, &fit.dtau_var_s2);
  }
  fit.ok = true;
  fit.q_D0_W = mrp::ToQuaternion(rho_w);
  fit.q_S_D = mrp::ToQuaternion(rho_sd);
  fit.dbg_rad_s = dbg;
  fit.dtau_s = dtau;
  return fit;
}

}  // namespace tdvio
