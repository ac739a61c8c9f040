#include "lcm/burst.h"

#include <chrono>
#include <cmath>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "tdvio/core/error.h"
#include "lcm/flush.h"

namespace tdvio {

std::string LcmBurstOptions::validate() const {
  if (url.empty()) return "url must be given";
  if (channel.empty()) return "channel must not be empty";
  if (count < 1) return "count must be >= 1";
  if (bytes < 8) return "bytes must be >= 8";
  if (!(rate_hz >= 0) || !std::isfinite(rate_hz)) return "rate_hz must be >= 0";
  if (!(flush_timeout_s >= 0)) return "flush_timeout_s must be >= 0";
  return "";
}

LcmBurstResult PublishLcmBurst(const LcmBurstOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("LCM burst: " + why);
  lcm::LCM lcm(options.url);
  if (!lcm.good()) throw InputError("--lcm-url: cannot open LCM at '" + options.url + "'");
  using Clock = std::chrono::steady_clock;
  LcmBurstResult r;
  std::vector<uint8_t> data(static_cast<size_t>(options.bytes), 0);
  const Clock::time_point start = Clock::now();
  for (int i = 0; i < options.count; ++i) {
    if (options.rate_hz > 0) {
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(i / options.rate_hz)));
    }
    const uint64_t v = static_cast<uint64_t>(i);  // big-endian counter, as lcm_burst_log.py
    for (int b = 0; b < 8; ++b) data[b] = static_cast<uint8_t>(v >> (56 - 8 * b));
    if (lcm.publish(options.channel, data.data(), static_cast<unsigned>(data.size())) == 0) {
      ++r.published;
    } else {
      ++r.publish_failures;
    }
  }
  r.publish_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (options.flush) {
    const LcmFlushResult f =
        FlushLcm(lcm, PrivateFlushChannel(options.channel, &lcm), options.flush_timeout_s);
    r.flush_confirmed = f.confirmed;
    r.flush_ms = f.wait_ms;
  }
  return r;  // lcm destroyed here: at once when !flush
}

}  // namespace tdvio
