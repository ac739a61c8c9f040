#include "lcm/flush.h"

#include <unistd.h>

#include <chrono>
#include <cstdint>

namespace tdvio {

namespace {

struct MarkerSeen {
  bool seen = false;
  void On(const lcm::ReceiveBuffer*, const std::string&) { seen = true; }
};

}  // namespace

LcmFlushResult FlushLcm(lcm::LCM& lcm, const std::string& marker_channel, double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  const auto timeout = std::chrono::duration<double>(timeout_s);
  MarkerSeen marker;
  lcm::Subscription* sub = lcm.subscribe(marker_channel, &MarkerSeen::On, &marker);
  const uint8_t byte = 0;
  // Sent again every 100 ms until one comes back (the first may precede the subscription's
  // arrival at the hub).
  Clock::time_point last_sent{};
  while (!marker.seen && Clock::now() - start < timeout) {
    if (Clock::now() - last_sent > std::chrono::milliseconds(100)) {
      lcm.publish(marker_channel, &byte, 1);
      last_sent = Clock::now();
    }
    if (lcm.handleTimeout(10) < 0) break;
  }
  lcm.unsubscribe(sub);
  LcmFlushResult r;
  r.confirmed = marker.seen;
  r.wait_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return r;
}

std::string PrivateFlushChannel(const std::string& prefix, const void* owner) {
  return prefix + "_FLUSH_" + std::to_string(::getpid()) + "_" +
         std::to_string(reinterpret_cast<uintptr_t>(owner));
}

}  // namespace tdvio
