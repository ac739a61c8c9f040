#include "calib/batch_spline_terms.h"

#include <array>

#include <Eigen/Eigenvalues>
#include <ceres/jet.h>

#include "calib/batch_ceres_terms.h"
#include "calib/spline_motion.h"

namespace tdvio {
namespace calib {

using Eigen::Map, Eigen::Matrix, Eigen::Quaterniond, Eigen::RowMajor, Eigen::Vector3d;

namespace {

// The K knots of a segment as Jets seeded on their tangents: q Exp(dtheta) to first order
// (exact for a first derivative), p + dp; knot j's tangent is dimension 6 j .. 6 j + 5.
template <int K, int N>
void SeedKnots(double const* const* knots, std::array<Eigen::Quaternion<ceres::Jet<double, N>>, K>* q,
               std::array<Matrix<ceres::Jet<double, N>, 3, 1>, K>* p) {
  using J = ceres::Jet<double, N>;
  for (int j = 0; j < K; ++j) {
    const Map<const Quaterniond> qd(knots[j]);
    Eigen::Quaternion<J> d(J(1.0), J(0.0, 6 * j) * 0.5, J(0.0, 6 * j + 1) * 0.5,
                           J(0.0, 6 * j + 2) * 0.5);
    (*q)[j] = qd.cast<J>() * d;
    for (int i = 0; i < 3; ++i) (*p)[j][i] = J(knots[j][4 + i], 6 * j + 3 + i);
  }
}

// The K knots of a segment in doubles.
template <int K>
void LoadKnots(double const* const* knots, std::array<Quaterniond, K>* q,
               std::array<Vector3d, K>* p) {
  for (int j = 0; j < K; ++j) {
    (*q)[j] = Map<const Quaterniond>(knots[j]);
    (*p)[j] = Map<const Vector3d>(knots[j] + 4);
  }
}

// The derivative of the right-tangent of q (at its own value) and of p: 6 x N.
template <int N>
Matrix<double, 6, N> PoseTangentJacobian(const Eigen::Quaternion<ceres::Jet<double, N>>& q,
                                         const Matrix<ceres::Jet<double, N>, 3, 1>& p) {
  using J = ceres::Jet<double, N>;
  const Eigen::Quaternion<J> q0(J(q.w().a), J(q.x().a), J(q.y().a), J(q.z().a));
  const Eigen::Quaternion<J> dq = q0.conjugate() * q;  // identity + (dtheta / 2) to first order
  Matrix<double, 6, N> D;
  for (int i = 0; i < 3; ++i) {
    D.row(i) = 2.0 * dq.vec()[i].v.transpose();
    D.row(3 + i) = p[i].v.transpose();
  }
  return D;
}

// A tangent Jacobian (rows x 6) into a pose block's lifted ambient layout (rows x 7).
template <int R>
void WritePoseBlock(const Matrix<double, R, 6>& Jt, double* out) {
  Map<Matrix<double, R, 7, RowMajor>> J(out);
  J.template leftCols<3>() = Jt.template leftCols<3>();
  J.col(3).setZero();
  J.template rightCols<3>() = Jt.template rightCols<3>();
}

}  // namespace

template <int K>
void SplineFramePose<K>::Evaluate(double const* const* parameters, Quaterniond* q_B_I,
                                  Vector3d* p_B_I, Jacobian* D) const {
  std::array<double, 7 * K + 1> key;
  for (int j = 0; j < K; ++j) std::copy(parameters[j], parameters[j] + 7, key.begin() + 7 * j);
  key[7 * K] = parameters[K + 1][0];
  std::lock_guard<std::mutex> lock(mutex_);
  const bool hit = valid_ && key == key_ && (D == nullptr || has_jacobian_);
  if (!hit) {
    const double td_s = key[7 * K];
    const double u = at_.u + (td_s - td_lin_s_) / at_.dt_s;
    if (D == nullptr) {
      std::array<Quaterniond, K> q;
      std::array<Vector3d, K> p;
      LoadKnots<K>(parameters, &q, &p);
      const SplineState<double> x = EvaluateSplineSegment<K, double>(q, p, *Mc_, u, at_.dt_s);
      q_ = x.q_B_I.normalized();
      p_ = x.p_B_I;
      has_jacobian_ = false;
    } else {
      using J = ceres::Jet<double, kCols>;
      std::array<Eigen::Quaternion<J>, K> q;
      std::array<Matrix<J, 3, 1>, K> p;
      SeedKnots<K, kCols>(parameters, &q, &p);
      J u_jet(u);
      u_jet.v[6 * K] = 1.0 / at_.dt_s;  // du / dtd
      const SplineState<J> x = EvaluateSplineSegment<K, J>(q, p, *Mc_, u_jet, at_.dt_s);
      q_ = Quaterniond(x.q_B_I.w().a, x.q_B_I.x().a, x.q_B_I.y().a, x.q_B_I.z().a).normalized();
      for (int i = 0; i < 3; ++i) p_[i] = x.p_B_I[i].a;
      D_ = PoseTangentJacobian<kCols>(x.q_B_I, x.p_B_I);
      has_jacobian_ = true;
    }
    key_ = key;
    valid_ = true;
  }
  *q_B_I = q_;
  *p_B_I = p_;
  if (D != nullptr) *D = D_;
}

template <int K>
SplineCornerCost<K>::SplineCornerCost(const CameraModel* camera, const SplineFramePose<K>* pose,
                                      const Vector3d& p_B, const Eigen::Vector2d& uv_px,
                                      double sigma_px)
    : camera_(camera), pose_(pose), inv_sigma_(1.0 / sigma_px) {
  m_.p_B = p_B;
  m_.uv_px = uv_px;
  for (int j = 0; j < K; ++j) mutable_parameter_block_sizes()->push_back(7);
  mutable_parameter_block_sizes()->push_back(7);
  mutable_parameter_block_sizes()->push_back(1);
  set_num_residuals(2);
}

template <int K>
bool SplineCornerCost<K>::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  constexpr int N = SplineFramePose<K>::kCols;
  const bool want = jacobians != nullptr;
  NodeState x;  // the pose at the capture time (no first-order move: dt = 0 below)
  typename SplineFramePose<K>::Jacobian D;
  pose_->Evaluate(parameters, &x.q_B_I, &x.p_B_I, want ? &D : nullptr);
  const Map<const Quaterniond> q_C_I(parameters[K]);
  const Map<const Vector3d> p_C_I(parameters[K] + 4);
  const double td_s = parameters[K + 1][0];
  CornerMeasurement m = m_;
  m.td_lin_s = td_s;
  Eigen::Vector2d r;
  Matrix<double, 2, 6> J_pose, J_ext;
  if (!ReprojectionResidual(*camera_, m, x, Quaterniond(q_C_I), Vector3d(p_C_I), td_s, &r,
                            want ? &J_pose : nullptr, nullptr, want ? &J_ext : nullptr,
                            nullptr)) {
    return false;  // behind the camera: Ceres rejects the step
  }
  residuals[0] = inv_sigma_ * r[0];
  residuals[1] = inv_sigma_ * r[1];
  if (!want) return true;
  const Matrix<double, 2, N> Jr = inv_sigma_ * J_pose * D;
  for (int j = 0; j < K; ++j) {
    if (jacobians[j] != nullptr) {
      WritePoseBlock<2>(Matrix<double, 2, 6>(Jr.template middleCols<6>(6 * j)), jacobians[j]);
    }
  }
  if (jacobians[K] != nullptr) WritePoseBlock<2>(Matrix<double, 2, 6>(inv_sigma_ * J_ext), jacobians[K]);
  if (jacobians[K + 1] != nullptr) {
    jacobians[K + 1][0] = Jr(0, 6 * K);
    jacobians[K + 1][1] = Jr(1, 6 * K);
  }
  return true;
}

template <int K>
SplineImuCost<K>::SplineImuCost(const Vector3d& w_m, const Vector3d& a_m, double gyro_sigma,
                                double accel_sigma, double gravity_mps2,
                                const Eigen::MatrixXd* Mc, const SplineAt& pose_at,
                                const Eigen::MatrixXd& M_bias, double bias_u)
    : w_m_(w_m),
      a_m_(a_m),
      inv_sigma_g_(1.0 / gyro_sigma),
      inv_sigma_a_(1.0 / accel_sigma),
      gravity_mps2_(gravity_mps2),
      Mc_(Mc),
      at_(pose_at) {
  bias_weights_ = BasisAt<K, double>(M_bias, bias_u).col(0);
  for (int j = 0; j < K; ++j) mutable_parameter_block_sizes()->push_back(7);
  for (int j = 0; j < K; ++j) mutable_parameter_block_sizes()->push_back(6);
  mutable_parameter_block_sizes()->push_back(4);
  set_num_residuals(6);
}

template <int K>
template <typename T>
Matrix<T, 6, 1> SplineImuCost<K>::ImuSampleResidual(const std::array<Eigen::Quaternion<T>, K>& q,
                                                    const std::array<Matrix<T, 3, 1>, K>& p,
                                                    const T& u, const Matrix<double, 6, 1>& b,
                                                    const Vector3d& g_B,
                                                    Eigen::Quaternion<T>* q_B_I) const {
  const SplineState<T> s = EvaluateSplineSegment<K, T>(q, p, *Mc_, u, at_.dt_s);
  const Matrix<T, 3, 1> f_I = s.q_B_I.conjugate() * (s.a_B - g_B.cast<T>());
  Matrix<T, 6, 1> r;
  r.template head<3>() = (s.w_I + b.head<3>().cast<T>() - w_m_.cast<T>()) * T(inv_sigma_g_);
  r.template tail<3>() = (f_I + b.tail<3>().cast<T>() - a_m_.cast<T>()) * T(inv_sigma_a_);
  *q_B_I = s.q_B_I;
  return r;
}

template <int K>
bool SplineImuCost<K>::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  Matrix<double, 6, 1> b = Matrix<double, 6, 1>::Zero();
  for (int j = 0; j < K; ++j) b += bias_weights_[j] * Map<const Matrix<double, 6, 1>>(parameters[K + j]);
  Matrix<double, 3, 2> d_g_d_delta;
  const Vector3d g_B = GravityInBoard(parameters[2 * K], gravity_mps2_, &d_g_d_delta);
  if (jacobians == nullptr) {
    std::array<Quaterniond, K> q;
    std::array<Vector3d, K> p;
    LoadKnots<K>(parameters, &q, &p);
    Quaterniond q_B_I;
    const Matrix<double, 6, 1> r = ImuSampleResidual<double>(q, p, at_.u, b, g_B, &q_B_I);
    for (int i = 0; i < 6; ++i) residuals[i] = r[i];
    return true;
  }
  constexpr int N = 6 * K;
  using J = ceres::Jet<double, N>;
  std::array<Eigen::Quaternion<J>, K> q;
  std::array<Matrix<J, 3, 1>, K> p;
  SeedKnots<K, N>(parameters, &q, &p);
  Eigen::Quaternion<J> q_jet;
  const Matrix<J, 6, 1> r = ImuSampleResidual<J>(q, p, J(at_.u), b, g_B, &q_jet);
  const Eigen::Quaterniond q_B_I(q_jet.w().a, q_jet.x().a, q_jet.y().a, q_jet.z().a);
  for (int i = 0; i < 6; ++i) residuals[i] = r[i].a;
  for (int j = 0; j < K; ++j) {
    if (jacobians[j] == nullptr) continue;
    Matrix<double, 6, 6> Jt;
    for (int i = 0; i < 6; ++i) Jt.row(i) = r[i].v.template segment<6>(6 * j).transpose();
    WritePoseBlock<6>(Jt, jacobians[j]);
  }
  for (int j = 0; j < K; ++j) {
    if (jacobians[K + j] == nullptr) continue;
    Map<Matrix<double, 6, 6, RowMajor>> Jb(jacobians[K + j]);
    Jb.setZero();
    Jb.template topLeftCorner<3, 3>().diagonal().setConstant(bias_weights_[j] * inv_sigma_g_);
    Jb.template bottomRightCorner<3, 3>().diagonal().setConstant(bias_weights_[j] * inv_sigma_a_);
  }
  if (jacobians[2 * K] != nullptr) {
    Map<Matrix<double, 6, 4, RowMajor>> Jg(jacobians[2 * K]);
    Jg.setZero();
    const Eigen::Matrix3d R_I_B = q_B_I.normalized().conjugate().toRotationMatrix();
    Jg.template bottomLeftCorner<3, 2>() = -inv_sigma_a_ * R_I_B * d_g_d_delta;
  }
  return true;
}

SplineBiasWalkCost::SplineBiasWalkCost(int order, double dt_s, double gyro_random_walk,
                                       double accel_random_walk)
    : order_(order) {
  // Gram matrix of the basis' u-derivative: G(j, l) = int_0^1 B'_j(u) B'_l(u) du, from the
  // blending matrix' polynomial coefficients; int ||db/dt||^2 dt = c^T G c / dt per axis.
  const Eigen::MatrixXd M = SplineBlendingMatrix(order);
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(order, order);  // coefficients of B'_j
  for (int j = 0; j < order; ++j) {
    for (int n = 1; n < order; ++n) D(j, n - 1) = n * M(j, n);
  }
  Eigen::MatrixXd H(order, order);  // int u^a u^b du
  for (int a = 0; a < order; ++a) {
    for (int c = 0; c < order; ++c) H(a, c) = 1.0 / (a + c + 1);
  }
  const Eigen::MatrixXd G = D * H * D.transpose() / dt_s;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (G + G.transpose()));
  // G is singular (a constant bias has no derivative): its null direction, the smallest
  // eigenvalue's, gives no residual, so that the residuals count what the prior informs.
  const Eigen::MatrixXd W = es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
                            es.eigenvectors().transpose();
  W_ = W.bottomRows(order - 1);
  inv_sigma_.head<3>().setConstant(1.0 / gyro_random_walk);
  inv_sigma_.tail<3>().setConstant(1.0 / accel_random_walk);
  for (int j = 0; j < order; ++j) mutable_parameter_block_sizes()->push_back(6);
  set_num_residuals(6 * (order - 1));
}

bool SplineBiasWalkCost::Evaluate(double const* const* parameters, double* residuals,
                                  double** jacobians) const {
  // Residual a (order - 1) + i = inv_sigma_a sum_j W(i, j) c_j[a].
  const int rows = order_ - 1;
  for (int a = 0; a < 6; ++a) {
    for (int i = 0; i < rows; ++i) {
      double v = 0;
      for (int j = 0; j < order_; ++j) v += W_(i, j) * parameters[j][a];
      residuals[a * rows + i] = inv_sigma_[a] * v;
    }
  }
  if (jacobians == nullptr) return true;
  for (int j = 0; j < order_; ++j) {
    if (jacobians[j] == nullptr) continue;
    Map<Eigen::Matrix<double, Eigen::Dynamic, 6, RowMajor>> Jj(jacobians[j], 6 * rows, 6);
    Jj.setZero();
    for (int a = 0; a < 6; ++a) {
      for (int i = 0; i < rows; ++i) Jj(a * rows + i, a) = inv_sigma_[a] * W_(i, j);
    }
  }
  return true;
}

template class SplineFramePose<4>;
template class SplineFramePose<6>;
template class SplineCornerCost<4>;
template class SplineCornerCost<6>;
template class SplineImuCost<4>;
template class SplineImuCost<6>;

}  // namespace calib
}  // namespace tdvio
