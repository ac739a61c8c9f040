// Detection of a Kalibr AprilGrid (tag36h11, 2-bit black border, small black squares in
// the gaps that touch the tag corners) -> corner observations with id = 4 * tag + corner,
// the layout of AprilGridTarget::CornerLandmarks() (tdvio/io/kalibr.h). See
// docs/math/frontend.md for why plain libapriltag finds no tag on such boards and how the
// detector handles them.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "tdvio/core/types.h"
#include "tdvio/frontend/apriltag_detector.h"
#include "tdvio/io/kalibr.h"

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
  /// Also run a first pass at quad_decimate 2 (finds tags whose corner links to the
  /// squares vanish in the decimated image; cheap).
  bool decimated_pass = true;
  /// Passes that paint white the grid squares around the tags found so far (their own and
  /// their 8 neighbours', placed by the found tag's homography) and detect again (frees
  /// the neighbouring tags). Stops early when a pass finds nothing new.
  int max_square_passes = 3;
  /// Painted square = the square grown by this fraction of its side on every edge.
  double square_margin_ratio = 0.12;

  /// "" when valid, else the reason.
  std::string validate() const;
};

struct AprilGridDetection {
  std::vector<TagDetection> tags;            ///< ids in [0, rows * cols), sorted by id
  std::vector<FeatureObservation> corners;   ///< id = 4 * tag_id + k, sorted by id
  int passes = 0;                            ///< detector passes run
};

/// Not thread-safe (owns libapriltag detectors): one instance per thread.
class AprilGridDetector {
 public:
  /// Throws InputError when grid.validate() or options.validate() fails.
  explicit AprilGridDetector(const AprilGridTarget& grid,
                             const AprilGridDetectorOptions& options = {});

  /// Detects the grid in an 8-bit grayscale image (throws InputError otherwise).
  AprilGridDetection Detect(const cv::Mat& gray) const;

  const AprilGridTarget& grid() const { return grid_; }
  const AprilGridDetectorOptions& options() const { return options_; }

 private:
  void PaintSquares(const TagDetection& tag, cv::Mat* image) const;

  AprilGridTarget grid_;
  AprilGridDetectorOptions options_;
  AprilTagDetector detector_;
  AprilTagDetector decimated_detector_;
};

}  // namespace tdvio
