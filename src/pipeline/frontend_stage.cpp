#include "pipeline/frontend_stage.h"

#include <chrono>
#include <utility>

namespace tdvio {

FrontendStage::FrontendStage(std::unique_ptr<ImageFrontend> frontend, std::size_t capacity,
                             FramePolicy policy, Emit emit)
    : frontend_(std::move(frontend)),
      capacity_(capacity == 0 ? 1 : capacity),
      policy_(policy),
      emit_(std::move(emit)) {}

FrontendStage::~FrontendStage() { Stop(/*discard=*/true); }

void FrontendStage::Start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (thread_.joinable()) return;
  open_ = true;
  thread_ = std::thread([this] { Run(); });
}

void FrontendStage::Stop(bool discard) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = false;
    if (discard) {
      c_.images_discarded_on_stop += static_cast<int64_t>(queue_.size());
      queue_.clear();
    }
    work_.notify_all();
    room_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

void FrontendStage::Clear(std::unique_ptr<ImageFrontend> frontend) {
  Stop(/*discard=*/true);
  std::lock_guard<std::mutex> lock(mutex_);
  frontend_ = std::move(frontend);
  have_last_ = false;
  last_t_ns_ = 0;
  c_ = FrontendStageCounters();
}

InputVerdict FrontendStage::Push(int64_t t_ns, const cv::Mat& gray,
                                 StreamClock::time_point arrival) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (policy_ == FramePolicy::kBlock) {
    room_.wait(lock, [&] { return !open_ || queue_.size() < capacity_; });
  }
  if (!open_) {
    ++c_.images_rejected_not_running;
    return InputVerdict::kNotRunning;
  }
  if (gray.empty() || gray.type() != CV_8UC1) {
    ++c_.images_rejected_format;
    return InputVerdict::kNonFinite;  // the format's verdict
  }
  if (have_last_ && t_ns < last_t_ns_) {
    ++c_.images_rejected_out_of_order;
    return InputVerdict::kOutOfOrder;
  }
  if (have_last_ && t_ns == last_t_ns_) {
    ++c_.images_rejected_duplicate;
    return InputVerdict::kDuplicate;
  }
  have_last_ = true;
  last_t_ns_ = t_ns;
  while (queue_.size() >= capacity_) {  // kDropOldest (kBlock waited for room)
    queue_.pop_front();
    ++c_.images_dropped_queue_full;
  }
  queue_.push_back({t_ns, gray.clone(), arrival});
  ++c_.images_accepted;
  work_.notify_one();
  return InputVerdict::kAccepted;
}

void FrontendStage::Run() {
  for (;;) {
    Item item;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_.wait(lock, [&] { return !open_ || !queue_.empty(); });
      if (queue_.empty()) return;  // closed and drained
      item = std::move(queue_.front());
      queue_.pop_front();
      room_.notify_one();
    }
    CameraFrame frame;
    frame.t_ns = item.t_ns;
    std::string why;
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = frontend_->ProcessImage(item.gray, &frame, &why);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      c_.frontend_ms_total += ms;
      ++(ok ? c_.images_processed : c_.images_refused_by_frontend);
    }
    if (ok) emit_(std::move(frame), item.arrival);
  }
}

FrontendStageCounters FrontendStage::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  FrontendStageCounters c = c_;
  c.image_queue_depth = queue_.size();
  return c;
}

}  // namespace tdvio
