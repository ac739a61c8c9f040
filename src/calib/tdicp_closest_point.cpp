#include "calib/tdicp_closest_point.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {

double GeodesicDistance(const Eigen::Vector3d& rho_a, const Eigen::Vector3d& rho_b) {
  const Eigen::Vector3d sigma = mrp::Compose(mrp::Inverse(rho_a), rho_b);  // eq. 13
  return 4.0 * std::atan(sigma.norm());                                    // eq. 14
}

CurveView::CurveView(const OrientationCurve& c, int64_t epoch_ns) : curve(&c) {
  t_s.reserve(c.size());
  q.reserve(c.size());
  for (const OrientationSample& s : c) {
    t_s.push_back(1e-9 * static_cast<double>(s.t_ns - epoch_ns));
    q.push_back(mrp::ToQuaternion(s.rho));
  }
}

size_t CurveView::LowerBound(double t) const {
  return static_cast<size_t>(std::lower_bound(t_s.begin(), t_s.end(), t) - t_s.begin());
}

TargetPoint InterpolateTarget(const CurveView& target, size_t j, double s) {
  TargetPoint p;
  const OrientationSample& a = (*target.curve)[j];
  const size_t k = std::min(j, target.q.size() - 2);  // the segment giving the rate
  p.rate_rad_s = so3::LogQuat(target.q[k].conjugate() * target.q[k + 1]) /
                 (target.t_s[k + 1] - target.t_s[k]);
  if (j + 1 >= target.q.size() || s <= 0.0) {
    p.t_s = target.t_s[j];
    p.q = target.q[j];
    p.cov_rad2 = a.cov_rad2;
    p.d_delta_d_bg = a.d_delta_d_bg;
    return p;
  }
  const OrientationSample& b = (*target.curve)[j + 1];
  const Eigen::Vector3d phi = so3::LogQuat(target.q[j].conjugate() * target.q[j + 1]);
  p.t_s = (1.0 - s) * target.t_s[j] + s * target.t_s[j + 1];
  p.q = (target.q[j] * so3::ExpQuat(s * phi)).normalized();
  p.cov_rad2 = (1.0 - s) * a.cov_rad2 + s * b.cov_rad2;
  p.d_delta_d_bg = (1.0 - s) * a.d_delta_d_bg + s * b.d_delta_d_bg;
  return p;
}

bool TargetPointAt(const CurveView& target, double t_s, TargetPoint* out) {
  if (t_s < target.t_s.front() || t_s > target.t_s.back()) return false;
  size_t j = target.LowerBound(t_s);
  if (j > 0) --j;
  if (j + 1 >= target.t_s.size()) j = target.t_s.size() - 2;
  const double s = (t_s - target.t_s[j]) / (target.t_s[j + 1] - target.t_s[j]);
  *out = InterpolateTarget(target, j, std::clamp(s, 0.0, 1.0));
  return true;
}

namespace {

double Angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return so3::LogQuat(a.conjugate() * b).norm();
}

// Closest point of the geodesic segment j -> j + 1 to q (s in [s_lo, s_hi]): the velocity of
// q_j Exp(s phi) is phi in the body (right) trivialisation, so s moves by the projection of
// the tangent error Log(q(s)^-1 q) on phi, over |phi|^2; three steps reach double precision
// for the small segments of a sampled curve.
TargetPoint ClosestOnSegment(const CurveView& target, size_t j, const Eigen::Quaterniond& q,
                             double s_lo, double s_hi) {
  const Eigen::Vector3d phi = so3::LogQuat(target.q[j].conjugate() * target.q[j + 1]);
  const double phi2 = phi.squaredNorm();
  double s = 0.5 * (s_lo + s_hi);
  if (phi2 > 1e-24) {
    for (int it = 0; it < 4; ++it) {
      const Eigen::Quaterniond qs = target.q[j] * so3::ExpQuat(s * phi);
      const Eigen::Vector3d e = so3::LogQuat(qs.conjugate() * q);
      s = std::clamp(s + e.dot(phi) / phi2, s_lo, s_hi);
    }
  }
  TargetPoint p = InterpolateTarget(target, j, s);
  p.distance_rad = Angle(p.q, q);
  return p;
}

}  // namespace

bool ClosestTargetPoint(const CurveView& target, const Eigen::Quaterniond& q_query,
                        double t_center_s, double half_window_s, TdIcpVariant variant,
                        TargetPoint* out) {
  const double lo = t_center_s - half_window_s, hi = t_center_s + half_window_s;
  const size_t begin = target.LowerBound(lo);
  const Eigen::Vector3d rho_query = mrp::FromQuaternion(q_query);
  double best = std::numeric_limits<double>::infinity();
  size_t best_j = target.q.size();
  for (size_t j = begin; j < target.q.size() && target.t_s[j] <= hi; ++j) {
    const double d = GeodesicDistance(rho_query, (*target.curve)[j].rho);
    if (d < best) {
      best = d;
      best_j = j;
    }
  }
  if (best_j == target.q.size()) return false;
  TargetPoint p = InterpolateTarget(target, best_j, 0.0);
  p.distance_rad = best;
  if (variant == TdIcpVariant::kInterpolated) {
    // The segments on either side of the closest sample, within the window.
    for (int side = -1; side <= 0; ++side) {
      if (side < 0 && best_j == 0) continue;
      const size_t j = best_j + side;
      if (j + 1 >= target.q.size()) continue;
      const double t0 = target.t_s[j], t1 = target.t_s[j + 1];
      const double s_lo = std::clamp((lo - t0) / (t1 - t0), 0.0, 1.0);
      const double s_hi = std::clamp((hi - t0) / (t1 - t0), 0.0, 1.0);
      if (s_hi <= s_lo) continue;
      const TargetPoint c = ClosestOnSegment(target, j, q_query, s_lo, s_hi);
      if (c.distance_rad < p.distance_rad) p = c;
    }
  }
  *out = p;
  return true;
}

}  // namespace tdvio
