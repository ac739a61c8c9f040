// A dataset replayed through the StreamingEstimator (tdvio/pipeline/streaming_estimator.h)
// from two producer threads, one per sensor, as a live system would feed it: at R times real
// time (the IMU and the frames each at their stamp's wall time), or as fast as the filter
// goes (R = 0). The outputs are gathered into a ReplayResult, so that the replay's files and
// summary (run_output.h) are written as for the deterministic replay (replay.h), which
// stays the oracle: at R = 0 nothing is dropped and the results are its own.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>

#include "tdvio/io/dataset.h"
#include "tdvio/pipeline/streaming_estimator.h"
#include "pipeline/replay.h"

namespace tdvio {

struct StreamedReplayOptions {
  /// R > 0: R times real time; 0: as fast as the filter goes.
  double rate = 0.0;
  /// Runs on the frame producer's thread before each frame is added (the image front end);
  /// false drops the frame with the reason in *why.
  std::function<bool(CameraFrame* frame, std::string* why)> prepare_frame;
  /// Instead: the frame producer decodes each frame's image and adds it with AddImage (the
  /// estimator's own front-end thread, SetImageFrontend, makes the observations). A frame
  /// whose image cannot be read is dropped with the reason.
  bool images = false;
  /// Called from the calling thread about every 0.2 s with (frames output, total).
  std::function<void(int64_t, int64_t)> on_progress;
  /// Frames and IMU samples after this IMU time are not fed (0 = all).
  int64_t end_t_ns = 0;
};

/// The streaming options of a replay: at rate 0 no frame is dropped (kBlock), the IMU queue
/// holds the whole dataset and the filter sees the deterministic replay's order
/// (max_imu_lead_s = 0); at R > 0 the live defaults (frames dropped oldest-first when the
/// filter falls behind). Either way every output is kept for the result.
StreamingOptions StreamedReplayStreamingOptions(double rate, const Dataset& dataset);

struct StreamedReplayResult {
  /// records and frames from the outputs; a frame dropped at the full frame queue appears in
  /// frames as kDropped with the reason; counters are the Estimator's; landmarks (mode slam)
  /// StreamingEstimator::Landmarks() at the end of the input.
  ReplayResult replay;
  StreamingStatus status;  ///< at the end
};

/// Starts `estimator` (configured, not running), feeds `dataset` from two threads, then
/// Stop(kDrain). InputError if `options.rate` is negative or not finite.
StreamedReplayResult RunStreamedReplay(const Dataset& dataset, StreamingEstimator* estimator,
                                       const StreamedReplayOptions& options);

/// Queues, drops, rejections and latency percentiles, a few lines.
void PrintStreamingStatus(std::ostream& os, const StreamingStatus& status);

}  // namespace tdvio
