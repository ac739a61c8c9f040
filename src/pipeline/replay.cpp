#include "pipeline/replay.h"

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "pipeline/frame_preparer.h"

namespace tdvio {

std::string FrameMessageKind(const std::string& message) {
  std::string kind;
  kind.reserve(message.size());
  bool in_number = false;
  for (char c : message) {
    const bool digit = (c >= '0' && c <= '9') || (in_number && (c == '.' || c == 'e' || c == '-'));
    if (digit) {
      if (!in_number) kind += '#';
      in_number = true;
    } else {
      in_number = false;
      kind += c;
    }
  }
  return kind;
}

ReplayResult RunReplay(const Dataset& dataset, Estimator* estimator,
                       const ReplayOptions& options) {
  ReplayResult result;
  const auto start = std::chrono::steady_clock::now();
  std::map<std::string, int64_t> messages;
  const int64_t total = static_cast<int64_t>(dataset.frames.size());

  auto take = [&](const FrameResult& fr) {
    result.frames.push_back(fr);
    if (!fr.message.empty()) ++messages[FrameMessageKind(fr.message)];
    if (IsProcessed(fr.status) && estimator->initialized()) {
      ReplayRecord rec;
      rec.t_cam_ns = fr.t_cam_ns;
      rec.status = fr.status;
      rec.estimate = estimator->estimate();
      rec.identifiability = estimator->identifiability().status;
      result.records.push_back(rec);
      if (options.on_processed) options.on_processed(fr, *estimator);
    }
    if (options.on_progress) options.on_progress(static_cast<int64_t>(result.frames.size()), total);
  };
  auto drain = [&]() {
    for (const FrameResult& fr : estimator->TakeDeferredResults()) take(fr);
  };

  size_t i_imu = 0, i_frame = 0;
  int64_t last_t_ns = 0;  // the last sample or frame handed to the estimator
  const auto& imu = dataset.imu;
  const auto& frames = dataset.frames;
  // The front end ahead of the filter on a worker thread (joined when `ahead` goes out of
  // scope, also on an early stop or an exception), for the frames the loop can reach.
  std::unique_ptr<FramePreparer> ahead;
  if (options.prepare_frame && options.prepare_ahead > 0) {
    size_t reachable = frames.size();
    if (options.end_t_ns > 0) {
      // The loop takes frames in order and ends at the first one after end_t_ns.
      reachable = static_cast<size_t>(
          std::find_if(frames.begin(), frames.end(),
                       [&](const CameraFrame& f) { return f.t_ns > options.end_t_ns; }) -
          frames.begin());
    }
    ahead = std::make_unique<FramePreparer>(frames, reachable, options.prepare_frame,
                                            static_cast<size_t>(options.prepare_ahead));
  }
  while ((i_imu < imu.size() || i_frame < frames.size()) && !estimator->stopped()) {
    const bool take_imu =
        i_frame >= frames.size() ||
        (i_imu < imu.size() && imu[i_imu].t_ns <= frames[i_frame].t_ns);
    const int64_t t_ns = take_imu ? imu[i_imu].t_ns : frames[i_frame].t_ns;
    if (options.end_t_ns > 0 && t_ns > options.end_t_ns) break;
    last_t_ns = t_ns;
    if (take_imu) {
      estimator->AddImu(imu[i_imu++]);
      drain();
    } else {
      const CameraFrame* to_add = &frames[i_frame++];
      CameraFrame prepared;
      if (options.prepare_frame) {
        std::string why;
        bool ok = false;
        if (ahead) {
          PreparedFrame p = ahead->Next();
          prepared = std::move(p.frame);
          ok = p.ok;
          why = std::move(p.why);
        } else {
          prepared = *to_add;
          ok = options.prepare_frame(&prepared, &why);
        }
        if (!ok) {
          FrameResult dropped;
          dropped.t_cam_ns = prepared.t_ns;
          dropped.status = FrameStatus::kDropped;
          dropped.message = "front end: " + why;
          ++result.frames_dropped_by_frontend;
          take(dropped);
          continue;
        }
        to_add = &prepared;
      }
      const FrameResult fr = estimator->AddFrame(*to_add);
      if (fr.status != FrameStatus::kDeferred) take(fr);
      drain();
    }
  }
  if (!estimator->stopped()) estimator->Flush();
  drain();

  result.counters = estimator->counters();
  result.gating_probability = estimator->options().update.gating_probability;
  result.msckf_gating_probability = estimator->options().msckf.updater.gating_probability;
  result.stopped = estimator->stopped();
  result.stop_reason = estimator->stop_reason();
  result.health = estimator->health();
  result.landmarks = estimator->landmarks();
  result.identifiability = estimator->identifiability_segments();
  result.identifiability_td_variance_reduction =
      estimator->identifiability().td_variance_reduction;
  result.t0_ns = dataset.imu.empty() ? 0 : dataset.imu.front().t_ns;
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // The span both streams cover (a dataset may carry IMU data far beyond its images), up to
  // where the replay ended (--end-s, or the filter stopped).
  if (!imu.empty()) {
    int64_t t0 = imu.front().t_ns, t1 = std::min(imu.back().t_ns, last_t_ns);
    if (!frames.empty()) {
      t0 = std::max(t0, frames.front().t_ns);
      t1 = std::min(t1, frames.back().t_ns);
    }
    result.data_s = t1 > t0 ? DtSeconds(t1, t0) : 0.0;
  }
  result.frame_messages.assign(messages.begin(), messages.end());
  std::sort(result.frame_messages.begin(), result.frame_messages.end(),
            [](const auto& a, const auto& b) { return a.second > b.second; });
  return result;
}

std::string DiagnoseRun(const ReplayResult& result) {
  if (result.stopped) {
    return "the filter stopped (" + result.stop_reason +
           "); the estimate is the one before the stop";
  }
  const EstimatorCounters& c = result.counters;
  const int64_t after_init = c.frames_used + c.frames_no_update;
  if (result.health.lost) {
    std::ostringstream os;
    os << "the filter lost track at " << std::fixed << std::setprecision(2)
       << DtSeconds(result.health.lost_t_ns, result.t0_ns) << " s (" << result.health.reason
       << ") and did not recover by the end";
    if (result.health.losses > 1) os << " (" << result.health.losses << " losses in all)";
    if (IsStarvedReason(result.health.reason)) {
      os << ": the estimate dead-reckoned from then on";  // the reason says what to change
      return os.str();
    }
    os << ". If the sensor was moving, the initial td or T_cam_imu is probably too far off for "
          "the filter to converge: start from a better guess (e.g. a TD-ICP bootstrap of td and "
          "the rotation) or widen the priors in --config";
    return os.str();
  }
  if (after_init == 0) return "the filter never initialised";
  const double lost = static_cast<double>(c.frames_no_update) / static_cast<double>(after_init);
  if (after_init >= 20 && lost > 0.5) {
    return "the filter lost track: " + std::to_string(static_cast<int>(100 * lost)) +
           "% of the frames after initialisation had no usable update (observations gated, "
           "or tracks that could not be triangulated). If the sensor was moving, the initial "
           "td or T_cam_imu is probably too far off for the filter to converge: start from a "
           "better guess (e.g. a TD-ICP bootstrap of td and the rotation) or widen the priors "
           "in --config; if it barely moved, VIO has too little parallax to work with";
  }
  return "";
}

std::vector<std::string> RunWarnings(const ReplayResult& result) {
  std::vector<std::string> out;
  const EstimatorCounters& c = result.counters;
  if (result.health.recoveries > 0) {
    std::ostringstream os;
    os << "the filter lost track " << result.health.losses << " time(s) (the first at "
       << std::fixed << std::setprecision(2)
       << DtSeconds(result.health.first_lost_t_ns, result.t0_ns) << " s; the last: "
       << result.health.reason << ") and recovered " << result.health.recoveries
       << " time(s) by re-initialising its pose and velocity with the calibration kept: check "
          "the data around then";
    out.push_back(os.str());
  }
  auto percent = [](double x) {
    std::ostringstream s;
    s << std::setprecision(x < 0.1 ? 2 : 3) << 100.0 * x << "%";
    return s.str();
  };
  // Gated fraction against the (1 - p) a consistent filter shows, with room for chance:
  // warn above 3x the expectation and above 2% absolute, on enough measurements.
  auto check_gate = [&](int64_t gated, int64_t tested, double p, const std::string& what) {
    if (tested < 200 || !(p > 0.0 && p < 1.0)) return;
    const double f = static_cast<double>(gated) / static_cast<double>(tested);
    const double expected = 1.0 - p;
    if (f > 3.0 * expected && f > 0.02) {
      out.push_back(percent(f) + " of the " + what + " failed the chi-square gate, " +
                    percent(expected) + " expected at gating probability " +
                    std::to_string(p).substr(0, 5) +
                    ": the noise model is probably too optimistic for this data (IMU noise "
                    "densities measured at rest, or a pixel sigma below the detector's real "
                    "error) or the filter is inconsistent; try larger noise densities in --imu "
                    "or a larger pixel_sigma_px in --config, and compare");
    }
  };
  const int64_t map_tested = c.observations.used + c.observations.gated;
  if (c.msckf.tracks == 0) {
    check_gate(c.observations.gated, map_tested, result.gating_probability, "observations");
  }
  const int64_t tracks_tested = c.msckf.tracks_used + c.msckf.gated;
  check_gate(c.msckf.gated, tracks_tested, result.msckf_gating_probability, "feature tracks");
  // Pure EKF-SLAM: most tracks lost before they spanned the initialisation's frames.
  if (c.msckf.ended_before_init >= 100 && c.msckf.ended_before_init > c.msckf.tracks_used) {
    out.push_back(std::to_string(c.msckf.ended_before_init) + " feature tracks (more than the " +
                  std::to_string(c.msckf.tracks_used) +
                  " used) were lost before they spanned the frames a landmark needs "
                  "(slam.init_observations) and were not used: lower it, or use the hybrid "
                  "(slam.hybrid: true), which makes them MSCKF constraints");
  }
  // Map mode: a frame without update had no observation of the map or had all of them
  // gated (in MSCKF mode a frame on which no track ended has none, normally).
  const int64_t after_init = c.frames_used + c.frames_no_update;
  if (c.msckf.tracks == 0 && after_init >= 20 && DiagnoseRun(result).empty()) {
    const double f = static_cast<double>(c.frames_no_update) / static_cast<double>(after_init);
    if (f > 0.05) {
      out.push_back(percent(f) +
                    " of the frames after initialisation had no usable update (no observation "
                    "of the map, or all of them gated): the estimate dead-reckoned through them");
    }
  }
  return out;
}


}  // namespace tdvio
