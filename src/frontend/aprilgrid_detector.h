// Detection of a Kalibr AprilGrid (tag36h11, 2-bit black border, small black squares in
// the gaps that touch the tag corners) -> corner observations with id = 4 * tag + corner,
// the layout of AprilGridTarget::CornerLandmarks() (tdvio/io/kalibr.h). See
// docs/math/frontend.md for why plain libapriltag finds no tag on such boards and how the
// detector handles them.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "tdvio/core/types.h"
#include "tdvio/frontend/aprilgrid_target.h"
#include "frontend/apriltag_detector.h"

namespace tdvio {

struct AprilGridDetectorOptions {
  /// Tag detector settings; the default border is Kalibr's (2 bits), corners refined by
  /// cornerSubPix (X-junctions with the squares).
  AprilTagDetectorOptions tag = [] {
    AprilTagDetectorOptions o;
    o.black_border_bits = 2;
    o.subpix_refine = true;
    return o;
  }();
  /// First pass at quad_decimate 2 (about 1/3 of the cost of a full-resolution pass; it
  /// also finds tags whose corner links to the squares vanish when decimated). The
  /// full-resolution pass over the whole image runs only when it finds no tag.
  bool decimated_pass = true;
  /// quad_decimate of the decimated passes (libapriltag's cost falls with its square).
  double coarse_decimate = 3.0;
  /// Passes that paint white all grid squares of the board, placed by the homography of a
  /// found tag next to the square (or by a homography fitted to the checked corners of
  /// the nearest found tags, for squares far from any), and detect again inside the
  /// predicted area of the tags still missing that lie wholly inside the image (frees the
  /// tags whose outline merged with the squares). Decimated (when decimated_pass) while
  /// the decimated passes add tags, then at full resolution. Stops when no missing tag is
  /// wholly inside the image or a full-resolution pass finds nothing new.
  int max_square_passes = 3;
  /// Painted square = the square grown by this fraction of its side on every edge.
  double square_margin_ratio = 0.12;
  /// Crop of the painted passes: each missing tag's predicted outline grown by this many
  /// tag sides.
  double crop_margin_tags = 0.5;
  /// Outlier check: every corner is compared with its prediction by a homography fitted
  /// (least squares, worst points removed while above the threshold) to the corners of
  /// the neighbouring tags (Chebyshev distance 1 on the grid, 2 if too few). A corner off
  /// by more than max(outlier_threshold_px, outlier_threshold_ratio * tag side in px), or
  /// not refined by cornerSubPix, is refined again from the predicted position and kept
  /// only when that lands within the threshold of the prediction; otherwise it is dropped.
  bool check_outliers = true;
  double outlier_threshold_px = 1.5;
  double outlier_threshold_ratio = 0.02;
  /// Drop corners that cornerSubPix could not refine (too close to the image border,
  /// or moved too far) and that could not be re-refined from a prediction.
  bool drop_unrefined = true;

  /// Temporal hint (Detect with a previous detection; issue 4): the first (decimated)
  /// pass runs only inside the previous detection's corner bounding box grown on every
  /// side by track_margin_ratio of the box's size plus track_margin_tags tag sides (the
  /// previous frame's largest tag side in px; room for the motion between frames). The
  /// crop's origin is aligned to 4 * coarse_decimate px (libapriltag's threshold tiles),
  /// so a tag inside it is detected exactly as in the whole image. When the crop finds
  /// fewer than track_min_fraction of the tags the previous frame's first pass found
  /// (AprilGridDetection::first_pass_tags, or its tags when 0; board moved far, frames
  /// skipped), they are forgotten and the whole-image pass runs as without the hint.
  double track_margin_ratio = 0.25;
  double track_margin_tags = 2.0;
  double track_min_fraction = 0.5;

  /// "" when valid, else the reason.
  std::string validate() const;
};

struct AprilGridDetection {
  std::vector<TagDetection> tags;            ///< ids in [0, rows * cols), sorted by id
  std::vector<FeatureObservation> corners;   ///< id = 4 * tag_id + k, sorted by id
  int passes = 0;                            ///< detector passes run
  int corners_rerefined = 0;  ///< corners moved to their re-refined predicted position
  int corners_dropped = 0;    ///< outliers / unrefined corners left out of `corners`
  /// Tags found by the first pass(es), before the painted passes (the temporal hint's
  /// reference: the painted passes find many more).
  int first_pass_tags = 0;
  /// Temporal hint: the first pass was cropped to the previous detection's box...
  bool hint_used = false;
  /// ... and found too few tags there, so the whole-image pass ran as well.
  bool hint_fell_back = false;
};

/// Not thread-safe (owns libapriltag detectors): one instance per thread.
class AprilGridDetector {
 public:
  /// Throws InputError when grid.validate() or options.validate() fails.
  explicit AprilGridDetector(const AprilGridTarget& grid,
                             const AprilGridDetectorOptions& options = {});

  /// Detects the grid in an 8-bit grayscale image (throws InputError otherwise).
  AprilGridDetection Detect(const cv::Mat& gray) const { return Detect(gray, nullptr); }
  /// The same with a temporal hint: `previous` is the detection in the preceding frame of
  /// the same camera (nullptr or no tags: no hint, exactly Detect(gray)). Only the first
  /// pass's search area depends on it (see AprilGridDetectorOptions::track_*); the result
  /// is the single-image detection's whenever the board stays inside the grown box.
  /// Stateless: the caller keeps the previous detection (ImageFrontend does).
  AprilGridDetection Detect(const cv::Mat& gray, const AprilGridDetection* previous) const;

  const AprilGridTarget& grid() const { return grid_; }
  const AprilGridDetectorOptions& options() const { return options_; }

 private:
  using CornerMask = std::map<int, std::array<bool, 4>>;  ///< tag id -> corner k kept
  void PaintSquares(const std::map<int, TagDetection>& tags, const CornerMask& valid,
                    const Eigen::Matrix3d& H_img_board, const cv::Mat& gray,
                    cv::Mat* image) const;
  void CheckCorners(const cv::Mat& gray, std::map<int, TagDetection>* tags, CornerMask* keep,
                    int* rerefined) const;

  AprilGridTarget grid_;
  AprilGridDetectorOptions options_;
  AprilTagDetector detector_;
  AprilTagDetector decimated_detector_;
};

}  // namespace tdvio
