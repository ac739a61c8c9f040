#include "calib/spline_motion.h"

#include <algorithm>
#include <stdexcept>

namespace tdvio {
namespace calib {

namespace {

double Binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

double Factorial(int n) {
  double r = 1.0;
  for (int i = 2; i <= n; ++i) r *= i;
  return r;
}

template <int K>
SplineState<double> EvaluatePose(const PoseSpline& s, double t_s) {
  const SplinePlace at = PlaceOnSpline(t_s, s.dt_s, s.segments());
  std::array<Eigen::Quaterniond, K> q;
  std::array<Eigen::Vector3d, K> p;
  for (int j = 0; j < K; ++j) {
    q[j] = s.q[at.segment + j];
    p[j] = s.p[at.segment + j];
  }
  return EvaluateSplineSegment<K, double>(q, p, CumulativeBlendingMatrix(K), at.u, s.dt_s);
}

}  // namespace

Eigen::MatrixXd SplineBlendingMatrix(int k) {
  // M(j, n) = C(k-1, n) / (k-1)! sum_{s=j}^{k-1} (-1)^(s-j) C(k, s-j) (k-1-s)^(k-1-n).
  Eigen::MatrixXd M(k, k);
  for (int j = 0; j < k; ++j) {
    for (int n = 0; n < k; ++n) {
      double sum = 0;
      for (int s = j; s < k; ++s) {
        const double sign = ((s - j) % 2 == 0) ? 1.0 : -1.0;
        sum += sign * Binomial(k, s - j) * std::pow(double(k - 1 - s), double(k - 1 - n));
      }
      M(j, n) = Binomial(k - 1, n) / Factorial(k - 1) * sum;
    }
  }
  return M;
}

Eigen::MatrixXd CumulativeBlendingMatrix(int k) {
  const Eigen::MatrixXd M = SplineBlendingMatrix(k);
  Eigen::MatrixXd Mc = M;
  for (int j = k - 2; j >= 0; --j) Mc.row(j) = Mc.row(j + 1) + M.row(j);
  return Mc;
}

SplinePlace PlaceOnSpline(double t_s, double dt_s, int segments) {
  SplinePlace at;
  const double x = t_s / dt_s;
  at.segment = std::clamp(static_cast<int>(std::floor(x)), 0, std::max(0, segments - 1));
  at.u = x - at.segment;
  return at;
}

SplineState<double> PoseSpline::Evaluate(int64_t t_ns) const {
  if (segments() < 1) throw std::logic_error("PoseSpline: fewer control points than its order");
  const double t_s = 1e-9 * static_cast<double>(t_ns - epoch_ns);
  switch (order) {
    case 4: return EvaluatePose<4>(*this, t_s);
    case 6: return EvaluatePose<6>(*this, t_s);
    default: break;
  }
  throw std::logic_error("PoseSpline: order must be 4 or 6");
}

Eigen::Matrix<double, 6, 1> BiasSpline::Evaluate(int64_t t_ns) const {
  if (segments() < 1) throw std::logic_error("BiasSpline: fewer control points than its order");
  const double t_s = 1e-9 * static_cast<double>(t_ns - epoch_ns);
  const SplinePlace at = PlaceOnSpline(t_s, dt_s, segments());
  const Eigen::MatrixXd M = SplineBlendingMatrix(order);
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (int j = 0; j < order; ++j) {
    double w = 0, un = 1;
    for (int n = 0; n < order; ++n, un *= at.u) w += M(j, n) * un;
    b += w * c[at.segment + j];
  }
  return b;
}

}  // namespace calib
}  // namespace tdvio
