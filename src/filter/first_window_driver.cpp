#include "filter/first_window_driver.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <utility>

#include "tdvio/core/time.h"
#include "filter/estimator_mode.h"
#include "propagation/imu_buffer.h"
#include "state/state.h"

namespace tdvio {

FirstWindowDriver::FirstWindowDriver(const EstimatorOptions& options, int window_frames)
    : options_(options),
      recorder_(window_frames > 0, window_frames, options.msckf.relinearize_min_td_change_s,
                options.msckf.relinearize_passes) {}

void FirstWindowDriver::Disable() {
  recorder_ = FirstWindowRecorder(false, 0, 0.0);
  relinearize_due_ = false;
  search_due_ = false;
}

bool FirstWindowDriver::TdSearchEnabled() const {
  return options_.msckf.td_search_sigmas > 0.0 && options_.estimate_td;
}

void FirstWindowDriver::OnFrame(const CameraFrame& frame, const EstimatorMode& mode,
                                double td_s) {
  if (!recorder_.recording()) return;
  recorder_.Add(frame);
  if (mode.updates_done() > 0 && recorder_.ShouldRelinearize(td_s)) {
    relinearize_due_ = true;
  } else if (mode.updates_done() == 0 && TdSearchEnabled() &&
             recorder_.ShouldSearch(mode.first_update_attempted(), TdSearchExtraFrames())) {
    search_due_ = true;
  }
}

std::string FirstWindowDriver::TakeMessage() {
  std::string m;
  m.swap(message_);
  return m;
}

void FirstWindowDriver::AppendMessage(const std::string& text) {
  if (!message_.empty()) message_ += "; ";
  message_ += text;
}

void FirstWindowDriver::RunDue(FirstWindowHost* host, bool flushing) {
  const ImuBuffer& imu = host->imu_data();
  if (search_due_) {
    if (!recorder_.holds_window() || host->filter_mode().updates_done() > 0) {
      search_due_ = false;  // the recording ended, or the filter has updated by now
    } else if (flushing ||
               (!imu.empty() &&
                imu.newest_t_ns() >=
                    recorder_.last_frame_t_ns() +
                        SecondsToNs(recorder_.start_td_s() + options_.msckf.td_search_sigmas *
                                                                 options_.prior.td_sigma_s))) {
      search_due_ = false;
      SearchTd(host);
    }
  }
  // A pass runs once the IMU covers the recorded window's last frame at the new td (its IMU
  // time moved with td); again, before any new frame, while a pass leaves another due.
  while (relinearize_due_) {
    const int64_t needed_ns =
        recorder_.last_frame_t_ns() + SecondsToNs(host->filter_state().td().td_s());
    if (imu.empty() || imu.newest_t_ns() < needed_ns) return;
    relinearize_due_ = false;
    Relinearize(host);  // keeps the filter if it fails
  }
}

void FirstWindowDriver::AfterPass(const FirstWindowHost& host) {
  // The re-run's first update moved td by more than the threshold again: once more at the
  // new td (msckf.relinearize_passes; docs/math/msckf.md, "Re-linearising the first window").
  // With td moved back, frames before the guess were left out and the re-run's first update
  // comes with a later frame: the recording goes on until it has.
  if (host.filter_mode().updates_done() == 0) {
    recorder_.Resume();
  } else if (recorder_.ShouldRepeat(host.filter_state().td().td_s())) {
    relinearize_due_ = true;
  }
}

void FirstWindowDriver::Relinearize(FirstWindowHost* host) {
  const double td_s = host->filter_state().td().td_s();
  const double moved_ms = 1e3 * (td_s - recorder_.start_td_s());
  const std::vector<CameraFrame> frames = recorder_.BeginPass(td_s);
  // The current filter stays if the rebuild or the re-run fails.
  FilterParts old = host->TakeFilter();
  FirstWindowRun run(options_.health);
  const std::string why = host->RunWindow(recorder_.guess(), frames, *old.mode, td_s, &run);
  if (!why.empty()) {
    host->PutFilter(std::move(old));
    recorder_.Release();
    AppendMessage("first window not re-linearised: " + why);
    return;
  }
  std::ostringstream os;
  os << std::fixed << std::setprecision(3);
  // The re-run's first update found no usable track (tried within the recorded frames), and
  // the run before it had moved td within the linear range: that run is kept
  // (msckf.relinearize_linear_range_sigma; docs/math/msckf.md, "Re-linearising the first
  // window").
  const double linear_range_s =
      options_.msckf.relinearize_linear_range_sigma * options_.prior.td_sigma_s;
  if (host->filter_mode().updates_done() == 0 && host->filter_mode().first_update_attempted() &&
      std::abs(moved_ms) <= 1e3 * linear_range_s && old.state->td_sigma_s() <= linear_range_s) {
    host->PutFilter(std::move(old));
    recorder_.Release();
    os << "first window re-run at td " << 1e3 * td_s << " ms discarded (pass "
       << recorder_.passes() << ": its first update had no usable track; the run before "
       << "had moved td by " << moved_ms << " ms, within the linear range)";
    AppendMessage(os.str());
    return;
  }
  if (run.attempt_failed && options_.msckf.window_velocity_solve) {
    RetryWithWindowVelocity(host, frames, *old.mode, td_s, &run, &os);
    os << "; ";
  }
  os << "first window re-linearised at td " << 1e3 * td_s << " ms (pass " << recorder_.passes()
     << "; the first update had moved td by " << moved_ms << " ms";
  if (run.left_out > 0) os << "; " << run.left_out << " frame(s) before the initial guess left out";
  if (run.dropped > 0) os << "; " << run.dropped << " frame(s) dropped in the re-run";
  os << ")";
  AppendMessage(os.str());
  host->AdoptMonitor(&run);
  AfterPass(*host);
}

bool FirstWindowDriver::RetryWithWindowVelocity(FirstWindowHost* host,
                                                const std::vector<CameraFrame>& frames,
                                                const EstimatorMode& fresh_from, double td_s,
                                                FirstWindowRun* run, std::ostringstream* os) {
  const double sigma_v = options_.init.sigma_velocity_mps;
  const WindowVelocityResult v = run->velocity;
  if (!v.ok) {
    *os << "window velocity not solved: " << v.why;
    return false;
  }
  if (!(v.dv_G.norm() <= options_.msckf.window_velocity_max_sigmas * sigma_v)) {
    *os << "window velocity correction of " << v.dv_G.norm() << " m/s refused (beyond "
        << options_.msckf.window_velocity_max_sigmas << " prior sigmas)";
    return false;
  }
  FilterParts failed = host->TakeFilter();
  FirstWindowRun retry(options_.health);
  InitGuess guess = recorder_.guess();
  guess.x.v_G_I += v.dv_G;
  const std::string why = host->RunWindow(guess, frames, fresh_from, td_s, &retry);
  if (!why.empty() || retry.attempt_failed || !retry.attempted) {
    host->PutFilter(std::move(failed));
    *os << "the run with the guess's velocity corrected by " << v.dv_G.norm()
        << " m/s had no usable first update either";
    return false;
  }
  recorder_.CorrectGuessVelocity(v.dv_G);
  *run = std::move(retry);
  *os << "the guess's velocity corrected by " << v.dv_G.norm() << " m/s (" << v.tracks_used
      << " tracks of the window)";
  return true;
}

void FirstWindowDriver::SearchTd(FirstWindowHost* host) {
  const MsckfModeOptions& k = options_.msckf;
  const std::vector<CameraFrame> frames = recorder_.frames();
  FilterParts old = host->TakeFilter();
  FilterParts best;
  FirstWindowRun best_run(options_.health);
  double best_td_s = 0.0;
  int64_t best_used = 0;
  int tried = 0;
  for (const double td_s : TdSearchGrid(recorder_.start_td_s(), options_.prior.td_sigma_s,
                                        k.td_search_sigmas, k.td_search_step_sigma)) {
    if (host->imu_data().newest_t_ns() < frames.back().t_ns + SecondsToNs(td_s)) continue;
    FirstWindowRun run(options_.health);
    ++tried;
    if (!host->RunWindow(recorder_.guess(), frames, *old.mode, td_s, &run).empty()) continue;
    // A run whose updates leave td's sigma beyond the linear range has not determined td.
    const double linear_range_s = k.relinearize_linear_range_sigma * options_.prior.td_sigma_s;
    if (host->filter_mode().updates_done() > 0 && run.tracks_used > best_used &&
        host->filter_state().td_sigma_s() <= linear_range_s) {
      best = host->TakeFilter();
      best_td_s = td_s;
      best_used = run.tracks_used;
      best_run = std::move(run);
    }
  }
  std::ostringstream os;
  os << std::fixed << std::setprecision(3);
  if (!best.state) {
    // No run updated: the filter goes on as it was (the health monitor judges it).
    host->PutFilter(std::move(old));
    os << "coarse td search: no run of the first window determined td (" << tried
       << " td values)";
    AppendMessage(os.str());
    return;
  }
  host->PutFilter(std::move(best));
  recorder_.BeginPass(best_td_s);
  host->AdoptMonitor(&best_run);
  os << "coarse td search: first window run at td " << 1e3 * best_td_s << " ms (of " << tried
     << " td values; its first update used " << best_used << " tracks)";
  AppendMessage(os.str());
  AfterPass(*host);
}

int FirstWindowDriver::TdSearchExtraFrames() const {
  const std::vector<CameraFrame>& f = recorder_.frames();
  if (f.size() < 2 || f[1].t_ns <= f[0].t_ns) return 0;
  const double dt_s = 1e-9 * static_cast<double>(f[1].t_ns - f[0].t_ns);
  return static_cast<int>(
      std::ceil(options_.msckf.td_search_sigmas * options_.prior.td_sigma_s / dt_s - 1e-9));
}

}  // namespace tdvio
