#include "eval/divergence_tracker.h"

namespace tdvio {

void DivergenceTracker::AddFrame(double t_s, bool beyond) {
  if (!beyond) {
    if (in_stretch_) EndStretch();
    return;
  }
  if (!in_stretch_) {
    in_stretch_ = true;
    stretch_start_s_ = t_s;
    stretch_had_loss_ = false;
  }
  stretch_last_s_ = t_s;
  if (!confirmed_ && t_s - stretch_start_s_ >= hold_s_) Confirm();
}

void DivergenceTracker::AddLoss(double t_s) {
  bool confirmed = false;
  double onset_s = t_s;
  if (in_stretch_) {
    confirmed = true;
    onset_s = stretch_start_s_;
    stretch_had_loss_ = true;
    if (!confirmed_) Confirm();  // the filter saw it before the hold did
    EndStretch();
  } else if (have_last_stretch_ && t_s - last_stretch_end_s_ <= hold_s_) {
    confirmed = true;
    onset_s = last_stretch_start_s_;
  }
  if (!first_loss_seen_) {
    first_loss_seen_ = true;
    first_loss_false_alarm_ = !confirmed;
    if (confirmed) delay_s_ = t_s - onset_s;
  }
}

void DivergenceTracker::Finish() {
  if (!in_stretch_) return;
  // A divergence the run's end cut short counts once it spans two frames.
  if (!confirmed_ && stretch_last_s_ > stretch_start_s_) Confirm();
  EndStretch();
}

void DivergenceTracker::Confirm() {
  confirmed_ = true;
  if (!diverged_) {
    diverged_ = true;
    onset_s_ = stretch_start_s_;
  }
}

void DivergenceTracker::EndStretch() {
  if (confirmed_ && !stretch_had_loss_) silent_ = true;
  in_stretch_ = false;
  confirmed_ = false;
  have_last_stretch_ = true;
  last_stretch_start_s_ = stretch_start_s_;
  last_stretch_end_s_ = stretch_last_s_;
}

}  // namespace tdvio
