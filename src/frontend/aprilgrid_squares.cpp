// AprilGridDetector::PaintSquares: the black squares between the tags painted white, so
// that libapriltag sees each tag's border (on Kalibr boards the squares touch it).
#include <algorithm>
#include <cmath>
#include <cstdint>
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

namespace {

// Mean of the 3x3 pixels around uv; false when they are not all inside the image.
bool Mean3x3(const cv::Mat& gray, const Eigen::Vector2d& uv, double* mean) {
  const int x = static_cast<int>(std::lround(uv.x())), y = static_cast<int>(std::lround(uv.y()));
  if (!(std::abs(uv.x()) < 1e6 && std::abs(uv.y()) < 1e6) || x < 1 || y < 1 ||
      x > gray.cols - 2 || y > gray.rows - 2)
    return false;
  int sum = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    const uint8_t* row = gray.ptr<uint8_t>(y + dy);
    for (int dx = -1; dx <= 1; ++dx) sum += row[x + dx];
  }
  *mean = sum / 9.0;
  return true;
}

}  // namespace

void AprilGridDetector::PaintSquares(const std::map<int, TagDetection>& tags,
                                     const CornerMask& valid,
                                     const Eigen::Matrix3d& H_img_board, const cv::Mat& gray,
                                     cv::Mat* image) const {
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
  // The paint is the paper's own white next to each square, not 255: libapriltag thresholds
  // each 4x4 tile halfway between its darkest and brightest pixel, so a square painted
  // brighter than a dim board's paper would turn that paper "black" around it and merge
  // it with the tags' borders. The paper is sampled at the middles of the white strips
  // that leave the square (half a pitch away, between two tags or a tag and the margin),
  // on the unpainted image `gray`; the upper median of those inside the image is the level.
  std::vector<double> whites;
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
      whites.clear();
      const Eigen::Vector2d strips[4] = {{cx + 0.5 * p, cy}, {cx - 0.5 * p, cy},
                                         {cx, cy + 0.5 * p}, {cx, cy - 0.5 * p}};
      const bool on_board[4] = {I < grid_.tag_cols, I > 0, J < grid_.tag_rows, J > 0};
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector2d uv;
        double w = 0;
        if (on_board[k] && Project(H, strips[k], &uv) && Mean3x3(gray, uv, &w))
          whites.push_back(w);
      }
      double paint = 255.0;
      if (!whites.empty()) {
        std::sort(whites.begin(), whites.end());
        paint = whites[whites.size() / 2];
      }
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
      if (ok) cv::fillConvexPoly(*image, poly, 4, cv::Scalar(paint), cv::LINE_8);
    }
  }
}

}  // namespace tdvio
