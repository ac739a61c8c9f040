#include "frontend/aprilgrid_detector.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <sstream>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <opencv2/imgproc.hpp>

#include "tdvio/core/error.h"
#include "core/option_check.h"
#include "frontend/aprilgrid_geometry.h"
#include "frontend/image_noise.h"

namespace tdvio {

using aprilgrid::AddOutline;
using aprilgrid::BoardCorner;
using aprilgrid::BoundingRect;
using aprilgrid::FitHomography;
using aprilgrid::Project;

std::string AprilGridDetectorOptions::validate() const { return CheckOptions(*this); }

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

AprilTagDetectorOptions Decimated(AprilTagDetectorOptions o, double decimate) {
  o.quad_decimate = decimate;
  return o;
}

// Keeps the tags of a pass (unrefined) that are new or decoded with a larger decision
// margin than the one kept, each refined on `gray` by the pass's detector. Only those kept
// are refined: the painted passes find most known tags again (~1/3 of the refinements).
void AddNew(const std::vector<TagDetection>& found, const AprilTagDetector& detector,
            const cv::Mat& gray, int num_tags, std::map<int, TagDetection>* tags, int* added) {
  for (const TagDetection& t : found) {
    if (t.tag_id < 0 || t.tag_id >= num_tags) continue;
    auto it = tags->find(t.tag_id);
    const bool is_new = it == tags->end();
    if (!is_new && !(it->second.decision_margin < t.decision_margin)) continue;
    TagDetection& kept = is_new ? (*tags)[t.tag_id] : it->second;
    kept = t;
    detector.RefineCorners(gray, &kept);
    *added += is_new;
  }
}

// libapriltag's min_white_black_diff for the passes (AprilGridDetectorOptions::noise_*).
int PassContrast(const cv::Mat& gray, const AprilGridDetectorOptions& o) {
  const int base = o.tag.min_white_black_diff;
  if (!(o.noise_contrast_factor > 0.0)) return base;
  const int stride = std::max(2, static_cast<int>(o.coarse_decimate));
  const double sigma = EstimatePixelNoiseSigma(gray, stride);
  const double level = std::min(static_cast<double>(o.noise_contrast_max),
                                o.noise_contrast_factor * sigma);
  return std::max(base, static_cast<int>(std::lround(level)));
}

// The temporal hint's crop for the first pass: the bounding box of the previous frame's
// tag corners grown by track_margin_ratio of its size plus track_margin_tags of its
// largest tag side, the origin moved down to a multiple of 4 * decimate px (libapriltag
// thresholds the decimated image in 4x4 tiles and samples every decimate-th pixel, so
// with this alignment a tag inside the crop meets the same pixels and tiles as in the
// whole image), clipped to the image. False when there is nothing to crop to.
bool HintRect(const AprilGridDetection& previous, const AprilGridDetectorOptions& o,
              double decimate, const cv::Size& size, cv::Rect* roi) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300, side = 0;
  for (const TagDetection& t : previous.tags) {
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d& c = t.corners_px[k];
      if (!c.allFinite()) return false;
      x0 = std::min(x0, c.x());
      y0 = std::min(y0, c.y());
      x1 = std::max(x1, c.x());
      y1 = std::max(y1, c.y());
      side = std::max(side, (c - t.corners_px[(k + 1) % 4]).norm());
    }
  }
  if (previous.tags.empty() || !(side < 1e5)) return false;
  const double gx = o.track_margin_ratio * (x1 - x0) + o.track_margin_tags * side;
  const double gy = o.track_margin_ratio * (y1 - y0) + o.track_margin_tags * side;
  const double lim = 1e6;
  if (!(x0 - gx > -lim && y0 - gy > -lim && x1 + gx < lim && y1 + gy < lim)) return false;
  const int align = std::max(1, static_cast<int>(std::lround(4.0 * std::floor(decimate))));
  const int ix0 = std::max(0, static_cast<int>(std::floor((x0 - gx) / align)) * align);
  const int iy0 = std::max(0, static_cast<int>(std::floor((y0 - gy) / align)) * align);
  const int ix1 = std::min(size.width, static_cast<int>(std::ceil(x1 + gx)) + 1);
  const int iy1 = std::min(size.height, static_cast<int>(std::ceil(y1 + gy)) + 1);
  if (ix1 - ix0 < 8 || iy1 - iy0 < 8) return false;
  *roi = cv::Rect(ix0, iy0, ix1 - ix0, iy1 - iy0);
  return true;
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
      decimated_detector_(Decimated(options.tag, options.coarse_decimate)) {}

AprilGridDetection AprilGridDetector::Detect(const cv::Mat& gray,
                                             const AprilGridDetection* previous) const {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw InputError("AprilGridDetector::Detect: expected a non-empty CV_8UC1 image");
  const int num_tags = grid_.tag_rows * grid_.tag_cols;
  const cv::Rect whole(0, 0, gray.cols, gray.rows);
  AprilGridDetection out;
  std::map<int, TagDetection> tags;
  int added = 0;
  const int contrast = PassContrast(gray, options_);
  // Temporal hint: the first pass inside the previous board's grown box; when it finds
  // too few tags, forget them and run the whole-image passes below (the single-image
  // detection exactly).
  bool first_pass_done = false;
  cv::Rect hint_roi;
  if (previous != nullptr &&
      HintRect(*previous, options_, options_.decimated_pass ? options_.coarse_decimate : 1.0,
               gray.size(), &hint_roi)) {
    out.hint_used = true;
    const AprilTagDetector& first = options_.decimated_pass ? decimated_detector_ : detector_;
    AddNew(first.DetectUnrefined(gray, hint_roi, contrast), first, gray, num_tags, &tags,
           &added);
    ++out.passes;
    // Compared with the previous first pass (the painted passes find many more tags).
    const size_t reference = previous->first_pass_tags > 0
                                 ? static_cast<size_t>(previous->first_pass_tags)
                                 : previous->tags.size();
    first_pass_done = !tags.empty() && static_cast<double>(tags.size()) >=
                                           options_.track_min_fraction *
                                               static_cast<double>(reference);
    if (!first_pass_done) {
      out.hint_fell_back = true;
      tags.clear();
      added = 0;
    }
  }
  // Cheapest pass first; the full resolution over the whole image only when it found none.
  if (options_.decimated_pass && !first_pass_done) {
    AddNew(decimated_detector_.DetectUnrefined(gray, whole, contrast), decimated_detector_,
           gray, num_tags, &tags, &added);
    ++out.passes;
  }
  if (tags.empty()) {
    // The most sensitive pass (a small or distant board), at libapriltag's own contrast
    // when it is the fallback of the decimated pass.
    const int c = options_.decimated_pass ? options_.tag.min_white_black_diff : contrast;
    AddNew(detector_.DetectUnrefined(gray, whole, c), detector_, gray, num_tags, &tags, &added);
    ++out.passes;
  }
  out.first_pass_tags = static_cast<int>(tags.size());
  const double m = options_.crop_margin_tags;
  cv::Mat painted;
  bool decimated = options_.decimated_pass;
  for (int pass = 0; pass < options_.max_square_passes; ++pass) {
    if (static_cast<int>(tags.size()) == num_tags || tags.empty()) break;
    // Board homography from all corners found so far (one tag: its own).
    std::vector<Eigen::Vector2d> board, px;
    for (const auto& [id, t] : tags) {
      for (int k = 0; k < 4; ++k) {
        board.push_back(BoardCorner(grid_, id, k));
        px.push_back(t.corners_px[k]);
      }
    }
    Eigen::Matrix3d H_img_board;
    if (!FitHomography(board, px, &H_img_board)) break;
    // Crop: the predicted area of the missing tags wholly inside the image (libapriltag
    // needs the whole quad), grown by the margin; the whole image when the prediction
    // fails. Nothing to do when no missing tag is wholly inside.
    std::vector<Eigen::Vector2d> outline;
    for (int id = 0; id < num_tags; ++id) {
      if (tags.count(id)) continue;
      bool inside = true;
      for (int k = 0; k < 4 && inside; ++k) {
        Eigen::Vector2d uv;
        inside = Project(H_img_board, BoardCorner(grid_, id, k), &uv) && uv.x() >= 0 &&
                 uv.y() >= 0 && uv.x() <= gray.cols - 1 && uv.y() <= gray.rows - 1;
      }
      if (!inside) continue;
      const Eigen::Vector2d o = BoardCorner(grid_, id, 0);
      AddOutline(o.x() - m, o.y() - m, o.x() + 1 + m, o.y() + 1 + m, &outline);
    }
    if (outline.empty()) break;
    cv::Rect roi;
    if (!BoundingRect(H_img_board, outline, &roi)) roi = whole;
    roi &= whole;
    if (roi.width < 8 || roi.height < 8) break;
    gray.copyTo(painted);
    CornerMask valid;
    int rerefined = 0;
    CheckCorners(gray, &tags, &valid, &rerefined);  // places the squares by checked corners
    PaintSquares(tags, valid, H_img_board, gray, &painted);
    added = 0;
    const AprilTagDetector& det = decimated ? decimated_detector_ : detector_;
    AddNew(det.DetectUnrefined(painted, roi, contrast), det, gray, num_tags, &tags, &added);
    ++out.passes;
    if (added == 0 && !decimated) break;
    decimated = decimated && added > 0;  // full resolution once a decimated pass adds nothing
  }
  CornerMask keep;
  CheckCorners(gray, &tags, &keep, &out.corners_rerefined);
  for (auto& [id, t] : tags) {
    out.tags.push_back(t);
    for (int k = 0; k < 4; ++k) {
      if (!keep[id][k]) {
        ++out.corners_dropped;
        continue;
      }
      FeatureObservation f;
      f.feature_id = 4 * static_cast<int64_t>(id) + k;
      f.uv_px = t.corners_px[k];
      out.corners.push_back(f);
    }
  }
  return out;
}

}  // namespace tdvio
