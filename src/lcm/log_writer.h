// A dataset (EuRoC layout, tdvio/io/dataset.h) into an LCM log file, through LCM's own log
// API (lcm::LogFile), so that lcm-logplayer plays it to the node: IMU samples on the IMU
// channel and either each frame's image (image_t, mono8, read from the PNGs) or its
// pre-tracked features (features_t, cam0/features.csv), in stamp order; each event's
// timestamp is its stamp in microseconds (what lcm-logplayer paces by).
//
// For robustness tests the log can be damaged on purpose (LcmLogDamage): a fraction of the
// messages corrupted (truncated, wrong type, wrong size, NaN, in turn), IMU samples delivered
// in bursts, and IMU gaps cut out. Without damage the log is the dataset, message for message.
//
// The log is written, closed, then read back and its events counted: a log that lost
// events (a full disk, a write error) is an InputError, not a silent short log.
#pragma once

#include <cstdint>
#include <string>

#include "lcm/node_options.h"
#include "tdvio/io/dataset.h"

namespace tdvio {

struct LcmLogDamage {
  /// Fraction of all messages corrupted, in turn: truncated by half, fingerprint changed,
  /// 3 bytes appended, one value made NaN (the first IMU value / the first feature's u).
  double corrupt_fraction = 0.0;
  uint64_t seed = 1;
  /// Every burst_period_s of IMU data, burst_samples IMU samples arrive at once (their log
  /// timestamps all that of the last one); 0: no bursts.
  double burst_period_s = 0.0;
  int burst_samples = 20;
  /// Every gap_period_s of IMU data, gap_s of IMU samples are left out; 0: no gaps.
  double gap_period_s = 0.0;
  double gap_s = 0.1;
  /// "" when valid, else the reason.
  std::string validate() const;
};

struct LcmLogOptions {
  enum class Frames { kImages, kFeatures };
  Frames frames = Frames::kFeatures;
  LcmChannels channels;
  LcmLogDamage damage;
};

struct LcmLogStats {
  int64_t imu_events = 0;
  int64_t frame_events = 0;          ///< images or features messages
  int64_t frames_without_image = 0;  ///< images: no PNG, or unreadable (left out)
  int64_t corrupted = 0;             ///< damage.corrupt_fraction
  int64_t imu_cut = 0;               ///< IMU samples left out by damage gaps
  int64_t bytes = 0;                 ///< message payload
  int64_t events_read_back = 0;      ///< = imu_events + frame_events
};

/// Writes `dataset` to the LCM log `path` (overwritten). InputError when the options are
/// invalid, when the dataset has no frames of the asked kind, or the file cannot be written
/// or does not read back complete.
LcmLogStats WriteDatasetLcmLog(const Dataset& dataset, const std::string& path,
                               const LcmLogOptions& options);

}  // namespace tdvio
