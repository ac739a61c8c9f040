// AprilTag detection with libapriltag 3 (tag36h11), corners in OpenCV/Kalibr pixel
// convention and refined to sub-pixel accuracy on the original image. Notes on the pixel
// convention, the border width and the AprilGrid: docs/math/frontend.md.
//
// Pixel convention: OpenCV and Kalibr put pixel centres at integer coordinates (pixel
// (0,0) covers [-0.5, 0.5]^2); libapriltag puts them at +0.5 (pixel (0,0) covers
// [0, 1]^2). Corners returned here are in the OpenCV convention: libapriltag's minus 0.5
// (tested against a synthetic tag rendered with known corners).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "tdvio/core/options_table.h"

namespace tdvio {

struct AprilTagDetectorOptions {
  /// Width of the black border in code bits: 1 for standard AprilTag 3 tags, 2 for tags
  /// printed by Kalibr (kalibr_create_target_pdf, blackTagBorder = 2).
  int black_border_bits = 1;
  /// libapriltag parameters (see apriltag.h).
  double quad_decimate = 1.0;
  double quad_sigma = 0.0;
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  int nthreads = 1;
  /// libapriltag's qtp.min_white_black_diff: a 4x4 tile of the thresholded image whose
  /// 3x3 tile neighbourhood spans fewer grey levels than this is left out of the
  /// segmentation (libapriltag's default 5). DetectUnrefined(..., min_white_black_diff)
  /// sets it per call (the grid detector raises it above the image's noise).
  int min_white_black_diff = 5;
  /// Bit errors corrected when decoding (0..3); tag36h11 has minimum distance 11.
  int max_hamming = 1;
  /// Detections whose decision margin is below this are dropped.
  double min_decision_margin = 20.0;
  /// Refine the four sides on the original image (50 % crossings between the black
  /// border and the white outside, a line fit per side) and intersect them; done before
  /// cornerSubPix. Keeps libapriltag's corners when a side has too few edge points.
  bool edge_refine = true;
  /// Refine each corner with cv::cornerSubPix on the original image. The half window is
  /// subpix_window_bits * (border width in pixels), clamped to [2, 15] px. Off by default:
  /// on the L-shaped corners of an isolated tag cornerSubPix is biased by 0.1-0.3 px and
  /// libapriltag's edge fit is better; on AprilGrid corners (X-junctions with the grid
  /// squares) it is unbiased, and the grid detector turns it on.
  bool subpix_refine = false;
  double subpix_window_bits = 0.7;
  /// A refinement that moves a corner further than this (in code bits) is rejected and
  /// the libapriltag corner is kept.
  double subpix_max_shift_bits = 0.6;
  /// cornerSubPix stops when an iteration moves the corner by less than this [px], or
  /// after subpix_max_iterations.
  double subpix_epsilon_px = 1e-3;
  int subpix_max_iterations = 40;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("black_border_bits", s.black_border_bits, OptionRange::Closed(1, 3),
            "black border of the tags in code bits (Kalibr: 2)");
    t.Field("quad_decimate", s.quad_decimate, OptionRange::AtLeast(1),
            "libapriltag quad_decimate");
    t.Field("quad_sigma", s.quad_sigma, OptionRange::Any(), "libapriltag quad_sigma");
    t.Field("refine_edges", s.refine_edges, OptionRange::Any(), "libapriltag refine_edges");
    t.Field("decode_sharpening", s.decode_sharpening, OptionRange::NonNegative(),
            "libapriltag decode_sharpening");
    t.Field("nthreads", s.nthreads, OptionRange::AtLeast(1), "libapriltag nthreads");
    t.Field("min_white_black_diff", s.min_white_black_diff, OptionRange::Closed(1, 255),
            "libapriltag qtp.min_white_black_diff [grey levels]");
    t.Field("max_hamming", s.max_hamming, OptionRange::Closed(0, 3),
            "bit errors corrected when decoding");
    t.Field("min_decision_margin", s.min_decision_margin, OptionRange::NonNegative(),
            "detections with a smaller decision margin are dropped");
    t.Field("edge_refine", s.edge_refine, OptionRange::Any(),
            "refine the sides on the original image (line fits)");
    t.Field("subpix_refine", s.subpix_refine, OptionRange::Any(),
            "refine each corner with cv::cornerSubPix");
    t.Field("subpix_window_bits", s.subpix_window_bits, OptionRange::Positive(),
            "cornerSubPix half window [border widths]");
    t.Field("subpix_max_shift_bits", s.subpix_max_shift_bits, OptionRange::Positive(),
            "a refinement moving a corner further [code bits] is rejected");
    t.Field("subpix_epsilon_px", s.subpix_epsilon_px, OptionRange::Positive(),
            "cornerSubPix stops when an iteration moves the corner less [px]");
    t.Field("subpix_max_iterations", s.subpix_max_iterations, OptionRange::AtLeast(1),
            "cornerSubPix iterations at most");
  }
  /// "" when valid, else the reason (names the key).
  std::string validate() const;
};

/// One detected tag. Corners are libapriltag's order: corner k of the tag as printed is
/// k = 0 bottom-left, 1 bottom-right, 2 top-right, 3 top-left (counter-clockwise seen
/// on the printed tag, its code upright), the order of Kalibr's AprilGrid corners.
struct TagDetection {
  int tag_id = -1;
  int hamming = 0;
  double decision_margin = 0;
  std::array<Eigen::Vector2d, 4> corners_px;  ///< OpenCV convention, refined if enabled
  std::array<bool, 4> corner_refined = {false, false, false, false};  ///< by cornerSubPix
  bool edges_refined = false;  ///< by the edge fit (edge_refine)
  /// Tag coordinates ([-1,1]^2 at the outer black corners, y down on the printed tag) to
  /// pixels (OpenCV convention), from libapriltag's homography.
  Eigen::Matrix3d H_img_tag = Eigen::Matrix3d::Identity();
};

/// Wrapper of one libapriltag detector with the tag36h11 family (owned, freed in the
/// destructor). Not thread-safe: use one instance per thread.
class AprilTagDetector {
 public:
  /// Throws InputError when options.validate() fails.
  explicit AprilTagDetector(const AprilTagDetectorOptions& options = {});
  ~AprilTagDetector();
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;
  AprilTagDetector(AprilTagDetector&&) noexcept;
  AprilTagDetector& operator=(AprilTagDetector&&) noexcept;

  const AprilTagDetectorOptions& options() const;

  /// Detects tags in `detect_image` (8-bit, 1 channel) and refines their corners on
  /// `refine_image` (same size; pass the same image normally). Detections are sorted by
  /// tag id; for a repeated id the one with the largest decision margin is kept.
  /// Throws InputError for an empty or non-CV_8UC1 image or mismatched sizes.
  std::vector<TagDetection> Detect(const cv::Mat& detect_image,
                                   const cv::Mat& refine_image) const;
  std::vector<TagDetection> Detect(const cv::Mat& gray) const { return Detect(gray, gray); }
  /// Detects only inside `roi` of `detect_image` (clipped to the image; no copy), returns
  /// corners and homographies in full-image pixels, refined on the full `refine_image`.
  std::vector<TagDetection> Detect(const cv::Mat& detect_image, const cv::Mat& refine_image,
                                   const cv::Rect& roi) const;
  /// The same without the corner refinement (corners_px are libapriltag's, corner_refined
  /// all false: call RefineCorners on those kept) and with libapriltag's
  /// min_white_black_diff for this call (>= 1; see the option). Throws InputError for an
  /// empty or non-CV_8UC1 image or min_white_black_diff < 1.
  std::vector<TagDetection> DetectUnrefined(const cv::Mat& detect_image, const cv::Rect& roi,
                                            int min_white_black_diff) const;

  /// cv::cornerSubPix of one point with the configured window for a tag whose code bits
  /// are `bit_px` wide; false (point unchanged) when the window leaves the image, the
  /// result moves further than max_shift_px or is not finite.
  bool RefinePoint(const cv::Mat& gray, double bit_px, double max_shift_px,
                   Eigen::Vector2d* uv) const;

  /// Corner refinement alone (used after detection on a pre-processed image): refines
  /// det->corners_px on `gray` as configured.
  void RefineCorners(const cv::Mat& gray, TagDetection* det) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Renders tag `tag_id` of tag36h11 with the given black border (1 or 2 bits) into an
/// image of `size`, mapping tag coordinates ([-1,1]^2 at the outer black corners, y down)
/// to pixels (OpenCV convention) by H_img_tag, with `supersample`^2 samples per pixel.
/// White = 255 (also the quiet zone), black = 0, outside the tag: `background`. With
/// corner_square_ratio > 0, black squares of side corner_square_ratio * tag side touch the
/// four corners diagonally, as on a Kalibr AprilGrid (drawn over the quiet zone). Used as the
/// synthetic oracle of the detector's corner convention. Throws InputError for a bad id.
cv::Mat RenderTag36h11(int tag_id, int black_border_bits, const Eigen::Matrix3d& H_img_tag,
                       const cv::Size& size, int supersample = 8, uint8_t background = 255,
                       double corner_square_ratio = 0.0);

}  // namespace tdvio
