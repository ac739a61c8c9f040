// Runs a per-frame preparation (the image front end: decoding, KLT or AprilGrid) on a
// thread of its own, in frame order and at most `depth` frames ahead of the consumer (the
// filter), so that the front end of frame k+1 overlaps the filter's work on frame k. The
// output is the one a sequential run gives, frame for frame: the preparation must depend
// only on the frames it was given (true of the front ends; they never read the filter's
// state). What the preparation throws is re-thrown by Next() for that frame. The thread is
// joined by the destructor, also when the consumer stops early.
#pragma once

#include <cstddef>
#include <exception>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "tdvio/core/types.h"
#include "pipeline/bounded_queue.h"

namespace tdvio {

/// One prepared frame: the frame with the preparation's changes, or why it was refused.
struct PreparedFrame {
  CameraFrame frame;
  bool ok = false;
  std::string why;  ///< the refusal's reason when !ok
};

class FramePreparer {
 public:
  /// Same contract as ReplayOptions::prepare_frame.
  using Prepare = std::function<bool(CameraFrame* frame, std::string* why)>;

  /// Prepares frames[0 .. count) (count is clamped to frames.size()). `frames` and
  /// `prepare` must outlive this object; `prepare` runs on this object's thread only.
  FramePreparer(const std::vector<CameraFrame>& frames, std::size_t count, Prepare prepare,
                std::size_t depth);
  ~FramePreparer();
  FramePreparer(const FramePreparer&) = delete;
  FramePreparer& operator=(const FramePreparer&) = delete;

  /// The next frame in order (blocks until it is ready). Throws what `prepare` threw for
  /// it; throws FilterError when called more than `count` times.
  PreparedFrame Next();

 private:
  struct Item {
    PreparedFrame prepared;
    std::exception_ptr error;
  };
  void Work();

  const std::vector<CameraFrame>& frames_;
  const std::size_t count_;
  Prepare prepare_;
  BoundedQueue<Item> queue_;
  std::size_t taken_ = 0;
  std::thread worker_;
};

}  // namespace tdvio
