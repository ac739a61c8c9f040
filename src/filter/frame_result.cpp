#include "tdvio/filter/frame_result.h"

namespace tdvio {

std::string FrameStatusName(FrameStatus s) {
  switch (s) {
    case FrameStatus::kUpdated: return "updated";
    case FrameStatus::kInitialized: return "initialized";
    case FrameStatus::kNoUpdate: return "no_update";
    case FrameStatus::kHeld: return "held";
    case FrameStatus::kNotInitialized: return "not_initialized";
    case FrameStatus::kDeferred: return "deferred";
    case FrameStatus::kDropped: return "dropped";
    case FrameStatus::kStopped: return "stopped";
  }
  return "unknown";
}

bool IsProcessed(FrameStatus s) {
  return s == FrameStatus::kUpdated || s == FrameStatus::kNoUpdate || s == FrameStatus::kHeld ||
         s == FrameStatus::kInitialized;
}

}  // namespace tdvio
