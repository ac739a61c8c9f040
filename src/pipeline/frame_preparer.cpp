#include "pipeline/frame_preparer.h"

#include <algorithm>
#include <utility>

#include "tdvio/core/error.h"

namespace tdvio {

FramePreparer::FramePreparer(const std::vector<CameraFrame>& frames, std::size_t count,
                             Prepare prepare, std::size_t depth)
    : frames_(frames),
      count_(std::min(count, frames.size())),
      prepare_(std::move(prepare)),
      queue_(std::max<std::size_t>(depth, 1)) {
  worker_ = std::thread([this] { Work(); });
}

FramePreparer::~FramePreparer() {
  queue_.Close();
  if (worker_.joinable()) worker_.join();
}

void FramePreparer::Work() {
  for (std::size_t i = 0; i < count_; ++i) {
    Item item;
    item.prepared.frame = frames_[i];
    try {
      item.prepared.ok = prepare_(&item.prepared.frame, &item.prepared.why);
    } catch (...) {
      item.error = std::current_exception();
    }
    const bool failed = item.error != nullptr;
    if (!queue_.Push(std::move(item)) || failed) break;  // closed, or nothing after an error
  }
  queue_.Close();  // what was pushed is still delivered; a Next() beyond it throws
}

PreparedFrame FramePreparer::Next() {
  if (taken_ >= count_) {
    throw FilterError("FramePreparer::Next: all " + std::to_string(count_) +
                      " frames were taken already");
  }
  std::optional<Item> item = queue_.Pop();
  if (!item) {
    throw FilterError("FramePreparer::Next: the preparation stopped before frame " +
                      std::to_string(taken_));
  }
  ++taken_;
  if (item->error) std::rethrow_exception(item->error);
  return std::move(item->prepared);
}

}  // namespace tdvio
