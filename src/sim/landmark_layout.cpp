#include "sim/landmark_layout.h"

#include <cmath>

#include "tdvio/core/constants.h"
#include "tdvio/frontend/aprilgrid_target.h"
#include "sim/trajectory.h"

namespace tdvio {
namespace sim {

namespace {
}  // namespace

AprilGridTarget BoardTarget(const LandmarkConfig& c) {
  AprilGridTarget target;
  target.tag_rows = c.tag_rows;
  target.tag_cols = c.tag_cols;
  target.tag_size_m = c.tag_size_m;
  target.tag_spacing_ratio = c.tag_spacing;
  return target;
}

Eigen::Isometry3d BoardPose(const LandmarkConfig& c) {
  Eigen::Matrix3d R_upright;
  R_upright.col(0) = -Eigen::Vector3d::UnitY();
  R_upright.col(1) = Eigen::Vector3d::UnitZ();
  R_upright.col(2) = -Eigen::Vector3d::UnitX();
  const Eigen::Matrix3d R_tilt =
      RotationFromYpr(c.board_tilt_ypr_deg(0) * kDegToRad, c.board_tilt_ypr_deg(1) * kDegToRad,
                      c.board_tilt_ypr_deg(2) * kDegToRad);
  const double pitch_m = c.tag_size_m * (1.0 + c.tag_spacing);
  const Eigen::Vector3d center_B(0.5 * (c.tag_cols * pitch_m - c.tag_spacing * c.tag_size_m),
                                 0.5 * (c.tag_rows * pitch_m - c.tag_spacing * c.tag_size_m),
                                 0.0);
  Eigen::Isometry3d T_G_B = Eigen::Isometry3d::Identity();
  T_G_B.linear() = R_tilt * R_upright;
  T_G_B.translation() = c.board_center_G_m - T_G_B.linear() * center_B;
  return T_G_B;
}

FixedLandmarks MakeFixedLandmarks(const LandmarkConfig& c, SimRng* rng) {
  FixedLandmarks out;
  if (c.layout == LandmarkConfig::Layout::kBoard) {
    out.frame = "board";
    out.T_G_B = BoardPose(c);
    out.landmarks = BoardTarget(c).CornerLandmarks();
    return out;
  }
  if (c.layout != LandmarkConfig::Layout::kWalls) return out;
  const Eigen::Vector3d lo = c.room_min_m, hi = c.room_max_m;
  const Eigen::Vector3d size = hi - lo;
  // Walls x = lo.x, x = hi.x (area size.y * size.z each), y = lo.y, y = hi.y (size.x * size.z).
  const double ax = size.y() * size.z(), ay = size.x() * size.z();
  const double total = 2.0 * (ax + ay);
  for (int i = 0; i < c.wall_landmarks; ++i) {
    const double pick = rng->Uniform() * total;
    const double u = rng->Uniform(), v = rng->Uniform();
    Eigen::Vector3d p;
    if (pick < 2.0 * ax) {
      p = Eigen::Vector3d(pick < ax ? lo.x() : hi.x(), lo.y() + u * size.y(), lo.z() + v * size.z());
    } else {
      p = Eigen::Vector3d(lo.x() + u * size.x(), pick < 2.0 * ax + ay ? lo.y() : hi.y(),
                          lo.z() + v * size.z());
    }
    Landmark lm;
    lm.id = i;
    lm.p_m = p;
    out.landmarks.push_back(lm);
  }
  return out;
}

}  // namespace sim
}  // namespace tdvio
