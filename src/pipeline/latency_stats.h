// Latencies of the streaming estimator's outputs: the most recent `window` values kept in a
// ring, their percentiles on demand (StreamingStatus). Thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include "tdvio/pipeline/streaming_estimator.h"

namespace tdvio {

class LatencyStats {
 public:
  /// window >= 1 (0 is taken as 1).
  explicit LatencyStats(std::size_t window);

  void Record(int64_t latency_ns);
  /// Nearest-rank percentiles of the values kept; count is every value recorded.
  LatencyPercentiles Percentiles() const;
  void Clear();

 private:
  mutable std::mutex mutex_;
  std::vector<int64_t> ring_;
  std::size_t window_;
  std::size_t next_ = 0;
  int64_t count_ = 0;
};

}  // namespace tdvio
