#include "pipeline/latency_stats.h"

#include <algorithm>
#include <cmath>

namespace tdvio {

LatencyStats::LatencyStats(std::size_t window) : window_(window == 0 ? 1 : window) {
  ring_.reserve(std::min<std::size_t>(window_, 4096));
}

void LatencyStats::Record(int64_t latency_ns) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (ring_.size() < window_) {
    ring_.push_back(latency_ns);
  } else {
    ring_[next_] = latency_ns;
    next_ = (next_ + 1) % window_;
  }
  ++count_;
}

LatencyPercentiles LatencyStats::Percentiles() const {
  std::vector<int64_t> v;
  LatencyPercentiles p;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    v = ring_;
    p.count = count_;
  }
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  // Nearest rank: the smallest value with at least q of the values at or below it.
  auto at = [&](double q) {
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return 1e-6 * static_cast<double>(v[std::min(v.size(), std::max<std::size_t>(rank, 1)) - 1]);
  };
  p.p50_ms = at(0.50);
  p.p90_ms = at(0.90);
  p.p99_ms = at(0.99);
  p.max_ms = 1e-6 * static_cast<double>(v.back());
  return p;
}

void LatencyStats::Clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  ring_.clear();
  next_ = 0;
  count_ = 0;
}

}  // namespace tdvio
