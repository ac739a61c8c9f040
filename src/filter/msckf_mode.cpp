#include "filter/msckf_mode.h"

#include <algorithm>
#include <vector>

#include "tdvio/core/error.h"
#include "filter/static_init.h"
#include "state/state_helper.h"

namespace tdvio {

double MsckfPixelSigmaPx(const EstimatorOptions& o) {
  return o.msckf.pixel_sigma_px > 0 ? o.msckf.pixel_sigma_px : o.update.pixel_sigma_px;
}

namespace {
// The updater's options: msckf's, with the MSCKF's pixel sigma.
MsckfOptions UpdaterOptions(const EstimatorOptions& o) {
  MsckfOptions m = o.msckf.updater;
  m.pixel_sigma_px = MsckfPixelSigmaPx(o);
  return m;
}
}  // namespace

MsckfMode::MsckfMode(const EstimatorOptions& options, const CameraIntrinsics& intrinsics)
    : options_(options),
      updater_(UpdaterOptions(options), intrinsics),
      // The update sees max_clones + 1 clones (the new one and the window); with
      // max_track_length = max_clones + 1 a track may span them all.
      tracks_(options.msckf.max_track_length > 0 ? options.msckf.max_track_length
                                                 : options.msckf.max_clones),
      first_update_clones_(options.msckf.first_update_clones > 0
                               ? std::min(options.msckf.first_update_clones,
                                          options.msckf.max_clones)
                               : options.msckf.max_clones) {}

std::unique_ptr<EstimatorMode> MsckfMode::Fresh() const {
  return std::make_unique<MsckfMode>(options_, updater_.camera().intrinsics());
}

int MsckfMode::FirstWindowFrames() const {
  const MsckfModeOptions& k = options_.msckf;
  return k.relinearize_first_window && options_.estimate_td ? 4 * (k.max_clones + 1) : 0;
}

bool MsckfMode::StaticGuess(const CameraFrame& /*frame*/, int64_t t_ns, const ImuBuffer& imu,
                            const CameraImuCalibration& /*calib*/, InitGuess* guess,
                            std::string* why, const Eigen::Matrix3d* /*known_R_G_B*/) {
  return ImuStaticInit(imu, t_ns, options_.init, options_.propagation.gravity_mps2, guess, why);
}

std::vector<FeatureObservation> MsckfMode::FiniteFeatures(const CameraFrame& frame,
                                                          ModeUpdate* out) {
  std::vector<FeatureObservation> features;
  features.reserve(frame.features.size());
  for (const FeatureObservation& f : frame.features) {
    if (f.uv_px.allFinite()) {
      features.push_back(f);
    } else {
      ++out->observations.non_finite;
    }
  }
  return features;
}

ModeUpdate MsckfMode::Update(State* state, const CameraFrame& frame, const FrameContext& ctx) {
  ModeUpdate out;
  const std::vector<FeatureObservation> features = FiniteFeatures(frame, &out);
  // Clone of the IMU pose at t_cam + td_hat (eq. 36-37: td column [R_G_I w_I; v_G_I]).
  StateHelper::AugmentClone(state, frame.t_ns, ctx.w_I_rad_s);
  std::vector<MsckfTrack> ended = EndedTracks(state, frame.t_ns, features);
  UpdateWithTracks(state, ended, &out);
  MarginalizeOldClones(state);
  return out;
}

std::vector<MsckfTrack> MsckfMode::EndedTracks(State* state, int64_t t_cam_ns,
                                               const std::vector<FeatureObservation>& features) {
  const MsckfModeOptions& k = options_.msckf;
  std::vector<MsckfTrack> ended = tracks_.AddFrame(t_cam_ns, features);
  // First window (docs/math/msckf.md, "First window"): keep the tracks that end before the
  // first window is full and use them all in the first update, at first_update_clones_
  // clones (msckf.first_update_clones, at most max_clones).
  if (k.defer_first_update && !first_update_done_) {
    if (static_cast<int>(state->clones().size()) < first_update_clones_) {
      for (MsckfTrack& t : ended) deferred_.push_back(std::move(t));
      ended.clear();
    } else {
      for (MsckfTrack& t : deferred_) ended.push_back(std::move(t));
      deferred_.clear();
      // Tracks over the whole first window end here too, as they would at
      // max_track_length = first_update_clones: they are the first update's best.
      if (first_update_clones_ < tracks_.max_track_length()) {
        for (MsckfTrack& t : tracks_.EndTracksWithAtLeast(first_update_clones_)) {
          ended.push_back(std::move(t));
        }
      }
      first_update_done_ = true;
    }
  }
  return ended;
}

void MsckfMode::UpdateWithTracks(State* state, const std::vector<MsckfTrack>& ended,
                                 ModeUpdate* update) {
  const MsckfModeOptions& k = options_.msckf;
  ModeUpdate& out = *update;
  if (!ended.empty()) {
    // Iterated EKF for the first updates (docs/math/msckf.md, "Iterated update").
    MsckfIterationOptions iter;
    iter.max_iterations = updates_done_ < k.iterated_updates ? k.update_iterations : 1;
    // The first update always iterates; later ones only when their plain correction is
    // large (msckf.iterate_min_correction_sigma), else they keep the plain FEJ update.
    iter.min_correction_sigma = updates_done_ == 0 ? 0.0 : k.iterate_min_correction_sigma;
    iter.linear_tolerance_sigma = k.iterate_linear_tolerance_sigma;
    // Warm-up (below): the first estimates are re-anchored to this update's result, so its
    // iterations annihilate the gauge at the iterate (current Jacobians), not at the stale
    // first estimates. Afterwards the first estimates stay and so does the constraint.
    // The warm-up is the deferred first update (at first_update_clones); without deferral,
    // the updates until the window is first full.
    const bool warm_up = k.defer_first_update
                             ? updates_done_ == 0
                             : static_cast<int>(state->clones().size()) <= k.max_clones;
    iter.constrain_iterations = !warm_up;
    iter.max_step_halvings = k.max_step_halvings;
    MsckfUpdateResult r;
    try {
      r = updater_.Update(state, ended, iter);
    } catch (const UpdateRejected& e) {
      // The state is the prior; the ended tracks are spent (their counts are in the totals).
      out.update_rejected = true;
      out.message = std::string("update rejected: ") + e.what();
    }
    if (r.updated) ++updates_done_;
    out.linearisations += r.linearisations;
    out.msckf.Add(r.counts);
    int64_t given = 0;
    for (const MsckfTrack& t : ended) given += static_cast<int64_t>(t.observations.size());
    const MsckfCounters& c = r.counts;
    out.observations.used += c.observations_used;
    out.observations.unused_track += given - c.observations_used - c.observations_without_clone -
                                    c.observations_undistort_failed - c.observations_duplicate;
    out.observations.non_finite += c.observations_undistort_failed;
    if (r.updated) out.status = FrameStatus::kUpdated;
    // FEJ warm-up. Until the first update has been applied (without defer_first_update:
    // until the window has been full once) the state is still near its priors (td,
    // velocity, extrinsics) and the first update moves the clones by decimetres and degrees.
    // First estimates frozen there are poor linearisation points: H_f at the old clone poses
    // no longer removes the depth error of the low-parallax triangulated features, the error
    // leaks into the projected residual and tilts the attitude beyond its sigma; the filter
    // then gates every track and dead-reckons (qs-vio Monte Carlo before this: 3 of 20 trials
    // tens of metres off). So the warm-up's clone first estimates follow the update;
    // afterwards they stay frozen.
    // After an iterated update (a large correction) the IMU's first estimate too: the next
    // propagation's Phi is evaluated at it (PropagatorOptions::use_fej), and it was saved
    // before the update, off by the whole correction (0.5 m/s prior velocity error: IMU
    // NEES 67 -> 18, docs/math/msckf.md, "Iterated update").
    const bool first_estimates = updater_.options().jacobians != MsckfJacobians::kCurrent;
    // With oc the clones' first estimates are re-anchored there too, so that the IMU and the
    // clones share one gauge (only the gauge enters the OC Jacobians, not the linearisation
    // point; qs-vio td 15 ms, 100 trials: IMU NEES 39.5 -> 17.0).
    if (r.updated && first_estimates) {
      const bool iterated = r.iterations > 1;
      const bool clones =
          warm_up || (iterated && updater_.options().jacobians == MsckfJacobians::kOc);
      // The covariance follows the gauge to the new first estimates (msckf.reanchor_keep_gauge;
      // docs/math/msckf.md, "Re-anchoring the first estimates"), except after the warm-up,
      // whose unconstrained iterations already annihilate the gauge at the result.
      const bool keep_gauge =
          k.reanchor_keep_gauge == 2 || (k.reanchor_keep_gauge == 1 && !warm_up);
      if (iterated || clones) {
        StateHelper::ReanchorFirstEstimates(state, iterated, clones, keep_gauge);
      }
    }
  }
}

void MsckfMode::MarginalizeOldClones(State* state) {
  const MsckfModeOptions& k = options_.msckf;
  // Marginalise the oldest clones beyond the window and forget their observations (a
  // track as long as max_track_length <= max_clones + 1 ended above, so nothing observed
  // is lost).
  while (static_cast<int>(state->clones().size()) > k.max_clones) {
    const int64_t oldest = state->clones().begin()->first;
    StateHelper::Marginalize(state, state->clone(oldest));
    tracks_.RemoveFrame(oldest);
  }
}

}  // namespace tdvio
