#include "filter/first_window.h"

#include <cmath>
#include <utility>

namespace tdvio {

std::vector<double> TdSearchGrid(double mean_s, double sigma_s, double sigmas, double step_sigma) {
  std::vector<double> grid;
  if (!(sigmas > 0.0 && step_sigma > 0.0 && sigma_s > 0.0)) return grid;
  const int n = static_cast<int>(std::floor(sigmas / step_sigma + 1e-9));
  grid.push_back(mean_s);
  for (int k = 1; k <= n; ++k) {
    grid.push_back(mean_s + k * step_sigma * sigma_s);
    grid.push_back(mean_s - k * step_sigma * sigma_s);
  }
  return grid;
}

FirstWindowRecorder::FirstWindowRecorder(bool enabled, int max_frames, double min_td_change_s,
                                         int max_passes)
    : enabled_(enabled),
      max_frames_(max_frames),
      min_td_change_s_(min_td_change_s),
      max_passes_(max_passes) {}

void FirstWindowRecorder::Start(const InitGuess& guess, double td_s, const CameraFrame& first_frame) {
  if (!enabled_ || passes_ > 0) return;
  recording_ = true;
  guess_ = guess;
  start_td_s_ = td_s;
  frames_.clear();
  frames_.push_back(first_frame);
}

void FirstWindowRecorder::Add(const CameraFrame& frame) {
  if (!recording_) return;
  if (static_cast<int>(frames_.size()) >= max_frames_) {
    recording_ = false;
    frames_.clear();
    return;
  }
  frames_.push_back(frame);
}

bool FirstWindowRecorder::ShouldSearch(bool attempted, int extra_frames) {
  if (!recording_ || searched_ || passes_ > 0) return false;
  if (attempted && attempt_frames_ < 0) attempt_frames_ = static_cast<int>(frames_.size());
  if (attempt_frames_ < 0 || static_cast<int>(frames_.size()) < attempt_frames_ + extra_frames) {
    return false;
  }
  searched_ = true;
  return true;
}

bool FirstWindowRecorder::ShouldRelinearize(double td_now_s) {
  if (!recording_) return false;
  recording_ = false;
  if (passes_ >= max_passes_ || !(std::abs(td_now_s - start_td_s_) > min_td_change_s_)) {
    frames_.clear();
    return false;
  }
  return true;
}

const std::vector<CameraFrame>& FirstWindowRecorder::BeginPass(double td_s) {
  ++passes_;
  recording_ = false;
  start_td_s_ = td_s;
  return frames_;
}

bool FirstWindowRecorder::ShouldRepeat(double td_now_s) {
  if (passes_ < max_passes_ && !frames_.empty() &&
      std::abs(td_now_s - start_td_s_) > min_td_change_s_) {
    return true;
  }
  frames_.clear();
  return false;
}

}  // namespace tdvio
