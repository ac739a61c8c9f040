// The continuous-time motion model of the batch calibration's `spline` motion: a uniform
// cumulative B-spline of order K (degree K - 1) on SO(3) x R^3, split (rotation and position
// separately), and uniform Euclidean B-splines for the IMU biases.
// Derivation, the choice of the split cumulative form over Kalibr's rotation-vector spline,
// and the derivatives: docs/math/batch_calibration.md, "Continuous-time motion (spline)".
//
// Segment s covers [t0 + s dt, t0 + (s + 1) dt) and is set by control points s .. s + K - 1.
// With u = (t - t0) / dt - s and the cumulative basis lambda_j(u) = sum_n Mc(j, n) u^n:
//   R(u) = R_s prod_{j=1}^{K-1} Exp(lambda_j(u) d_j),   d_j = Log(R_{s+j-1}^T R_{s+j})
//   p(u) = p_s + sum_{j=1}^{K-1} lambda_j(u) (p_{s+j} - p_{s+j-1})
//   w_I(u) (body rate) by w_0 = 0, w_j = Exp(lambda_j d_j)^T w_{j-1} + lambda_j'(u) d_j / dt
//   a_B(u) = p''(u) = sum_j lambda_j''(u) (p_{s+j} - p_{s+j-1}) / dt^2
// The evaluator is templated on the scalar so that the cost functions differentiate it with
// Ceres Jets (batch_spline_terms.h); tests/calib/spline_motion_test.cpp checks w and a against
// finite differences of the pose.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {
namespace calib {

/// The uniform B-spline's blending matrix of order k (k x k): the weight of control point
/// s + j at u is sum_n M(j, n) u^n (Qin 2000, "General matrix representations for B-splines").
Eigen::MatrixXd SplineBlendingMatrix(int order);

/// Its cumulative form: Mc(j, n) = sum_{i >= j} M(i, n); row 0 is (1, 0, ..., 0).
Eigen::MatrixXd CumulativeBlendingMatrix(int order);

/// The basis at u and its first two derivatives in u: out(j, d) = d^d/du^d of
/// sum_n M(j, n) u^n, for a blending matrix M of order K (columns: value, first, second).
template <int K, typename T>
Eigen::Matrix<T, K, 3> BasisAt(const Eigen::MatrixXd& M, const T& u) {
  Eigen::Matrix<T, K, 3> out;
  for (int j = 0; j < K; ++j) {
    T v(0.0), d1(0.0), d2(0.0);
    T un(1.0), un1(0.0), un2(0.0);  // u^n, n u^(n-1), n (n-1) u^(n-2)
    for (int n = 0; n < K; ++n) {
      v += M(j, n) * un;
      d1 += M(j, n) * un1;
      d2 += M(j, n) * un2;
      un2 = T(double(n + 1)) * un1;  // (n+1) n u^(n-1) = (n+1) * [n u^(n-1)]
      un1 = T(double(n + 1)) * un;
      un = un * u;
    }
    out(j, 0) = v;
    out(j, 1) = d1;
    out(j, 2) = d2;
  }
  return out;
}

/// Exp of a rotation vector as a unit quaternion, for Jets too (Taylor near 0).
template <typename T>
Eigen::Quaternion<T> SplineExp(const Eigen::Matrix<T, 3, 1>& v) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T th2 = v.squaredNorm();
  if (th2 < T(1e-12)) {
    const Eigen::Matrix<T, 3, 1> h = v * (T(0.5) - th2 / T(48.0));
    return Eigen::Quaternion<T>(T(1.0) - th2 / T(8.0), h.x(), h.y(), h.z());
  }
  const T th = sqrt(th2);
  const Eigen::Matrix<T, 3, 1> h = v * (sin(th / T(2.0)) / th);
  return Eigen::Quaternion<T>(cos(th / T(2.0)), h.x(), h.y(), h.z());
}

/// Log of a unit quaternion as a rotation vector (|angle| <= pi), for Jets too.
template <typename T>
Eigen::Matrix<T, 3, 1> SplineLog(const Eigen::Quaternion<T>& q_in) {
  using std::atan2;
  using std::sqrt;
  Eigen::Quaternion<T> q = q_in;
  if (q.w() < T(0.0)) q.coeffs() = -q.coeffs();
  const Eigen::Matrix<T, 3, 1> vec = q.vec();
  const T n2 = vec.squaredNorm();
  if (n2 < T(1e-12)) return vec * (T(2.0) / q.w()) * (T(1.0) - n2 / (T(3.0) * q.w() * q.w()));
  const T n = sqrt(n2);
  return vec * (T(2.0) * atan2(n, q.w()) / n);
}

/// The pose of the spline and its derivatives at one time.
template <typename T>
struct SplineState {
  Eigen::Quaternion<T> q_B_I;
  Eigen::Matrix<T, 3, 1> p_B_I;
  Eigen::Matrix<T, 3, 1> v_B_I;     ///< dp/dt [m/s]
  Eigen::Matrix<T, 3, 1> a_B;       ///< d2p/dt2 [m/s^2]
  Eigen::Matrix<T, 3, 1> w_I;       ///< body angular rate [rad/s]
};

/// The spline of order K on one segment: control points q[j], p[j] (j = 0 .. K-1, i.e.
/// s .. s + K - 1), the cumulative blending matrix Mc of order K, u (may be a Jet: the time
/// offset enters through it), the knot spacing dt_s.
template <int K, typename T>
SplineState<T> EvaluateSplineSegment(const std::array<Eigen::Quaternion<T>, K>& q,
                                     const std::array<Eigen::Matrix<T, 3, 1>, K>& p,
                                     const Eigen::MatrixXd& Mc, const T& u, double dt_s) {
  const Eigen::Matrix<T, K, 3> lam = BasisAt<K, T>(Mc, u);
  SplineState<T> x;
  x.q_B_I = q[0];
  x.p_B_I = p[0];
  x.v_B_I.setZero();
  x.a_B.setZero();
  x.w_I.setZero();
  const T inv_dt(1.0 / dt_s);
  for (int j = 1; j < K; ++j) {
    const Eigen::Matrix<T, 3, 1> d = SplineLog<T>(q[j - 1].conjugate() * q[j]);
    const Eigen::Quaternion<T> A = SplineExp<T>(Eigen::Matrix<T, 3, 1>(d * lam(j, 0)));
    x.q_B_I = x.q_B_I * A;
    x.w_I = A.conjugate() * x.w_I + d * (lam(j, 1) * inv_dt);
    const Eigen::Matrix<T, 3, 1> dp = p[j] - p[j - 1];
    x.p_B_I += dp * lam(j, 0);
    x.v_B_I += dp * (lam(j, 1) * inv_dt);
    x.a_B += dp * (lam(j, 2) * inv_dt * inv_dt);
  }
  return x;
}

/// Where time t_s falls on a uniform spline of `segments` segments starting at t0 = 0
/// (times relative to the spline's epoch): the segment (clamped to the spline) and u
/// (inside [0, 1) unless t is outside the spline).
struct SplinePlace {
  int segment = 0;
  double u = 0;
};
SplinePlace PlaceOnSpline(double t_s, double dt_s, int segments);

/// A uniform cumulative pose spline in doubles (seeding, the result's trajectory, tests):
/// control points q_B_I, p_B_I; `order` 4 or 6; time relative to epoch_ns.
struct PoseSpline {
  int order = 6;
  int64_t epoch_ns = 0;
  double dt_s = 0.01;
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;

  int segments() const { return static_cast<int>(q.size()) - order + 1; }
  /// The state at IMU time t_ns (clamped to the spline's segments).
  SplineState<double> Evaluate(int64_t t_ns) const;
  /// The time [s after epoch] that control point j is centred on.
  double ControlTime(int j) const { return (j - 0.5 * (order - 2)) * dt_s; }
};

/// A uniform Euclidean B-spline of R^6 (gyro bias, accelerometer bias) of the same form.
struct BiasSpline {
  int order = 6;
  int64_t epoch_ns = 0;
  double dt_s = 0.02;
  std::vector<Eigen::Matrix<double, 6, 1>> c;  ///< [bg (3), ba (3)] per control point

  int segments() const { return static_cast<int>(c.size()) - order + 1; }
  Eigen::Matrix<double, 6, 1> Evaluate(int64_t t_ns) const;
};

}  // namespace calib
}  // namespace tdvio
