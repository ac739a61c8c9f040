#include "tdvio/frontend/aprilgrid_detector.h"

#include <algorithm>
#include <map>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "tdvio/core/error.h"

namespace tdvio {

std::string AprilGridDetectorOptions::validate() const {
  const std::string why = tag.validate();
  if (!why.empty()) return "tag." + why;
  std::ostringstream s;
  if (max_square_passes < 0 || max_square_passes > 20)
    s << "max_square_passes must be 0..20, got " << max_square_passes;
  else if (!(square_margin_ratio >= 0.0 && square_margin_ratio <= 0.5))
    s << "square_margin_ratio must be in [0, 0.5], got " << square_margin_ratio;
  return s.str();
}

namespace {

// The grid's own checks (kept here so that the frontend needs only the io header).
std::string ValidateGrid(const AprilGridTarget& g) {
  std::ostringstream s;
  if (g.tag_rows < 1 || g.tag_cols < 1)
    s << "tag_rows and tag_cols must be >= 1, got " << g.tag_rows << " x " << g.tag_cols;
  else if (g.tag_rows * g.tag_cols > 587)
    s << "more tags than tag36h11 has (587)";
  else if (!(g.tag_size_m > 0.0))
    s << "tag_size_m must be > 0, got " << g.tag_size_m;
  else if (!(g.tag_spacing_ratio > 0.0 && g.tag_spacing_ratio < 10.0))
    s << "tag_spacing_ratio must be in (0, 10), got " << g.tag_spacing_ratio;
  else if (g.tag_family != "tag36h11")
    s << "tag_family must be tag36h11, got '" << g.tag_family << "'";
  return s.str();
}

AprilTagDetectorOptions Decimated(AprilTagDetectorOptions o) {
  o.quad_decimate = 2.0;
  return o;
}

void AddNew(const std::vector<TagDetection>& found, int num_tags,
            std::map<int, TagDetection>* tags, int* added) {
  for (const TagDetection& t : found) {
    if (t.tag_id < 0 || t.tag_id >= num_tags) continue;
    auto it = tags->find(t.tag_id);
    if (it == tags->end()) {
      (*tags)[t.tag_id] = t;
      ++*added;
    } else if (it->second.decision_margin < t.decision_margin) {
      it->second = t;
    }
  }
}

}  // namespace

AprilGridDetector::AprilGridDetector(const AprilGridTarget& grid,
                                     const AprilGridDetectorOptions& options)
    : grid_(grid),
      options_(options),
      detector_([&] {
        const std::string why_grid = ValidateGrid(grid);
        if (!why_grid.empty()) throw InputError("AprilGridDetector: grid: " + why_grid);
        const std::string why = options.validate();
        if (!why.empty()) throw InputError("AprilGridDetectorOptions: " + why);
        return options.tag;
      }()),
      decimated_detector_(Decimated(options.tag)) {}

void AprilGridDetector::PaintSquares(const TagDetection& tag, cv::Mat* image) const {
  // Tag coordinates: [-1, 1]^2 at the outer black corners (y down on the printed tag, the
  // board's y up), so the square side is 2r (r = spacing ratio) and the grid pitch is
  // 2(1 + r). The squares sit on the lattice of gap crossings (I, J), I = 0..cols,
  // J = 0..rows, board corner (I, J) being the lower-left of tag (col I, row J). Seen from
  // tag (c, w), square (I, J) is centred at ((2(I - c) - 1)(1 + r), -(2(J - w) - 1)(1 + r)).
  // Paint the squares of the tag and of its 8 neighbours (found or not: this frees
  // neighbours whose other squares have no detected tag, e.g. along the board's edge).
  const double r = grid_.tag_spacing_ratio;
  const double half = r * (1.0 + options_.square_margin_ratio);
  const int c = tag.tag_id % grid_.tag_cols, w = tag.tag_id / grid_.tag_cols;
  for (int I = std::max(0, c - 1); I <= std::min(grid_.tag_cols, c + 2); ++I) {
    for (int J = std::max(0, w - 1); J <= std::min(grid_.tag_rows, w + 2); ++J) {
      const double cx = (2.0 * (I - c) - 1.0) * (1.0 + r);
      const double cy = -(2.0 * (J - w) - 1.0) * (1.0 + r);
      const double xs[4] = {-half, half, half, -half}, ys[4] = {-half, -half, half, half};
      std::vector<cv::Point> poly;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d p = tag.H_img_tag * Eigen::Vector3d(cx + xs[k], cy + ys[k], 1.0);
        if (!(p.z() > 0 || p.z() < 0)) return;
        poly.emplace_back(static_cast<int>(std::lround(p.x() / p.z())),
                          static_cast<int>(std::lround(p.y() / p.z())));
      }
      cv::fillConvexPoly(*image, poly, cv::Scalar(255), cv::LINE_8);
    }
  }
}

AprilGridDetection AprilGridDetector::Detect(const cv::Mat& gray) const {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw InputError("AprilGridDetector::Detect: expected a non-empty CV_8UC1 image");
  const int num_tags = grid_.tag_rows * grid_.tag_cols;
  AprilGridDetection out;
  std::map<int, TagDetection> tags;
  int added = 0;
  AddNew(detector_.Detect(gray, gray), num_tags, &tags, &added);
  ++out.passes;
  if (options_.decimated_pass) {
    AddNew(decimated_detector_.Detect(gray, gray), num_tags, &tags, &added);
    ++out.passes;
  }
  cv::Mat painted;
  for (int pass = 0; pass < options_.max_square_passes; ++pass) {
    if (static_cast<int>(tags.size()) == num_tags || tags.empty()) break;
    painted = gray.clone();
    for (const auto& [id, t] : tags) PaintSquares(t, &painted);
    added = 0;
    AddNew(detector_.Detect(painted, gray), num_tags, &tags, &added);
    ++out.passes;
    if (added == 0) break;
  }
  for (auto& [id, t] : tags) {
    out.tags.push_back(t);
    for (int k = 0; k < 4; ++k) {
      FeatureObservation f;
      f.feature_id = 4 * static_cast<int64_t>(id) + k;
      f.uv_px = t.corners_px[k];
      out.corners.push_back(f);
    }
  }
  return out;
}

}  // namespace tdvio
