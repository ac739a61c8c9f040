// Turns a dataset frame's PNG into feature observations, before the filter sees it:
// KLT point tracks (MSCKF / SLAM) or AprilGrid corners (map mode with a Kalibr target).
// A missing or unreadable image, or one whose size differs from the calibration, is a
// counted skip with the reason (the frame is then dropped, never a crash).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/frontend/aprilgrid_target.h"
#include "frontend/aprilgrid_detector.h"
#include "frontend/klt_tracker.h"
#include "pipeline/image_prefetcher.h"

namespace tdvio {

struct ImageFrontendCounters {
  int64_t images_processed = 0;
  int64_t images_missing = 0;     ///< no file for the frame
  int64_t images_unreadable = 0;  ///< cv::imread failed
  int64_t images_wrong_size = 0;  ///< size differs from the calibration's resolution
  int64_t observations = 0;       ///< features / corners produced
  double wall_s = 0;  ///< time spent in Process (with prefetching: waiting, not decoding)
  double read_s = 0;  ///< time spent decoding the image files (on the prefetch thread if any)
  int64_t grid_hint_used = 0;  ///< AprilGrid frames whose first pass was cropped (Track)
  int64_t grid_hint_fell_back = 0;  ///< ... of which the whole-image pass was needed
};

class ImageFrontend {
 public:
  /// KLT point tracks.
  ImageFrontend(const CameraIntrinsics& intrinsics, const KltTrackerOptions& options);
  /// AprilGrid corners (id = 4 * tag + corner, as in landmarks.csv).
  ImageFrontend(const CameraIntrinsics& intrinsics, const AprilGridTarget& target,
                const AprilGridDetectorOptions& options = {});
  ~ImageFrontend();

  /// Reads frame->image_path and replaces frame->features with the front end's output.
  /// Returns false with *why set (and counts it) when the image cannot be used.
  /// AprilGrid mode detects with the stream's region of interest (AprilGridDetector::Track
  /// on this front end's AprilGridTrack); a frame that cannot be used forgets the history.
  bool Process(CameraFrame* frame, std::string* why);

  /// The same on an image already decoded (8-bit gray, the calibration's size): replaces
  /// frame->features; false with *why (counted) when the image cannot be used. Its time is
  /// not added to counters().wall_s (the caller's).
  bool ProcessImage(const cv::Mat& gray, CameraFrame* frame, std::string* why);

  /// Decodes the images of `frames` (those with an image_path, in order) ahead of Process
  /// on a thread of its own, keeping up to `depth` decoded images waiting
  /// (image_prefetcher.h). Process then takes them from there; the output is unchanged.
  void PrefetchImages(const std::vector<CameraFrame>& frames, std::size_t depth);

  /// Forgets the AprilGrid history (the next frame is detected as a single image), e.g.
  /// after the caller dropped frames.
  void ResetTracking() { grid_track_.Reset(); }

  const ImageFrontendCounters& counters() const { return counters_; }

 private:
  CameraIntrinsics intrinsics_;
  std::unique_ptr<KltTracker> klt_;
  std::unique_ptr<AprilGridDetector> grid_;
  AprilGridTrack grid_track_;  ///< the stream's region-of-interest state
  std::unique_ptr<ImagePrefetcher> prefetcher_;
  ImageFrontendCounters counters_;
};

}  // namespace tdvio
