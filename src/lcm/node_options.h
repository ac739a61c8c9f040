// Options of the LCM node (tdvio_lcm_node): channel names, LCM queues, the status period and
// the streaming estimator's queues. They live in the node's --config file beside the
// estimator options, under their own top-level key `lcm_node:` (every key optional):
//
//   mode: msckf              # estimator options (tdvio/filter/estimator_options.h)
//   lcm_node:
//     channels: {imu: TDVIO_IMU, image: TDVIO_IMAGE, features: TDVIO_FEATURES, ...}
//     status_period_s: 1
//     streaming: {frame_policy: drop_oldest, ...}   # StreamingOptions
//
// The same Fields() tables as the estimator's (tdvio/core/options_table.h), plus t.Text()
// for the channel names; loading is strict (an unknown key, a bad type or value is an
// InputError naming the file and the key).
#pragma once

#include <ostream>
#include <string>

#include "tdvio/core/options_table.h"
#include "tdvio/filter/estimator_options.h"
#include "tdvio/pipeline/streaming_estimator.h"

namespace tdvio {

struct LcmChannels {
  std::string imu = "TDVIO_IMU";            ///< in: imu_sample_t
  std::string image = "TDVIO_IMAGE";        ///< in: image_t (mono8)
  std::string features = "TDVIO_FEATURES";  ///< in: features_t
  std::string estimate = "TDVIO_ESTIMATE";  ///< out: estimate_t, one per frame
  std::string imu_rate = "TDVIO_IMU_RATE";  ///< out: imu_rate_t, one per accepted IMU sample
  std::string status = "TDVIO_STATUS";      ///< out: status_t, every status_period_s

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Text("imu", s.imu, "IMU samples in (tdvio.imu_sample_t)");
    t.Text("image", s.image, "8-bit gray images in (tdvio.image_t)");
    t.Text("features", s.features, "pre-tracked features in (tdvio.features_t)");
    t.Text("estimate", s.estimate, "camera-rate estimates out (tdvio.estimate_t)");
    t.Text("imu_rate", s.imu_rate, "IMU-rate states out (tdvio.imu_rate_t)");
    t.Text("status", s.status, "status out (tdvio.status_t)");
  }
};

struct LcmNodeOptions {
  LcmChannels channels;
  /// Status message period (wall clock) [s].
  double status_period_s = 1.0;
  /// Messages LCM keeps per subscription while the handler thread is busy (its default is 30;
  /// beyond it LCM drops the oldest, uncounted): IMU at 200-1000 Hz needs more.
  int imu_lcm_queue = 5000;
  int frame_lcm_queue = 30;
  /// At shutdown, how long the node waits for its last messages to come back from the LCM
  /// provider (its flush: see LcmNode::Flush) [s].
  double flush_timeout_s = 2.0;
  /// The streaming estimator's queues: the live defaults (frames dropped oldest-first when
  /// the filter falls behind, counted; IMU samples never dropped).
  StreamingOptions streaming;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Section("channels", s.channels);
    t.Field("status_period_s", s.status_period_s, OptionRange::Positive(),
            "status message period (wall clock) [s]");
    t.Field("imu_lcm_queue", s.imu_lcm_queue, OptionRange::AtLeast(1),
            "IMU messages LCM queues while the handler is busy");
    t.Field("frame_lcm_queue", s.frame_lcm_queue, OptionRange::AtLeast(1),
            "image / feature messages LCM queues while the handler is busy");
    t.Field("flush_timeout_s", s.flush_timeout_s, OptionRange::NonNegative(),
            "at shutdown, wait at most this long for the last messages to leave [s]");
    t.Section("streaming", s.streaming);
  }
  /// "" when valid, else the reason (names the key, "lcm_node.channels.imu" ...).
  std::string validate() const;
  /// The effective options as YAML (the `lcm_node:` section).
  void Print(std::ostream& os) const;
};

/// What the node's --config holds: the estimator options and the node's.
struct LcmNodeConfig {
  EstimatorOptions estimator;
  LcmNodeOptions node;
};

/// Reads a --config file (estimator keys at the top level, the node's under `lcm_node:`).
/// InputError naming the file and key for an unknown key, a bad type or an invalid value.
LcmNodeConfig LoadLcmNodeConfig(const std::string& path);
/// Same, from YAML text; `source` names it in messages.
LcmNodeConfig ParseLcmNodeConfig(const std::string& yaml_text, const std::string& source);

}  // namespace tdvio
