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
  /// cornerSubPix (X-junctions with the squares). The edge fit (edge_refine) only moved
  /// cornerSubPix's starting point here, and stopping cornerSubPix at 0.01 px instead of
  /// 0.001 px moves no corner measurably: both off for speed (issue 15; on the 12 board
  /// variants of the front-end benchmark the median corner error is unchanged to 2e-4 px
  /// and the corners found to +-0.07 %, docs/RESULTS.md sec. 4).
  AprilTagDetectorOptions tag = [] {
    AprilTagDetectorOptions o;
    o.black_border_bits = 2;
    o.subpix_refine = true;
    o.edge_refine = false;
    o.subpix_epsilon_px = 0.01;
    return o;
  }();
  /// First pass at quad_decimate 2 (about 1/3 of the cost of a full-resolution pass; it
  /// also finds tags whose corner links to the squares vanish when decimated). The
  /// full-resolution pass over the whole image runs only when it finds no tag.
  bool decimated_pass = true;
  /// quad_decimate of the decimated passes (libapriltag's cost falls with its square).
  double coarse_decimate = 3.0;
  /// Noise-adaptive threshold (issue 15, docs/math/frontend.md): libapriltag leaves out of
  /// its segmentation the 4x4 tiles whose 3x3 tile neighbourhood spans fewer grey levels
  /// than its min_white_black_diff. At libapriltag's 5, pixel noise of a few grey levels
  /// turns every flat area (paper, background) into a field of tiny segments that cost
  /// most of a pass. All passes but one use max(tag.min_white_black_diff,
  /// min(noise_contrast_max, noise_contrast_factor * sigma)), sigma the image's pixel
  /// noise (EstimatePixelNoiseSigma, pairs coarse_decimate px apart): the range of 144
  /// samples of pure noise averages ~5 sigma. The exception, the full-resolution pass over
  /// the whole image when the first pass finds no tag, keeps tag.min_white_black_diff.
  /// 0: off (every pass at tag.min_white_black_diff).
  double noise_contrast_factor = 7.0;
  int noise_contrast_max = 40;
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

  /// Region of interest from the previous board (Track; issue 4's temporal hint, issue 15's
  /// region of interest; the policy is stated at AprilGridDetector::Track). The first
  /// (decimated) pass runs only inside the previous detection's tag-corner bounding box
  /// grown on every side by track_motion_gain times the largest motion of a corner between
  /// the last two detections plus track_margin_px (room for a change of the motion, and for
  /// libapriltag's white surround and threshold tiles at the crop's edge). The crop's edges
  /// are aligned to 4 * coarse_decimate px (libapriltag's threshold tiles), so a tag inside
  /// it is detected exactly as in the whole image. When the crop finds fewer than
  /// track_min_fraction of the tags the previous frame's first pass found
  /// (AprilGridDetection::first_pass_tags, or its tags when 0; the board moved further
  /// than predicted, frames skipped), they are forgotten and the whole-image pass runs as
  /// without history. Every track_full_frame_period-th frame the first pass is the
  /// whole image regardless (0: only when needed).
  double track_motion_gain = 1.5;
  double track_margin_px = 24.0;
  double track_min_fraction = 0.5;
  int track_full_frame_period = 10;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Section("tag", s.tag);
    t.Field("decimated_pass", s.decimated_pass, OptionRange::Any(),
            "first pass at coarse_decimate, full resolution only when it finds no tag");
    t.Field("coarse_decimate", s.coarse_decimate, OptionRange::Closed(1, 8),
            "quad_decimate of the decimated passes");
    t.Field("noise_contrast_factor", s.noise_contrast_factor, OptionRange::Closed(0, 50),
            "libapriltag's min_white_black_diff = this * the image's pixel noise sigma "
            "(0: off)");
    t.Field("noise_contrast_max", s.noise_contrast_max, OptionRange::Closed(1, 255),
            "upper bound of that min_white_black_diff [grey levels]");
    t.Field("max_square_passes", s.max_square_passes, OptionRange::Closed(0, 20),
            "passes with the grid squares painted white");
    t.Field("square_margin_ratio", s.square_margin_ratio, OptionRange::Closed(0, 0.5),
            "painted square grown by this fraction of its side per edge");
    t.Field("crop_margin_tags", s.crop_margin_tags, OptionRange::Closed(0, 10),
            "crop of the painted passes: missing tags' outline grown by this [tag sides]");
    t.Field("check_outliers", s.check_outliers, OptionRange::Any(),
            "check every corner against its neighbours' homography");
    t.Field("outlier_threshold_px", s.outlier_threshold_px, OptionRange::Positive(),
            "outlier threshold [px] (or outlier_threshold_ratio of the tag side)");
    t.Field("outlier_threshold_ratio", s.outlier_threshold_ratio, OptionRange::Closed(0, 1),
            "outlier threshold [tag sides]");
    t.Field("drop_unrefined", s.drop_unrefined, OptionRange::Any(),
            "drop corners cornerSubPix could not refine");
    t.Field("track_motion_gain", s.track_motion_gain, OptionRange::Closed(0, 10),
            "region of interest: previous box grown by this x the last corner motion ...");
    t.Field("track_margin_px", s.track_margin_px, OptionRange::Closed(0, 1000),
            "... plus this [px]");
    t.Field("track_min_fraction", s.track_min_fraction, OptionRange::Closed(0, 1),
            "region of interest: whole-image pass when the crop finds fewer of the tags");
    t.Field("track_full_frame_period", s.track_full_frame_period, OptionRange::Closed(0, 100000),
            "region of interest: whole-image first pass every this many frames (0: off)");
  }
  /// "" when valid, else the reason (names the key).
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
  /// Region of interest (Track): the first pass was cropped to the previous board...
  bool hint_used = false;
  /// ... and found too few tags there, so the whole-image pass ran as well.
  bool hint_fell_back = false;
  /// The crop of the first pass when hint_used (full-image pixels), else empty.
  cv::Rect first_pass_roi;
};

/// Per-stream state of the region of interest (AprilGridDetector::Track): what the previous
/// frames of one camera stream showed. Plain data owned by the caller, one per stream
/// (ImageFrontend keeps one); Reset() it when frames were skipped. Default: no history.
struct AprilGridTrack {
  AprilGridDetection previous;  ///< the last frame's detection (no tags: board not found)
  /// Largest motion of a corner between the last two detections [px]; < 0: unknown (fewer
  /// than two consecutive detections with a corner in common).
  double motion_px = -1.0;
  /// Consecutive frames whose first pass was cropped (without fallback) since the last
  /// whole-image first pass.
  int cropped_frames = 0;
  void Reset() { *this = AprilGridTrack{}; }
};

/// Not thread-safe (owns libapriltag detectors): one instance per thread.
class AprilGridDetector {
 public:
  /// Throws InputError when grid.validate() or options.validate() fails.
  explicit AprilGridDetector(const AprilGridTarget& grid,
                             const AprilGridDetectorOptions& options = {});

  /// Detects the grid in an 8-bit grayscale image (throws InputError otherwise), without
  /// history: the whole image.
  AprilGridDetection Detect(const cv::Mat& gray) const;

  /// The same for the next frame of a stream whose state is *track (not null), which is
  /// then updated with this frame's detection. Region-of-interest policy (the options
  /// track_*): the first pass is cropped to the previous board's box grown by
  /// track_motion_gain x track->motion_px + track_margin_px when (1) the previous frame
  /// found the board, (2) the corner motion between the last two detections is known,
  /// and (3) fewer than track_full_frame_period - 1 frames in a row were cropped (a
  /// periodic whole-image pass, so that re-entering or newly visible tags far from the
  /// box are not missed for long); otherwise, and when the crop finds fewer than
  /// track_min_fraction of the previous first pass's tags (then the whole image is
  /// searched again, one pass more), the result is exactly Detect(gray). Only the first
  /// pass depends on the history: the painted passes search the predicted outlines of the
  /// missing tags, the outlier check is unchanged. Bad input throws InputError and leaves
  /// *track as it was. Const: the state is the caller's (ImageFrontend keeps it).
  AprilGridDetection Track(const cv::Mat& gray, AprilGridTrack* track) const;

  const AprilGridTarget& grid() const { return grid_; }
  const AprilGridDetectorOptions& options() const { return options_; }

 private:
  using CornerMask = std::map<int, std::array<bool, 4>>;  ///< tag id -> corner k kept
  /// The first pass's crop and the tags the previous first pass found there.
  struct FirstPassCrop {
    cv::Rect roi;
    double reference_tags = 0;
  };
  AprilGridDetection Run(const cv::Mat& gray, const FirstPassCrop* crop) const;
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
