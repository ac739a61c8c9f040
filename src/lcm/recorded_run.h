// What a node published, read back from an LCM log that lcm-logger recorded: the camera-rate
// estimates (the last one with an estimate: the live td), the IMU-rate messages (their
// largest gap, by the logger's receive times and by stamps) and the last status. Used by
// tdvio_lcmlog_summary, scripts/lcm_demo.sh and the end-to-end tests.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>

#include "lcm/messages.h"
#include "lcm/node_options.h"

namespace tdvio {

struct RecordedRun {
  int64_t events = 0;                 ///< all events of the log
  int64_t estimates = 0;              ///< estimate_t messages
  int64_t estimates_with_estimate = 0;
  int64_t frames_dropped = 0;         ///< estimates whose frame_status is "dropped"
  std::optional<estimate_t> last;     ///< the last estimate with has_estimate
  int64_t imu_rate = 0;               ///< imu_rate_t messages
  int64_t imu_rate_valid = 0;
  /// Largest gap between consecutive valid IMU-rate messages: by the logger's receive time
  /// (wall clock) and by their stamps (IMU time) [ms].
  double imu_rate_max_receive_gap_ms = 0;
  double imu_rate_max_stamp_gap_ms = 0;
  int64_t status_messages = 0;
  std::optional<status_t> last_status;
  int64_t undecodable = 0;            ///< node messages that did not decode
  /// The input channels' messages the log holds (when the logger recorded everything).
  int64_t imu_inputs = 0, frame_inputs = 0;
};

/// Reads `path` (InputError when it cannot be opened).
RecordedRun ReadRecordedRun(const std::string& path, const LcmChannels& channels);

/// A few lines: estimates, the final td ± sigma, IMU-rate gaps, the status counters.
void PrintRecordedRun(std::ostream& os, const RecordedRun& run);
/// The same as JSON (InputError when the file cannot be written).
void WriteRecordedRunJson(const std::string& path, const RecordedRun& run);

}  // namespace tdvio
