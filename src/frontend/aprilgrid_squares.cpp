// AprilGridDetector::PaintSquares: the black squares between the tags painted white, so
// that libapriltag sees each tag's border (on Kalibr boards the squares touch it).
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "frontend/aprilgrid_detector.h"
#include "frontend/aprilgrid_geometry.h"

namespace tdvio {

using aprilgrid::BoardCorner;
using aprilgrid::BoardHomographyOfTag;
using aprilgrid::FitHomography;
using aprilgrid::Project;
using aprilgrid::TagSidePx;

void AprilGridDetector::PaintSquares(const std::map<int, TagDetection>& tags,
                                     const CornerMask& valid,
                                     const Eigen::Matrix3d& H_img_board, cv::Mat* image) const {
  // Square (I, J), I = 0..cols, J = 0..rows, sits on the gap crossing at the lower-left of
  // tag (col I, row J): centre (I p - r / 2, J p - r / 2), side r in board coordinates.
  // Each square is placed by the homography of the nearest found tag when that tag
  // touches it or is a grid neighbour of one that does (Chebyshev distance <= 1; this
  // also frees tags along the board's edge, whose outer squares belong to one row of
  // tags only), from its four checked corners when it has them (libapriltag's H comes
  // from the unrefined, possibly decimated quad). Squares further away are placed by a
  // least-squares homography of the checked corners of the found tags at most one ring
  // further than the nearest (lens distortion makes one board homography inexact far
  // from where it was fitted), else by the board homography.
  const double r = grid_.tag_spacing_ratio, p = 1.0 + r;
  const double half = 0.5 * r * (1.0 + options_.square_margin_ratio);
  struct Local {
    int id, c, w;
    bool checked;
    Eigen::Matrix3d H;  // board -> px
  };
  std::vector<Local> local;
  local.reserve(tags.size());
  for (const auto& [id, t] : tags) {
    Local l{id, id % grid_.tag_cols, id / grid_.tag_cols, false, BoardHomographyOfTag(grid_, t)};
    const auto v = valid.find(id);
    if (v != valid.end() && v->second[0] && v->second[1] && v->second[2] && v->second[3]) {
      std::vector<Eigen::Vector2d> b, q;
      for (int k = 0; k < 4; ++k) {
        b.push_back(BoardCorner(grid_, id, k));
        q.push_back(t.corners_px[k]);
      }
      Eigen::Matrix3d Hc;
      if (FitHomography(b, q, &Hc)) {
        l.H = Hc;
        l.checked = true;
      }
    }
    local.push_back(l);
  }
  std::vector<int> dist(local.size());
  std::vector<Eigen::Vector2d> fb, fq;
  for (int I = 0; I <= grid_.tag_cols; ++I) {
    for (int J = 0; J <= grid_.tag_rows; ++J) {
      int best = 1 << 20;
      const Local* pick = nullptr;
      for (size_t i = 0; i < local.size(); ++i) {
        const Local& l = local[i];
        const int dc = l.c < I - 1 ? I - 1 - l.c : (l.c > I ? l.c - I : 0);
        const int dw = l.w < J - 1 ? J - 1 - l.w : (l.w > J ? l.w - J : 0);
        dist[i] = std::max(dc, dw);
        if (dist[i] < best || (dist[i] == best && l.checked && !pick->checked)) {
          best = dist[i];
          pick = &l;
        }
      }
      Eigen::Matrix3d H = H_img_board;
      if (pick != nullptr && best <= 1) {
        H = pick->H;
      } else if (pick != nullptr) {
        fb.clear();
        fq.clear();
        for (size_t i = 0; i < local.size(); ++i) {
          if (dist[i] > best + 1) continue;
          const TagDetection& t = tags.at(local[i].id);
          const auto v = valid.find(local[i].id);
          for (int k = 0; k < 4; ++k) {
            if (v == valid.end() || !v->second[k]) continue;
            fb.push_back(BoardCorner(grid_, local[i].id, k));
            fq.push_back(t.corners_px[k]);
          }
        }
        Eigen::Matrix3d Hf;
        if (fb.size() >= 8 && FitHomography(fb, fq, &Hf)) H = Hf;
      }
      const double cx = I * p - 0.5 * r, cy = J * p - 0.5 * r;
      const double xs[4] = {-half, half, half, -half}, ys[4] = {-half, -half, half, half};
      cv::Point poly[4];
      bool ok = true;
      for (int k = 0; k < 4 && ok; ++k) {
        Eigen::Vector2d uv;
        ok = Project(H, Eigen::Vector2d(cx + xs[k], cy + ys[k]), &uv) &&
             std::abs(uv.x()) < 1e6 && std::abs(uv.y()) < 1e6;
        if (ok)
          poly[k] = cv::Point(static_cast<int>(std::lround(uv.x())),
                              static_cast<int>(std::lround(uv.y())));
      }
      if (ok) cv::fillConvexPoly(*image, poly, 4, cv::Scalar(255), cv::LINE_8);
    }
  }
}

}  // namespace tdvio
