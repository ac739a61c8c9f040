// The calibration target of Kalibr's "aprilgrid" type (read and written by
// tdvio/io/kalibr.h): its geometry, and its corners as map landmarks in the board frame B.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/types.h"

namespace tdvio {

/// A Kalibr AprilGrid: tag_rows x tag_cols tags of edge tag_size_m, separated by
/// tag_spacing_ratio * tag_size_m.
struct AprilGridTarget {
  int tag_rows = 0;
  int tag_cols = 0;
  double tag_size_m = 0;
  double tag_spacing_ratio = 0;
  std::string tag_family = "tag36h11";

  /// "" when valid, else the reason.
  std::string validate() const;

  /// Position in the board frame B of corner c (0..3) of tag t: tag t sits at row
  /// t / tag_cols, column t % tag_cols, its lower-left corner at
  /// (col, row) * tag_size_m * (1 + tag_spacing_ratio), z = 0; corners go
  /// 0 (0,0), 1 (s,0), 2 (s,s), 3 (0,s) counter-clockwise around the tag (x right,
  /// y up on the board). This is the layout of euroc_imu_april/landmarks.csv.
  Eigen::Vector3d Corner(int tag_id, int corner) const;
  /// Every corner as a Landmark with id = 4 * tag_id + corner, in id order.
  std::vector<Landmark> CornerLandmarks() const;
};

}  // namespace tdvio
