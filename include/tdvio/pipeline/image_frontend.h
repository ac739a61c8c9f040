// Turns a dataset frame's PNG into feature observations, before the filter sees it:
// KLT point tracks (MSCKF / SLAM) or AprilGrid corners (map mode with a Kalibr target).
// A missing or unreadable image, or one whose size differs from the calibration, is a
// counted skip with the reason (the frame is then dropped, never a crash).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/frontend/aprilgrid_detector.h"
#include "tdvio/frontend/klt_tracker.h"
#include "tdvio/io/kalibr.h"

namespace tdvio {

struct ImageFrontendCounters {
  int64_t images_processed = 0;
  int64_t images_missing = 0;     ///< no file for the frame
  int64_t images_unreadable = 0;  ///< cv::imread failed
  int64_t images_wrong_size = 0;  ///< size differs from the calibration's resolution
  int64_t observations = 0;       ///< features / corners produced
  double wall_s = 0;              ///< time spent reading and in the front end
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
  bool Process(CameraFrame* frame, std::string* why);

  const ImageFrontendCounters& counters() const { return counters_; }

 private:
  CameraIntrinsics intrinsics_;
  std::unique_ptr<KltTracker> klt_;
  std::unique_ptr<AprilGridDetector> grid_;
  ImageFrontendCounters counters_;
};

}  // namespace tdvio
