// The streaming estimator's front-end thread (tdvio/pipeline/streaming_estimator.h,
// AddImage): a bounded queue of gray images (the oldest dropped when full, or the producer
// blocked: FramePolicy) and one thread that turns each into a frame's observations with the
// image front end (image_frontend.h: KLT tracks or AprilGrid corners) and hands the frame on
// (`emit`, the inbox of the filter thread), in stamp order. Image stamps are checked here,
// on the producer's thread. The thread is joined by Stop() and the destructor.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "tdvio/core/types.h"
#include "tdvio/pipeline/streaming_estimator.h"
#include "pipeline/image_frontend.h"
#include "pipeline/stream_inbox.h"

namespace tdvio {

/// The stage's part of StreamingStatus (its fields of the same names).
struct FrontendStageCounters {
  int64_t images_accepted = 0;
  int64_t images_rejected_out_of_order = 0, images_rejected_duplicate = 0;
  int64_t images_rejected_format = 0;  ///< not 8-bit gray, or empty
  int64_t images_rejected_not_running = 0;
  int64_t images_dropped_queue_full = 0;
  int64_t images_refused_by_frontend = 0;  ///< wrong size (the frame is then dropped)
  int64_t images_discarded_on_stop = 0;
  int64_t images_processed = 0;
  std::size_t image_queue_depth = 0;
  double frontend_ms_total = 0;  ///< the front end's own time over images_processed
};

class FrontendStage {
 public:
  /// Hands a prepared frame on; returns what the inbox said.
  using Emit = std::function<InputVerdict(CameraFrame frame, StreamClock::time_point arrival)>;

  FrontendStage(std::unique_ptr<ImageFrontend> frontend, std::size_t capacity,
                FramePolicy policy, Emit emit);
  ~FrontendStage();
  FrontendStage(const FrontendStage&) = delete;
  FrontendStage& operator=(const FrontendStage&) = delete;

  /// Opens the queue and starts the thread (no-op when running).
  void Start();
  /// Closes the queue; with discard drops what is queued (counted), else processes it; joins.
  void Stop(bool discard);
  /// Stopped, empty; stamps, counters and the front end's tracking state forgotten.
  void Clear(std::unique_ptr<ImageFrontend> frontend);

  /// Copies `gray` (the caller may reuse its buffer). Blocks while full with kBlock.
  InputVerdict Push(int64_t t_ns, const cv::Mat& gray, StreamClock::time_point arrival);

  FrontendStageCounters counters() const;

 private:
  struct Item {
    int64_t t_ns;
    cv::Mat gray;
    StreamClock::time_point arrival;
  };
  void Run();

  std::unique_ptr<ImageFrontend> frontend_;  // the thread's while it runs
  const std::size_t capacity_;
  const FramePolicy policy_;
  const Emit emit_;
  mutable std::mutex mutex_;
  std::condition_variable work_, room_;
  std::deque<Item> queue_;
  bool open_ = false;
  bool have_last_ = false;
  int64_t last_t_ns_ = 0;
  FrontendStageCounters c_;
  std::thread thread_;
};

}  // namespace tdvio
