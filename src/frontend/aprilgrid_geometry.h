// Board geometry of a Kalibr AprilGrid for the detector's passes: board coordinates of the
// tag corners, homographies board -> pixels (from one tag's libapriltag H, or fitted to
// corners), projection and the bounding boxes of predicted areas. Used by
// AprilGridDetector's painting, corner check and cropped re-detection.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "tdvio/frontend/aprilgrid_target.h"
#include "frontend/apriltag_detector.h"

namespace tdvio {
namespace aprilgrid {

/// Corner k (0..3, libapriltag's order) of tag `tag_id` in board coordinates: units of the
/// tag side, origin at corner 0 of tag 0, x along the columns, y along the rows.
Eigen::Vector2d BoardCorner(const AprilGridTarget& g, int tag_id, int k);

/// Board coordinates -> pixels from one tag's own libapriltag homography.
Eigen::Matrix3d BoardHomographyOfTag(const AprilGridTarget& g, const TagDetection& t);

/// uv = H * b (homogeneous); false when it is at infinity or not finite.
bool Project(const Eigen::Matrix3d& H, const Eigen::Vector2d& b, Eigen::Vector2d* uv);

/// Least-squares homography px ~ H * board (>= 4 points, Hartley-normalised DLT with
/// h33 = 1); false when degenerate.
bool FitHomography(const std::vector<Eigen::Vector2d>& board,
                   const std::vector<Eigen::Vector2d>& px, Eigen::Matrix3d* H);

/// Shortest side of a tag's quad [px].
double TagSidePx(const TagDetection& t);

/// Bounding box of board points projected by H; false when a point does not project.
bool BoundingRect(const Eigen::Matrix3d& H, const std::vector<Eigen::Vector2d>& board,
                  cv::Rect* rect);

/// Appends the outline [x0, x1] x [y0, y1] (board coordinates) sampled along its edges.
void AddOutline(double x0, double y0, double x1, double y1, std::vector<Eigen::Vector2d>* pts);

}  // namespace aprilgrid
}  // namespace tdvio
