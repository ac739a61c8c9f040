// KLT feature tracker: Shi-Tomasi corners spread by a grid, pyramidal Lucas-Kanade frame to
// frame with a forward-backward check, RANSAC on the fundamental matrix of undistorted
// points (through tdvio::CameraModel), refill, stable int64 ids. Output: raw (distorted)
// pixels, as in features.csv. docs/math/frontend.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "tdvio/core/types.h"
#include "camera/camera_model.h"

namespace tdvio {

struct KltTrackerOptions {
  int max_features = 150;
  int grid_cols = 8, grid_rows = 5;   ///< at most ceil(max_features / cells) new per cell
  double min_distance_px = 15.0;      ///< between features (new ones keep this from old)
  double quality_level = 0.01;        ///< Shi-Tomasi, relative to the best corner
  int corner_block_size = 3;
  int border_px = 10;                 ///< no new feature closer to the image border
  /// Detect new features when fewer than refill_ratio * (the count right after the last
  /// detection) are tracked (always on the first frame and after a total loss), or when
  /// fewer than refill_ratio * max_features are tracked and max_frames_between_detections
  /// frames have passed since the last detection.
  double refill_ratio = 0.85;
  int max_frames_between_detections = 10;
  int win_size_px = 15;               ///< LK window (odd)
  int pyramid_levels = 3;             ///< LK maxLevel
  int lk_max_iterations = 20;
  double lk_epsilon = 0.03;
  double fb_max_error_px = 0.5;       ///< forward-backward round-trip error bound
  bool ransac = true;
  double ransac_threshold_px = 1.0;   ///< epipolar distance, undistorted pinhole pixels
  double ransac_confidence = 0.99;

  /// "" when valid, else the reason.
  std::string validate() const;
};

/// What the last Track() call did.
struct KltTrackStats {
  int tracked = 0;          ///< features carried over (after all checks)
  int lost_lk = 0;          ///< LK failed or left the image
  int lost_fb = 0;          ///< forward-backward check
  int lost_ransac = 0;      ///< RANSAC outliers
  int created = 0;          ///< new features
};

class KltTracker {
 public:
  /// Throws InputError when options.validate() or the intrinsics are invalid.
  explicit KltTracker(const CameraIntrinsics& intrinsics, const KltTrackerOptions& options = {});

  /// Tracks into a new 8-bit grayscale frame of the intrinsics' size, stamped t_ns
  /// (strictly increasing). Returns every feature of this frame (tracked, then new), ids
  /// stable across frames and never reused. Throws InputError for a bad image or stamp
  /// (the tracker state is unchanged then).
  std::vector<FeatureObservation> Track(const cv::Mat& gray, int64_t t_ns);

  /// Forgets all tracks (ids keep counting up).
  void Reset();

  const KltTrackStats& last_stats() const { return stats_; }
  const KltTrackerOptions& options() const { return options_; }

 private:
  void Detect(const cv::Mat& gray, std::vector<cv::Point2f>* pts, std::vector<int64_t>* ids);
  std::vector<uint8_t> RansacInliers(const std::vector<cv::Point2f>& a,
                                     const std::vector<cv::Point2f>& b) const;

  CameraModel camera_;
  KltTrackerOptions options_;
  std::vector<cv::Mat> prev_pyramid_;
  std::vector<cv::Point2f> prev_pts_;
  std::vector<int64_t> prev_ids_;
  int64_t prev_t_ns_ = 0;
  bool has_prev_ = false;
  int64_t next_id_ = 0;
  int count_after_detect_ = 0;  ///< features right after the last detection
  int frames_since_detect_ = 0;
  KltTrackStats stats_;
};

}  // namespace tdvio
