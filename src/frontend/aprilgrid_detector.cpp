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
#include "frontend/aprilgrid_roi.h"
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

AprilGridDetection AprilGridDetector::Detect(const cv::Mat& gray) const {
  return Run(gray, nullptr);
}

AprilGridDetection AprilGridDetector::Track(const cv::Mat& gray, AprilGridTrack* track) const {
  if (track == nullptr) throw InputError("AprilGridDetector::Track: no track state given");
  const AprilGridDetectorOptions& o = options_;
  const AprilGridDetection& previous = track->previous;
  // The policy of the header: a crop only with a board in the previous frame, a known
  // motion and no periodic whole-image pass due.
  const bool periodic =
      o.track_full_frame_period > 0 && track->cropped_frames >= o.track_full_frame_period - 1;
  FirstPassCrop crop;
  const double decimate = o.decimated_pass ? o.coarse_decimate : 1.0;
  const int align = std::max(1, static_cast<int>(std::lround(4.0 * std::floor(decimate))));
  const bool cropped =
      !previous.tags.empty() && track->motion_px >= 0.0 && !periodic && !gray.empty() &&
      aprilgrid::AlignedGrownBox(previous.tags,
                                 o.track_motion_gain * track->motion_px + o.track_margin_px,
                                 align, gray.size(), &crop.roi);
  // Compared with the previous first pass (the painted passes find many more tags).
  crop.reference_tags = static_cast<double>(
      previous.first_pass_tags > 0 ? previous.first_pass_tags
                                   : static_cast<int>(previous.tags.size()));
  AprilGridDetection out = Run(gray, cropped ? &crop : nullptr);  // throws on bad input
  track->motion_px = previous.tags.empty()
                         ? -1.0
                         : aprilgrid::LargestCornerMotionPx(previous.corners, out.corners);
  track->cropped_frames = out.hint_used && !out.hint_fell_back ? track->cropped_frames + 1 : 0;
  track->previous = out;
  return out;
}

AprilGridDetection AprilGridDetector::Run(const cv::Mat& gray, const FirstPassCrop* crop) const {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw InputError("AprilGridDetector::Detect: expected a non-empty CV_8UC1 image");
  const int num_tags = grid_.tag_rows * grid_.tag_cols;
  const cv::Rect whole(0, 0, gray.cols, gray.rows);
  AprilGridDetection out;
  std::map<int, TagDetection> tags;
  int added = 0;
  const int contrast = PassContrast(gray, options_);
  // Region of interest: the first pass inside the predicted box; when it finds too few
  // tags, forget them and run the whole-image passes below (the single-image detection
  // exactly).
  bool first_pass_done = false;
  if (crop != nullptr) {
    out.hint_used = true;
    out.first_pass_roi = crop->roi;
    const AprilTagDetector& first = options_.decimated_pass ? decimated_detector_ : detector_;
    AddNew(first.DetectUnrefined(gray, crop->roi, contrast), first, gray, num_tags, &tags,
           &added);
    ++out.passes;
    first_pass_done = !tags.empty() && static_cast<double>(tags.size()) >=
                                           options_.track_min_fraction * crop->reference_tags;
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
