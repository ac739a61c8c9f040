#include "tdvio/pipeline/image_frontend.h"

#include <chrono>

#include <opencv2/imgcodecs.hpp>

namespace tdvio {

ImageFrontend::ImageFrontend(const CameraIntrinsics& intrinsics, const KltTrackerOptions& options)
    : intrinsics_(intrinsics), klt_(std::make_unique<KltTracker>(intrinsics, options)) {}

ImageFrontend::ImageFrontend(const CameraIntrinsics& intrinsics, const AprilGridTarget& target,
                             const AprilGridDetectorOptions& options)
    : intrinsics_(intrinsics), grid_(std::make_unique<AprilGridDetector>(target, options)) {}

ImageFrontend::~ImageFrontend() = default;

bool ImageFrontend::Process(CameraFrame* frame, std::string* why) {
  const auto start = std::chrono::steady_clock::now();
  auto done = [&](bool ok) {
    counters_.wall_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return ok;
  };
  if (frame->image_path.empty()) {
    ++counters_.images_missing;
    *why = "image file missing";
    return done(false);
  }
  const cv::Mat gray = cv::imread(frame->image_path, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) {
    ++counters_.images_unreadable;
    *why = "unreadable image";
    return done(false);
  }
  if (gray.cols != intrinsics_.width_px || gray.rows != intrinsics_.height_px) {
    ++counters_.images_wrong_size;
    *why = "image size " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
           " differs from the calibration's " + std::to_string(intrinsics_.width_px) + "x" +
           std::to_string(intrinsics_.height_px);
    return done(false);
  }
  if (klt_) {
    frame->features = klt_->Track(gray, frame->t_ns);
  } else {
    frame->features = grid_->Detect(gray).corners;
  }
  ++counters_.images_processed;
  counters_.observations += static_cast<int64_t>(frame->features.size());
  return done(true);
}

}  // namespace tdvio
