#include "pipeline/streamed_replay.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <ostream>
#include <thread>
#include <utility>
#include <vector>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "pipeline/image_prefetcher.h"

namespace tdvio {

StreamingOptions StreamedReplayStreamingOptions(double rate, const Dataset& dataset) {
  StreamingOptions so;
  so.output_capacity = static_cast<int>(dataset.frames.size()) + 1;
  if (rate == 0.0) {
    so.frame_policy = FramePolicy::kBlock;
    so.imu_queue_capacity = static_cast<int>(dataset.imu.size()) + 1;
    so.max_imu_lead_s = 0.0;
  }
  return so;
}

StreamedReplayResult RunStreamedReplay(const Dataset& dataset, StreamingEstimator* estimator,
                                       const StreamedReplayOptions& options) {
  if (!std::isfinite(options.rate) || options.rate < 0) {
    throw InputError("--rate: expected 0 (as fast as the filter goes) or a positive factor");
  }
  using Clock = std::chrono::steady_clock;
  StreamedReplayResult out;
  ReplayResult& result = out.replay;
  const int64_t t0_ns = dataset.imu.empty() ? 0 : dataset.imu.front().t_ns;
  const int64_t total = static_cast<int64_t>(dataset.frames.size());
  auto fed = [&](int64_t t_ns) { return options.end_t_ns <= 0 || t_ns <= options.end_t_ns; };

  const Clock::time_point start = Clock::now();
  // The stamp's wall time at `rate` (none at rate 0).
  auto pace = [&](int64_t t_ns) {
    if (options.rate <= 0) return;
    const double dt_s = DtSeconds(t_ns, t0_ns) / options.rate;
    std::this_thread::sleep_until(start + std::chrono::nanoseconds(SecondsToNs(std::max(0.0, dt_s))));
  };
  std::vector<FrameResult> frontend_drops;  // the frame thread's, read after it is joined
  std::atomic<int> producers_done{0};
  std::exception_ptr frame_error;  // what the front end threw, re-thrown here
  estimator->Start();
  std::thread imu([&] {
    for (const ImuSample& s : dataset.imu) {
      if (!fed(s.t_ns)) break;
      pace(s.t_ns);
      estimator->AddImu(s);  // rejections are counted in Status()
    }
    ++producers_done;
  });
  std::thread frames([&] {
    try {
      for (const CameraFrame& f : dataset.frames) {
        if (!fed(f.t_ns)) break;
        pace(f.t_ns);
        if (options.images) {
          const cv::Mat gray = f.image_path.empty() ? cv::Mat() : ReadGrayImage(f.image_path);
          if (gray.empty()) {
            FrameResult r;
            r.t_cam_ns = f.t_ns;
            r.status = FrameStatus::kDropped;
            r.message = f.image_path.empty() ? "front end: image file missing"
                                             : "front end: unreadable image";
            frontend_drops.push_back(r);
            continue;
          }
          estimator->AddImage(f.t_ns, gray);
          continue;
        }
        CameraFrame prepared = f;
        std::string why;
        if (options.prepare_frame && !options.prepare_frame(&prepared, &why)) {
          FrameResult r;
          r.t_cam_ns = f.t_ns;
          r.status = FrameStatus::kDropped;
          r.message = "front end: " + why;
          frontend_drops.push_back(r);
          continue;
        }
        estimator->AddFeatures(prepared.t_ns, std::move(prepared.features));
      }
    } catch (...) {
      frame_error = std::current_exception();
    }
    ++producers_done;
  });
  // Progress from this thread while the producers run.
  while (producers_done.load() < 2) {
    if (options.on_progress) options.on_progress(estimator->Status().outputs, total);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  imu.join();
  frames.join();
  if (frame_error) {
    estimator->Stop(StreamingEstimator::StopMode::kDiscard);
    std::rethrow_exception(frame_error);
  }
  estimator->Stop(StreamingEstimator::StopMode::kDrain);
  result.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  out.status = estimator->Status();
  if (options.on_progress) options.on_progress(out.status.outputs, total);

  // The outputs, with the frames dropped before the filter (front end, full queue) in order.
  std::vector<StreamOutput> outputs = estimator->Drain();
  std::map<int64_t, FrameResult> by_stamp;
  for (const FrameResult& r : frontend_drops) by_stamp[r.t_cam_ns] = r;
  for (const StreamOutput& o : outputs) by_stamp[o.frame.t_cam_ns] = o.frame;
  for (const CameraFrame& f : dataset.frames) {
    if (!fed(f.t_ns) || by_stamp.count(f.t_ns) > 0) continue;
    FrameResult r;
    r.t_cam_ns = f.t_ns;
    r.status = FrameStatus::kDropped;
    r.message = options.images ? "streaming: dropped at a full image or frame queue, or refused "
                                 "by the front end (see the streaming statistics)"
                               : "streaming: dropped at the full frame queue (the filter fell behind)";
    by_stamp[f.t_ns] = r;
  }
  std::map<std::string, int64_t> messages;
  for (const auto& kv : by_stamp) {
    result.frames.push_back(kv.second);
    if (!kv.second.message.empty()) ++messages[FrameMessageKind(kv.second.message)];
  }
  for (const StreamOutput& o : outputs) {
    if (o.frame.status == FrameStatus::kStopped && !result.stopped) {
      result.stopped = true;
      result.stop_reason = o.frame.message;
    }
    if (!o.has_estimate) continue;
    ReplayRecord rec;
    rec.t_cam_ns = o.frame.t_cam_ns;
    rec.status = o.frame.status;
    rec.estimate = o.estimate;
    rec.identifiability = o.identifiability.status;
    result.records.push_back(rec);
  }
  if (!outputs.empty()) result.health = outputs.back().health;
  result.counters = out.status.estimator;
  result.landmarks = estimator->Landmarks();  // at the end of the input (Stop(kDrain))
  result.identifiability = out.status.identifiability;
  if (!outputs.empty()) {
    result.identifiability_td_variance_reduction =
        outputs.back().identifiability.td_variance_reduction;
  }
  result.frames_dropped_by_frontend = static_cast<int64_t>(frontend_drops.size());
  result.gating_probability = estimator->estimator_options().update.gating_probability;
  result.msckf_gating_probability = estimator->estimator_options().msckf.updater.gating_probability;
  result.t0_ns = t0_ns;
  if (!dataset.imu.empty()) {
    int64_t t0 = dataset.imu.front().t_ns, t1 = dataset.imu.back().t_ns;
    if (options.end_t_ns > 0) t1 = std::min(t1, options.end_t_ns);
    if (!dataset.frames.empty()) {
      t0 = std::max(t0, dataset.frames.front().t_ns);
      t1 = std::min(t1, dataset.frames.back().t_ns);
    }
    result.data_s = t1 > t0 ? DtSeconds(t1, t0) : 0.0;
  }
  result.frame_messages.assign(messages.begin(), messages.end());
  std::sort(result.frame_messages.begin(), result.frame_messages.end(),
            [](const auto& a, const auto& b) { return a.second > b.second; });
  return out;
}

void PrintStreamingStatus(std::ostream& os, const StreamingStatus& s) {
  auto pct = [&](const char* what, const LatencyPercentiles& p) {
    os << "  " << what << ": median " << p.p50_ms << " ms, p90 " << p.p90_ms << " ms, p99 "
       << p.p99_ms << " ms, max " << p.max_ms << " ms (" << p.count << " outputs)\n";
  };
  os << "streaming: " << s.imu_accepted << " IMU samples and " << s.frames_accepted
     << " frames accepted; " << s.imu_fed << " and " << s.frames_fed << " fed to the filter; "
     << s.outputs << " camera-rate outputs\n";
  os << "  frames dropped at the full frame queue: " << s.frames_dropped_queue_full
     << "; rejected: IMU out of order " << s.imu_rejected_out_of_order << ", duplicate "
     << s.imu_rejected_duplicate << ", non-finite " << s.imu_rejected_non_finite
     << "; frames out of order " << s.frames_rejected_out_of_order << ", duplicate "
     << s.frames_rejected_duplicate << ", non-finite " << s.frames_rejected_non_finite
     << "; IMU gaps " << s.imu_gaps << "\n";
  if (s.images_accepted > 0) {
    os << "  images: " << s.images_accepted << " accepted, " << s.images_processed
       << " through the front-end thread (" << s.frontend_ms_mean << " ms per image), "
       << s.images_dropped_queue_full << " dropped at the full image queue, "
       << s.images_refused_by_frontend << " refused by the front end\n";
  }
  os << "  arrival-to-output latency (wall clock):\n";
  pct("camera-rate, from the last input it needed", s.camera_latency);
  pct("camera-rate, from the frame's arrival", s.camera_frame_age);
  pct("IMU-rate, from the sample's arrival", s.imu_rate_latency);
  if (!s.error.empty()) os << "  error: " << s.error << "\n";
}

}  // namespace tdvio
