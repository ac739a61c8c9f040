#include "filter/first_window.h"

#include <cmath>
#include <utility>

namespace tdvio {

FirstWindowRecorder::FirstWindowRecorder(bool enabled, int max_frames, double min_td_change_s)
    : enabled_(enabled), max_frames_(max_frames), min_td_change_s_(min_td_change_s) {}

void FirstWindowRecorder::Start(const InitGuess& guess, double td_s, const CameraFrame& first_frame) {
  if (!enabled_ || relinearized_) return;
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

bool FirstWindowRecorder::ShouldRelinearize(double td_now_s) {
  if (!recording_) return false;
  recording_ = false;
  if (relinearized_ || !(std::abs(td_now_s - start_td_s_) > min_td_change_s_)) {
    frames_.clear();
    return false;
  }
  return true;
}

std::vector<CameraFrame> FirstWindowRecorder::TakeFrames() {
  relinearized_ = true;
  recording_ = false;
  return std::move(frames_);
}

}  // namespace tdvio
