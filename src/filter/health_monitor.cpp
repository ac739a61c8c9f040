#include "filter/health_monitor.h"

#include <cmath>
#include <sstream>

#include "tdvio/core/time.h"

namespace tdvio {

void HealthMonitor::Reset() {
  window_.clear();
  tested_ = gated_ = 0;
  have_update_ = false;
  last_update_t_ns_ = 0;
  first_t_ns_ = -1;
  refused_since_update_ = 0;
  ended_before_init_since_update_ = 0;
  declared_ = false;
}

std::string HealthMonitor::AddFrame(int64_t t_ns, const FrameResult& r, double td_s,
                                    double max_velocity_sigma_mps, bool covariance_finite) {
  if (declared_) return "";
  if (first_t_ns_ < 0) first_t_ns_ = t_ns;
  std::ostringstream why;
  if (!covariance_finite) {
    why << "diverged: the covariance is not finite";
  } else if (!(std::abs(td_s) <= options_.max_abs_td_s)) {
    why << "diverged: td " << 1e3 * td_s << " ms is beyond +-" << 1e3 * options_.max_abs_td_s
        << " ms";
  } else if (!(max_velocity_sigma_mps <= options_.max_velocity_sigma_mps)) {
    why << "diverged: a velocity sigma of " << max_velocity_sigma_mps << " m/s (beyond "
        << options_.max_velocity_sigma_mps << " m/s)";
  }
  // Gated items of this frame: the map mode's observations, the MSCKF's tracks.
  const bool msckf = r.msckf.tracks > 0;
  // MSCKF: a track triangulated behind a clone or with a large reprojection error at the
  // clones' poses is refused by the estimate as surely as a gated one.
  const int64_t bad_triangulation =
      msckf ? r.msckf.triangulation[static_cast<int>(TriangulationStatus::kBehindCamera)] +
                  r.msckf.triangulation[static_cast<int>(TriangulationStatus::kLargeReprojectionError)]
            : 0;
  const int64_t gated = msckf ? r.msckf.gated + bad_triangulation : r.observations.gated;
  const int64_t tested = msckf ? r.msckf.gated + bad_triangulation + r.msckf.tracks_used
                               : r.observations.gated + r.observations.used;
  window_.push_back({t_ns, tested, gated});
  tested_ += tested;
  gated_ += gated;
  while (!window_.empty() && DtSeconds(t_ns, window_.front().t_ns) > options_.window_s) {
    tested_ -= window_.front().tested;
    gated_ -= window_.front().gated;
    window_.pop_front();
  }
  if (r.status == FrameStatus::kUpdated) {
    have_update_ = true;
    last_update_t_ns_ = t_ns;
    refused_since_update_ = 0;
    ended_before_init_since_update_ = 0;
  } else {
    ended_before_init_since_update_ += r.msckf.ended_before_init;
    // What the state itself refused: gated, or behind the camera at the estimate (map: also
    // inconsistent with the frame's PnP pose; MSCKF: triangulated behind a clone or with a
    // large reprojection error at the clones' poses). Not tracks too short or without
    // parallax, which an MSCKF at rest has and which say nothing about the estimate.
    refused_since_update_ += msckf ? gated + r.msckf.projection_failed
                                   : r.observations.gated + r.observations.behind_camera +
                                         r.observations.pnp_outlier;
  }
  // Judged over a full window only: the first updates after a (re-)initialisation gate more
  // while the filter converges from its prior.
  const bool full_window = DtSeconds(t_ns, first_t_ns_) >= options_.window_s;
  if (why.str().empty() && full_window && tested_ >= options_.min_gated_items &&
      static_cast<double>(gated_) > options_.max_gated_fraction * static_cast<double>(tested_)) {
    why << "diverging: " << gated_ << " of " << tested_ << " "
        << (msckf ? "tracks failed the chi-square gate or triangulated behind a camera or far off"
                  : "observations failed the chi-square gate")
        << " over the last " << options_.window_s << " s";
  }
  // Locked out: no update for lockout_s (counted from the last update, or from the first
  // frame while none has come: the first window waits 1 s) while the estimate refuses what
  // arrives (at least min_gated_items refused since).
  const int64_t since = have_update_ ? last_update_t_ns_ : first_t_ns_;
  if (why.str().empty() && r.status != FrameStatus::kUpdated && r.status != FrameStatus::kHeld &&
      DtSeconds(t_ns, since) >= options_.lockout_s &&
      refused_since_update_ >= options_.min_gated_items) {
    why << "locked out: no update for " << DtSeconds(t_ns, since) << " s, "
        << refused_since_update_ << " " << (msckf ? "tracks" : "observations")
        << " refused (gated or behind the camera) since";
  }
  // Starved (pure EKF-SLAM): no update for starved_s while the tracks end before they span
  // the frames a landmark needs; nothing is refused, nothing is used: the filter dead-reckons.
  if (why.str().empty() && r.status != FrameStatus::kUpdated && r.status != FrameStatus::kHeld &&
      DtSeconds(t_ns, since) >= options_.starved_s &&
      ended_before_init_since_update_ >= options_.min_gated_items) {
    why << kStarvedReason << ": no update for " << DtSeconds(t_ns, since) << " s, "
        << ended_before_init_since_update_
        << " tracks lost before they spanned the frames a landmark needs "
           "(slam.init_observations; the features do not live that long: lower it, or use "
           "the hybrid)";
  }
  if (why.str().empty()) return "";
  declared_ = true;
  return why.str();
}

}  // namespace tdvio
