// The correspondence step of TD-ICP (Kelly & Sukhatme 2010, sec. 5.1, eq. 13-14): for a
// source point mapped into the target's frame, the closest point of the target curve in the
// time window [t_s - tau - dt, t_s - tau + dt], by the geodesic (arc-length) distance.
// Paper variant: the closest target sample. Interpolated variant: then the closest point of
// the geodesic segments on either side of it (docs/math/tdicp.md, "Interpolated variant").
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/calib/orientation_curve.h"
#include "tdvio/calib/tdicp.h"

namespace tdvio {

/// Eq. 13-14: sigma = (-rho_a) . rho_b, d = 4 atan |sigma|: the angle of R(rho_a)^T R(rho_b).
double GeodesicDistance(const Eigen::Vector3d& rho_a, const Eigen::Vector3d& rho_b);

/// A curve with its stamps in seconds from an epoch and its points as quaternions.
struct CurveView {
  explicit CurveView(const OrientationCurve& c, int64_t epoch_ns);
  const OrientationCurve* curve;
  std::vector<double> t_s;
  std::vector<Eigen::Quaterniond> q;
  /// First index with t_s >= t (size() when none).
  size_t LowerBound(double t) const;
};

/// A point of the target curve at (possibly fractional) time t_s.
struct TargetPoint {
  double t_s = 0;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Matrix3d cov_rad2 = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_delta_d_bg = Eigen::Matrix3d::Zero();
  double distance_rad = 0;
  /// Body rate of the target curve there (segment's rotation over its duration) [rad/s].
  Eigen::Vector3d rate_rad_s = Eigen::Vector3d::Zero();
};

/// The target curve at parameter s in [0, 1] of segment j -> j + 1 (geodesic; covariance and
/// bias Jacobian linear).
TargetPoint InterpolateTarget(const CurveView& target, size_t j, double s);

/// The target curve at time t_s (geodesic between samples); false outside it.
bool TargetPointAt(const CurveView& target, double t_s, TargetPoint* out);

/// The closest point to q_query (a source point mapped by the current rotations into D0)
/// with stamp in [t_center_s - half_window_s, t_center_s + half_window_s]. False when the
/// window holds no target sample.
bool ClosestTargetPoint(const CurveView& target, const Eigen::Quaterniond& q_query,
                        double t_center_s, double half_window_s, TdIcpVariant variant,
                        TargetPoint* out);

}  // namespace tdvio
