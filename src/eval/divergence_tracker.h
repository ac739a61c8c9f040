// The truth's verdict on a Monte Carlo trial, frame by frame: stretches of frames whose error
// the truth calls diverged (eval/monte_carlo.h: IMU NEES or td error far beyond the filter's
// claim), and the filter's own losses checked against them. It tells a
// divergence the filter never reported (silent), the delay of a reported one, and a loss
// the truth does not confirm (false alarm).
#pragma once

#include <cmath>

namespace tdvio {

class DivergenceTracker {
 public:
  /// Diverged: frames beyond the truth's bound over at least hold_s (or up to the run's end).
  explicit DivergenceTracker(double hold_s) : hold_s_(hold_s) {}

  /// One evaluated frame at t_s, beyond the truth's bound or not.
  void AddFrame(double t_s, bool beyond);
  /// The filter declared a loss at t_s. Confirmed when a stretch above the threshold is
  /// running or ended within hold_s before; the estimate after it (a re-initialisation)
  /// starts a new history.
  void AddLoss(double t_s);
  /// At the end of the trial (closes a running stretch).
  void Finish();

  bool diverged() const { return diverged_; }
  /// Start of the first divergence [s] (nan: none).
  double onset_s() const { return diverged_ ? onset_s_ : std::nan(""); }
  /// A divergence ran (and ended, or the run did) without any loss reported during it.
  bool silent() const { return silent_; }
  /// The first loss was not confirmed by the truth.
  bool first_loss_false_alarm() const { return first_loss_false_alarm_; }
  /// First loss - onset of the stretch that confirms it [s] (nan: no confirmed first loss).
  double detection_delay_s() const { return delay_s_; }

 private:
  void Confirm();
  void EndStretch();

  double hold_s_;
  bool in_stretch_ = false, confirmed_ = false, stretch_had_loss_ = false;
  double stretch_start_s_ = 0, stretch_last_s_ = 0;
  bool have_last_stretch_ = false;
  double last_stretch_start_s_ = 0, last_stretch_end_s_ = 0;
  bool diverged_ = false, silent_ = false;
  bool first_loss_seen_ = false, first_loss_false_alarm_ = false;
  double onset_s_ = 0, delay_s_ = std::nan("");
};

}  // namespace tdvio
