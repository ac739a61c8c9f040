// Flushing an LCM provider before its lcm_t is destroyed. LCM has no flush call: what was
// published may still sit in the provider's send path when lcm_destroy() runs, and is then
// lost (docs/RESULTS.md, section 11: a publisher that exits right after a burst loses most
// of it over tcpq://). FlushLcm() publishes a marker on a private channel that it subscribes
// to and handles messages until the marker comes back: a tcpq hub forwards one client's
// messages in order, so everything published before it has reached the hub by then.
#pragma once

#include <string>

#include <lcm/lcm-cpp.hpp>

namespace tdvio {

struct LcmFlushResult {
  bool confirmed = false;  ///< the marker came back within the timeout
  double wait_ms = 0;
};

/// `marker_channel`: a channel nobody else uses (one per process and object). Handles other
/// subscriptions' messages meanwhile. Call from the thread that handles `lcm`.
LcmFlushResult FlushLcm(lcm::LCM& lcm, const std::string& marker_channel, double timeout_s);

/// A marker channel private to this process and `owner`: "<prefix>_FLUSH_<pid>_<address>".
std::string PrivateFlushChannel(const std::string& prefix, const void* owner);

}  // namespace tdvio
