#include "update/window_pose_noise.h"

#include <algorithm>
#include <numeric>

#include <Eigen/LU>

namespace tdvio {

bool WindowPoseNoise(const ImuStateValue& x_s, int64_t t_s_ns, const std::vector<int64_t>& dt_ns,
                     const ImuBuffer& imu, const Propagator& propagator, Eigen::MatrixXd* cov,
                     std::string* why) {
  const int F = static_cast<int>(dt_ns.size());
  cov->setZero(6 * F, 6 * F);
  for (const int64_t dt : dt_ns) {
    if (dt > 0) {
      *why = "window pose noise: a frame after the state's time";
      return false;
    }
  }
  // Latest first; times tau_0 = t_s > tau_1 >= ... (a frame at dt 0 shares tau_0).
  std::vector<int> order(F);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dt_ns[a] > dt_ns[b]; });
  // C[i][j]: covariance of e at the i-th and j-th latest frame (15 x 15 blocks).
  std::vector<std::vector<Matrix15d>> C(F, std::vector<Matrix15d>(F, Matrix15d::Zero()));
  int64_t t_later = t_s_ns;
  for (int i = 0; i < F; ++i) {
    const int64_t t_k = t_s_ns + dt_ns[order[i]];
    if (t_k == t_later) {
      // Same time as the later one (or as t_s): the same error.
      if (i > 0) {
        for (int j = 0; j < i; ++j) C[i][j] = C[i - 1][j];
        C[i][i] = C[i - 1][i - 1];
      }
    } else {
      ImuStateValue x_k;
      PropagationResult pr = propagator.ShiftValue(imu, x_s, t_s_ns, t_k, &x_k);
      if (!pr.ok) {
        *why = "window pose noise: " + pr.message;
        return false;
      }
      ImuStateValue x_end;
      Matrix15d Phi, Q;
      pr = propagator.PredictValue(imu, x_k, t_k, t_later, &x_end, &Phi, &Q);
      if (!pr.ok) {
        *why = "window pose noise: " + pr.message;
        return false;
      }
      const Matrix15d Phi_inv = Phi.inverse();
      const Matrix15d C_later = i > 0 ? C[i - 1][i - 1] : Matrix15d::Zero();
      C[i][i] = Phi_inv * (C_later + Q) * Phi_inv.transpose();
      for (int j = 0; j < i; ++j) C[i][j] = Phi_inv * C[i - 1][j];
      t_later = t_k;
    }
    for (int j = 0; j < i; ++j) C[j][i] = C[i][j].transpose();
  }
  for (int i = 0; i < F; ++i) {
    for (int j = 0; j < F; ++j) {
      cov->block<6, 6>(6 * order[i], 6 * order[j]) = C[i][j].topLeftCorner<6, 6>();
    }
  }
  *cov = 0.5 * (*cov + cov->transpose());
  return true;
}

}  // namespace tdvio
