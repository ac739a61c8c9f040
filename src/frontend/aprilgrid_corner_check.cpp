// AprilGridDetector::CheckCorners: each tag's corners against a robust homography of its
// neighbours' refined corners; disagreeing corners re-refined from the prediction or
// dropped (docs/math/frontend.md).
#include <algorithm>
#include <cmath>
#include <vector>

#include "frontend/aprilgrid_detector.h"
#include "frontend/aprilgrid_geometry.h"

namespace tdvio {

using aprilgrid::BoardCorner;
using aprilgrid::BoardHomographyOfTag;
using aprilgrid::FitHomography;
using aprilgrid::Project;
using aprilgrid::TagSidePx;

void AprilGridDetector::CheckCorners(const cv::Mat& gray, std::map<int, TagDetection>* tags,
                                     CornerMask* keep_out, int* rerefined) const {
  // keep[id][k]: corner k of tag id goes out; usable as a neighbour when also refined.
  CornerMask& keep = *keep_out;
  for (const auto& [id, t] : *tags) keep[id] = t.corner_refined;
  if (!options_.check_outliers) {
    for (auto& [id, t] : *tags)
      for (int k = 0; k < 4; ++k) keep[id][k] = keep[id][k] || !options_.drop_unrefined;
  }
  const int width = 6 + 2 * options_.tag.black_border_bits;
  for (auto& [id, t] : *tags) {
    if (!options_.check_outliers) break;
    const int c = id % grid_.tag_cols, w = id / grid_.tag_cols;
    const double side_px = TagSidePx(t);
    const double thresh =
        std::max(options_.outlier_threshold_px, options_.outlier_threshold_ratio * side_px);
    // Neighbours' refined corners (the tag's own excluded: they must not vouch for
    // themselves, e.g. a tag placed by a wrong homography).
    std::vector<Eigen::Vector2d> board, px;
    for (int reach = 1; reach <= 2 && board.size() < 8; ++reach) {
      board.clear();
      px.clear();
      for (const auto& [nid, n] : *tags) {
        const int nc = nid % grid_.tag_cols, nw = nid / grid_.tag_cols;
        if (nid == id || std::abs(nc - c) > reach || std::abs(nw - w) > reach) continue;
        for (int k = 0; k < 4; ++k) {
          if (!keep[nid][k] || !n.corner_refined[k]) continue;
          board.push_back(BoardCorner(grid_, nid, k));
          px.push_back(n.corners_px[k]);
        }
      }
    }
    Eigen::Matrix3d H;
    bool have_h = FitHomography(board, px, &H);
    // Robust: remove the worst neighbour corner while it disagrees (up to 3).
    for (int iter = 0; have_h && iter < 3 && board.size() > 6; ++iter) {
      size_t worst = 0;
      double worst_e = -1;
      for (size_t i = 0; i < board.size(); ++i) {
        Eigen::Vector2d uv;
        const double e = Project(H, board[i], &uv) ? (uv - px[i]).norm() : 1e300;
        if (e > worst_e) {
          worst_e = e;
          worst = i;
        }
      }
      if (worst_e <= thresh) break;
      board.erase(board.begin() + static_cast<std::ptrdiff_t>(worst));
      px.erase(px.begin() + static_cast<std::ptrdiff_t>(worst));
      have_h = FitHomography(board, px, &H);
    }
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector2d pred;
      if (!have_h || !Project(H, BoardCorner(grid_, id, k), &pred)) {
        keep[id][k] = t.corner_refined[k] || !options_.drop_unrefined;  // nothing to check
        continue;
      }
      if (t.corner_refined[k] && (t.corners_px[k] - pred).norm() <= thresh) {
        keep[id][k] = true;
        continue;
      }
      // Refine again from the prediction (an unrefined or misplaced corner: libapriltag's
      // corner where the tag's outline merged with a square, or cornerSubPix pulled away).
      // The prediction carries the local homography's error (lens distortion), so the
      // refined point may be up to twice the threshold from it; when it lands back on
      // the corner as refined before, that corner stands (the prediction was off).
      Eigen::Vector2d uv = pred;
      if (detector_.RefinePoint(gray, side_px / width, 2.0 * thresh, &uv)) {
        if (!t.corner_refined[k] || (uv - t.corners_px[k]).norm() > 0.25 * thresh) {
          t.corners_px[k] = uv;
          t.corner_refined[k] = true;
          ++*rerefined;
        }
        keep[id][k] = true;
      } else {
        keep[id][k] = false;
      }
    }
  }
}

}  // namespace tdvio
