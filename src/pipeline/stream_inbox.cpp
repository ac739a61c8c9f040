#include "pipeline/stream_inbox.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace tdvio {

namespace {

bool Finite(const ImuSample& s) { return s.w_I_rad_s.allFinite() && s.a_I_mps2.allFinite(); }

bool Finite(const CameraFrame& f) {
  for (const FeatureObservation& o : f.features) {
    if (!o.uv_px.allFinite()) return false;
  }
  return true;
}

// The rejection counters of one stream, by cause.
struct RejectionCounters {
  int64_t* not_running;
  int64_t* non_finite;
  int64_t* out_of_order;
  int64_t* duplicate;
};

// The checks both streams share, in this order; counts the rejection.
InputVerdict Check(bool open, bool finite, bool have_last, int64_t t_ns, int64_t last_t_ns,
                   const RejectionCounters& c) {
  InputVerdict v = InputVerdict::kAccepted;
  int64_t* counter = nullptr;
  if (!open) {
    v = InputVerdict::kNotRunning, counter = c.not_running;
  } else if (!finite) {
    v = InputVerdict::kNonFinite, counter = c.non_finite;
  } else if (have_last && t_ns < last_t_ns) {
    v = InputVerdict::kOutOfOrder, counter = c.out_of_order;
  } else if (have_last && t_ns == last_t_ns) {
    v = InputVerdict::kDuplicate, counter = c.duplicate;
  }
  if (counter != nullptr) ++*counter;
  return v;
}

}  // namespace

StreamInbox::StreamInbox(std::size_t imu_capacity, std::size_t frame_capacity,
                         FramePolicy policy, int64_t gap_ns, int64_t lead_ns)
    : imu_capacity_(imu_capacity == 0 ? 1 : imu_capacity),
      frame_capacity_(frame_capacity == 0 ? 1 : frame_capacity),
      policy_(policy),
      gap_ns_(gap_ns),
      lead_ns_(lead_ns) {}

void StreamInbox::Open() {
  std::lock_guard<std::mutex> lock(mutex_);
  open_ = true;
  imu_ended_ = false;
}

void StreamInbox::EndImu() {
  std::lock_guard<std::mutex> lock(mutex_);
  imu_ended_ = true;
  work_.notify_all();
  room_.notify_all();
}

void StreamInbox::Close(bool discard) {
  std::lock_guard<std::mutex> lock(mutex_);
  open_ = false;
  if (discard) {
    c_.imu_discarded_on_stop += static_cast<int64_t>(imu_.size());
    c_.frames_discarded_on_stop += static_cast<int64_t>(frames_.size());
    imu_.clear();
    frames_.clear();
  }
  work_.notify_all();
  room_.notify_all();
}

void StreamInbox::Clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  open_ = false;
  imu_ended_ = false;
  imu_.clear();
  frames_.clear();
  have_imu_ = have_frame_ = false;
  last_imu_t_ns_ = last_frame_t_ns_ = 0;
  c_ = InboxCounters();
  work_.notify_all();
  room_.notify_all();
}

InputVerdict StreamInbox::PushImu(const ImuSample& sample, StreamClock::time_point arrival) {
  std::unique_lock<std::mutex> lock(mutex_);
  // Wait for room first, then check and append at once, so that the order is checked
  // against the sample that really precedes this one.
  room_.wait(lock, [&] { return !open_ || imu_ended_ || imu_.size() < imu_capacity_; });
  const InputVerdict v =
      Check(open_ && !imu_ended_, Finite(sample), have_imu_, sample.t_ns, last_imu_t_ns_,
            {&c_.imu_rejected_not_running, &c_.imu_rejected_non_finite,
             &c_.imu_rejected_out_of_order, &c_.imu_rejected_duplicate});
  if (v != InputVerdict::kAccepted) return v;
  if (have_imu_ && sample.t_ns - last_imu_t_ns_ > gap_ns_) ++c_.imu_gaps;
  have_imu_ = true;
  last_imu_t_ns_ = sample.t_ns;
  imu_.push_back({sample, arrival});
  ++c_.imu_accepted;
  work_.notify_one();
  return InputVerdict::kAccepted;
}

InputVerdict StreamInbox::PushFrame(CameraFrame frame, StreamClock::time_point arrival) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (policy_ == FramePolicy::kBlock) {
    room_.wait(lock, [&] { return !open_ || frames_.size() < frame_capacity_; });
  }
  const InputVerdict v =
      Check(open_, Finite(frame), have_frame_, frame.t_ns, last_frame_t_ns_,
            {&c_.frames_rejected_not_running, &c_.frames_rejected_non_finite,
             &c_.frames_rejected_out_of_order, &c_.frames_rejected_duplicate});
  if (v != InputVerdict::kAccepted) return v;
  have_frame_ = true;
  last_frame_t_ns_ = frame.t_ns;
  while (frames_.size() >= frame_capacity_) {  // kDropOldest (kBlock waited for room)
    frames_.pop_front();
    ++c_.frames_dropped_queue_full;
  }
  frames_.push_back({std::move(frame), arrival});
  ++c_.frames_accepted;
  work_.notify_one();  // the frame may be ready, or release IMU samples held back
  return InputVerdict::kAccepted;
}

bool StreamInbox::HeadFrameReady() const {
  if (frames_.empty()) return false;
  return !open_ || imu_ended_ || (have_imu_ && frames_.front().frame.t_ns <= last_imu_t_ns_);
}

bool StreamInbox::ImuToHandOut() const {
  if (imu_.empty()) return false;
  if (!open_ || imu_ended_ || imu_.size() >= imu_capacity_) return true;
  return have_frame_ && imu_.front().sample.t_ns <= last_frame_t_ns_ + lead_ns_;
}

StreamInbox::Batch StreamInbox::Take() {
  std::unique_lock<std::mutex> lock(mutex_);
  work_.wait(lock, [&] { return ImuToHandOut() || HeadFrameReady() || (!open_ && frames_.empty()); });
  Batch b;
  if (HeadFrameReady()) {
    const int64_t t_frame = frames_.front().frame.t_ns;
    while (!imu_.empty() && imu_.front().sample.t_ns <= t_frame) {
      b.imu.push_back(std::move(imu_.front()));
      imu_.pop_front();
    }
    b.frame = std::move(frames_.front());
    frames_.pop_front();
  } else if (ImuToHandOut()) {
    // Those within the lead (or all, once closed); from a full queue at least a quarter.
    const std::size_t at_least = imu_.size() >= imu_capacity_ ? std::max<std::size_t>(1, imu_capacity_ / 4) : 0;
    while (!imu_.empty() && (b.imu.size() < at_least || ImuToHandOut())) {
      b.imu.push_back(std::move(imu_.front()));
      imu_.pop_front();
    }
  } else {
    b.end = true;  // closed, nothing left
  }
  room_.notify_all();
  return b;
}

InboxCounters StreamInbox::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  InboxCounters c = c_;
  c.imu_depth = imu_.size();
  c.frame_depth = frames_.size();
  return c;
}

}  // namespace tdvio
