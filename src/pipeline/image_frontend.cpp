#include "pipeline/image_frontend.h"

#include <chrono>
#include <utility>


namespace tdvio {

ImageFrontend::ImageFrontend(const CameraIntrinsics& intrinsics, const KltTrackerOptions& options)
    : intrinsics_(intrinsics), klt_(std::make_unique<KltTracker>(intrinsics, options)) {}

ImageFrontend::ImageFrontend(const CameraIntrinsics& intrinsics, const AprilGridTarget& target,
                             const AprilGridDetectorOptions& options)
    : intrinsics_(intrinsics), grid_(std::make_unique<AprilGridDetector>(target, options)) {}

ImageFrontend::~ImageFrontend() = default;

void ImageFrontend::PrefetchImages(const std::vector<CameraFrame>& frames, std::size_t depth) {
  std::vector<std::string> paths;
  for (const CameraFrame& f : frames) {
    if (!f.image_path.empty()) paths.push_back(f.image_path);
  }
  prefetcher_.reset();  // a previous one joins first
  prefetcher_ = std::make_unique<ImagePrefetcher>(std::move(paths), depth);
}

bool ImageFrontend::Process(CameraFrame* frame, std::string* why) {
  const auto start = std::chrono::steady_clock::now();
  auto done = [&](bool ok) {
    counters_.wall_s +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return ok;
  };
  auto skip = [&]() {
    grid_track_.Reset();  // the history is only for consecutive frames
    return done(false);
  };
  if (frame->image_path.empty()) {
    ++counters_.images_missing;
    *why = "image file missing";
    return skip();
  }
  double decode_s = 0;
  const cv::Mat gray = prefetcher_ ? prefetcher_->Take(frame->image_path, &decode_s) : [&] {
    cv::Mat g = ReadGrayImage(frame->image_path);
    decode_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return g;
  }();
  counters_.read_s += decode_s;
  if (gray.empty()) {
    ++counters_.images_unreadable;
    *why = "unreadable image";
    return skip();
  }
  return done(ProcessImage(gray, frame, why));
}

bool ImageFrontend::ProcessImage(const cv::Mat& gray, CameraFrame* frame, std::string* why) {
  auto skip = [&]() {
    grid_track_.Reset();  // the history is only for consecutive frames
    return false;
  };
  if (gray.empty() || gray.type() != CV_8UC1) {
    ++counters_.images_unreadable;
    *why = "not an 8-bit gray image";
    return skip();
  }
  if (gray.cols != intrinsics_.width_px || gray.rows != intrinsics_.height_px) {
    ++counters_.images_wrong_size;
    *why = "image size " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
           " differs from the calibration's " + std::to_string(intrinsics_.width_px) + "x" +
           std::to_string(intrinsics_.height_px);
    return skip();
  }
  if (klt_) {
    frame->features = klt_->Track(gray, frame->t_ns);
  } else {
    const AprilGridDetection det = grid_->Track(gray, &grid_track_);
    counters_.grid_hint_used += det.hint_used;
    counters_.grid_hint_fell_back += det.hint_fell_back;
    frame->features = det.corners;
  }
  ++counters_.images_processed;
  counters_.observations += static_cast<int64_t>(frame->features.size());
  return true;
}

}  // namespace tdvio
