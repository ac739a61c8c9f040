// A burst of messages published on an LCM URL, for the stock-tool checks of issue 17
// (tdvio_lcm_burst; docs/RESULTS.md, section 11): COUNT messages of BYTES (a counter in the
// first 8 bytes, as tools/lcm_burst_log.py writes them) at RATE_HZ (0: back to back), then
// either the lcm_t destroyed at once (what loses the provider's queue) or flushed first
// (lcm/flush.h).
#pragma once

#include <cstdint>
#include <string>

namespace tdvio {

struct LcmBurstOptions {
  std::string url;
  std::string channel = "BURST";
  int count = 20;
  int bytes = 64;        ///< >= 8
  double rate_hz = 0.0;  ///< 0: back to back
  bool flush = true;     ///< FlushLcm before the lcm_t is destroyed
  double flush_timeout_s = 2.0;
  /// "" when valid, else the reason.
  std::string validate() const;
};

struct LcmBurstResult {
  int64_t published = 0;       ///< publish() returned 0
  int64_t publish_failures = 0;
  bool flush_confirmed = false;
  double flush_ms = 0;
  double publish_ms = 0;       ///< wall time of the publishing
};

/// InputError for invalid options or when LCM cannot be opened at the URL.
LcmBurstResult PublishLcmBurst(const LcmBurstOptions& options);

}  // namespace tdvio
