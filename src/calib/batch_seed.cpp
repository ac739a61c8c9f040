#include "calib/batch_seed.h"

#include <algorithm>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "tdvio/core/time.h"
#include "calib/batch_preintegration.h"

namespace tdvio {
namespace calib {

bool BoardPoseFromCorners(const CameraModel& camera, const BoardFrame& frame,
                          Eigen::Isometry3d* T_B_C) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t i = 0; i < frame.p_B.size(); ++i) {
    Eigen::Vector2d xn;
    if (!camera.Undistort(frame.uv_px[i], &xn)) continue;
    obj.emplace_back(frame.p_B[i].x(), frame.p_B[i].y(), frame.p_B[i].z());
    img.emplace_back(xn.x(), xn.y());
  }
  if (obj.size() < 4) return false;
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(obj, img, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_IPPE)) {
      return false;
    }
    cv::solvePnPRefineLM(obj, img, K, cv::noArray(), rvec, tvec);
  } catch (const cv::Exception&) {
    return false;  // degenerate corner set (collinear): the frame has no pose
  }
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R_C_B;
  Eigen::Vector3d p_C_B;
  cv::cv2eigen(R_cv, R_C_B);
  cv::cv2eigen(tvec, p_C_B);
  if (!R_C_B.allFinite() || !p_C_B.allFinite()) return false;
  Eigen::Isometry3d T_C_B = Eigen::Isometry3d::Identity();
  T_C_B.linear() = R_C_B;
  T_C_B.translation() = p_C_B;
  *T_B_C = T_C_B.inverse();
  return true;
}

NodeState InterpolateSeed(const std::vector<BatchSeedState>& trajectory, int64_t t_ns) {
  auto to_node = [](const BatchSeedState& s) {
    NodeState x;
    x.q_B_I = s.q_B_I;
    x.p_B_I = s.p_B_I;
    x.v_B_I = s.v_B_I;
    x.bg_rad_s = s.bg_rad_s;
    x.ba_mps2 = s.ba_mps2;
    return x;
  };
  auto it = std::lower_bound(trajectory.begin(), trajectory.end(), t_ns,
                             [](const BatchSeedState& s, int64_t t) { return s.t_ns < t; });
  if (it == trajectory.begin()) return to_node(trajectory.front());
  if (it == trajectory.end()) return to_node(trajectory.back());
  const BatchSeedState& b = *it;
  const BatchSeedState& a = *(it - 1);
  const double s = DtSeconds(t_ns, a.t_ns) / DtSeconds(b.t_ns, a.t_ns);
  NodeState x;
  x.q_B_I = a.q_B_I.slerp(s, b.q_B_I).normalized();
  x.p_B_I = (1 - s) * a.p_B_I + s * b.p_B_I;
  x.v_B_I = (1 - s) * a.v_B_I + s * b.v_B_I;
  x.bg_rad_s = (1 - s) * a.bg_rad_s + s * b.bg_rad_s;
  x.ba_mps2 = (1 - s) * a.ba_mps2 + s * b.ba_mps2;
  return x;
}

std::vector<NodeState> InitialNodes(const CameraModel& camera, const BatchSeed& seed,
                                    const std::vector<BoardFrame>& frames,
                                    const std::vector<int64_t>& node_t_ns,
                                    int* pnp_failures) {
  std::vector<NodeState> nodes(frames.size());
  *pnp_failures = 0;
  if (!seed.trajectory.empty()) {
    for (size_t k = 0; k < frames.size(); ++k) {
      nodes[k] = InterpolateSeed(seed.trajectory, node_t_ns[k]);
    }
    return nodes;
  }
  const Eigen::Isometry3d T_C_I = seed.calib.T_C_I();
  std::vector<bool> ok(frames.size(), false);
  for (size_t k = 0; k < frames.size(); ++k) {
    Eigen::Isometry3d T_B_C;
    if (!BoardPoseFromCorners(camera, frames[k], &T_B_C)) {
      ++*pnp_failures;
      continue;
    }
    const Eigen::Isometry3d T_B_I = T_B_C * T_C_I;
    nodes[k].q_B_I = Eigen::Quaterniond(T_B_I.linear()).normalized();
    nodes[k].p_B_I = T_B_I.translation();
    ok[k] = true;
  }
  // A frame without a pose takes the previous (else the next) frame's.
  for (size_t k = 0; k < frames.size(); ++k) {
    if (ok[k]) continue;
    for (size_t d = 1; d < frames.size(); ++d) {
      if (k >= d && ok[k - d]) { nodes[k].q_B_I = nodes[k - d].q_B_I; nodes[k].p_B_I = nodes[k - d].p_B_I; break; }
      if (k + d < frames.size() && ok[k + d]) { nodes[k].q_B_I = nodes[k + d].q_B_I; nodes[k].p_B_I = nodes[k + d].p_B_I; break; }
    }
  }
  for (size_t k = 0; k < frames.size(); ++k) {
    const size_t a = k == 0 ? 0 : k - 1;
    const size_t b = std::min(k + 1, frames.size() - 1);
    if (a == b) continue;
    nodes[k].v_B_I = (nodes[b].p_B_I - nodes[a].p_B_I) / DtSeconds(node_t_ns[b], node_t_ns[a]);
  }
  return nodes;
}

Eigen::Vector3d GravityFromSpecificForce(const std::vector<ImuSample>& imu,
                                         const std::vector<NodeState>& nodes,
                                         const std::vector<int64_t>& node_t_ns,
                                         double gravity_mps2) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < nodes.size(); ++k) {
    const ImuSample s = InterpolateImu(imu, node_t_ns[k]);
    sum += nodes[k].q_B_I * (s.a_I_mps2 - nodes[k].ba_mps2);
  }
  // Specific force f = R_I_B (a_B - g_B), so g_B = a_B - R_B_I f with mean(a_B) ~ 0.
  const Eigen::Vector3d g = -sum / static_cast<double>(std::max<size_t>(nodes.size(), 1));
  return g.norm() > 0 ? Eigen::Vector3d(g.normalized() * gravity_mps2)
                      : Eigen::Vector3d(0, 0, -gravity_mps2);
}

}  // namespace calib

BatchSeed BatchSeedFromCamchain(const CameraImuCalibration& calib) {
  BatchSeed s;
  s.source = "camchain";
  s.calib = calib;
  return s;
}

}  // namespace tdvio
