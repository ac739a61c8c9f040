#include "filter/slam_mode.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "tdvio/core/error.h"
#include "state/state_helper.h"

namespace tdvio {

namespace {

// The options as given, checked: the MSCKF part keeps its window and its first window (the
// deferred, iterated first update brings td, velocity and extrinsics into the linear regime
// before any landmark is initialised, in both variants; docs/math/slam.md, "First window").
const EstimatorOptions& Checked(const EstimatorOptions& o) {
  const std::string why = o.slam.validate();
  if (!why.empty()) throw InputError("SlamMode: invalid options: " + why);
  return o;
}

}  // namespace

SlamMode::SlamMode(const EstimatorOptions& options, const CameraIntrinsics& intrinsics)
    : MsckfMode(Checked(options), intrinsics),
      given_(options),
      slam_(options.slam),
      slam_updater_(updater_.options(), intrinsics),  // the MSCKF part's: shared
      init_length_(options.slam.hybrid || options.slam.init_observations == 0
                       ? tracks_.max_track_length()
                       : std::min(options.slam.init_observations, tracks_.max_track_length())) {}

std::unique_ptr<EstimatorMode> SlamMode::Fresh() const {
  return std::make_unique<SlamMode>(given_, slam_updater_.camera().intrinsics());
}

bool SlamMode::persistent(int64_t feature_id) const {
  auto it = seen_.find(feature_id);
  return it != seen_.end() && it->second.frames >= slam_.persistent_min_observations;
}

void SlamMode::MarginalizeLostTemporary(State* state, int64_t t_cam_ns) {
  std::vector<int64_t> lost;
  for (const auto& [id, lm] : state->landmarks()) {
    auto it = seen_.find(id);
    const bool seen_now = it != seen_.end() && it->second.last_t_ns == t_cam_ns;
    if (!seen_now && !persistent(id)) lost.push_back(id);
  }
  for (int64_t id : lost) {
    StateHelper::Marginalize(state, state->landmark(id));
    seen_.erase(id);
  }
}

bool SlamMode::EvictOldestUnseen(State* state, int64_t t_cam_ns) {
  int64_t oldest_id = 0, oldest_t = t_cam_ns;
  bool found = false;
  for (const auto& [id, lm] : state->landmarks()) {
    const Seen& s = seen_.at(id);
    if (s.last_t_ns < oldest_t) {
      oldest_t = s.last_t_ns;
      oldest_id = id;
      found = true;
    }
  }
  if (!found) return false;
  StateHelper::Marginalize(state, state->landmark(oldest_id));
  seen_.erase(oldest_id);
  return true;
}

ModeUpdate SlamMode::Update(State* state, const CameraFrame& frame, const FrameContext& ctx) {
  ModeUpdate out;
  const int64_t t = frame.t_ns;
  const std::vector<FeatureObservation> features = FiniteFeatures(frame, &out);
  std::vector<SlamObservation> in_state;
  std::vector<FeatureObservation> others;
  for (const FeatureObservation& f : features) {
    if (state->landmark(f.feature_id) != nullptr) {
      in_state.push_back({f.feature_id, f.uv_px});
    } else {
      others.push_back(f);
    }
  }
  // 1. Landmarks in the state, at the IMU state (t_cam + td_hat; eq. 26 with its td column).
  bool slam_updated = false;
  if (!in_state.empty()) {
    try {
      const SlamUpdateResult r = slam_updater_.Update(state, in_state, ctx.w_I_rad_s);
      out.observations.Add(r.observations);
      slam_updated = r.updated;
    } catch (const UpdateRejected& e) {
      out.update_rejected = true;
      out.message = std::string("SLAM update rejected: ") + e.what();
    }
    for (const SlamObservation& o : in_state) {
      Seen& s = seen_[o.feature_id];
      ++s.frames;
      s.last_t_ns = t;
    }
    if (slam_updated) {
      ++updates_done_;
      out.status = FrameStatus::kUpdated;
    }
  }
  // 2. The clone, with the IMU's first estimate (the one its gauge rows, and the OC Phi
  // of the next propagation, are at; the update above moved the value, not the gauge).
  PoseVariable* clone = StateHelper::AugmentClone(state, t, ctx.w_I_rad_s);
  if (slam_updated) clone->set_first_estimate(state->imu().fej().q_G_I, state->imu().fej().p_G_I);
  // 3. Tracks of the other features. The first MSCKF update (the first window) has not been
  // done while updates_done_ is 0: until then every ended track is its (bootstrap). So it is
  // while td's sigma is above slam.init_max_td_sigma_s (when set): no landmark yet.
  const bool td_unsettled =
      slam_.init_max_td_sigma_s > 0 && state->td_sigma_s() > slam_.init_max_td_sigma_s;
  const bool bootstrap = updates_done_ == 0 || td_unsettled;
  std::vector<MsckfTrack> ended = EndedTracks(state, t, others);
  if (!slam_.hybrid && !bootstrap) {
    // Pure EKF-SLAM: a live track becomes a landmark once it spans init_observations frames.
    for (MsckfTrack& tr : tracks_.EndTracksWithAtLeast(init_length_)) ended.push_back(std::move(tr));
  }
  // 4. Temporary landmarks out of view.
  MarginalizeLostTemporary(state, t);
  // 5. Candidates: tracks that outlived the window (pure: spanned init_observations) and are
  // still tracked, up to the cap (counting the persistent landmarks out of view that may make
  // room). The rest: hybrid (and the first window of both) MSCKF constraints, pure dropped.
  int out_of_view = 0;
  for (const auto& [id, lm] : state->landmarks()) out_of_view += seen_.at(id).last_t_ns != t;
  int room = slam_.max_landmarks - static_cast<int>(state->landmarks().size()) + out_of_view;
  std::vector<MsckfTrack> candidates, constraints;
  auto not_a_landmark = [&](MsckfTrack&& tr) {
    if (slam_.hybrid || bootstrap) {
      constraints.push_back(std::move(tr));
    } else if (static_cast<int>(tr.observations.size()) < tracks_.max_track_length() &&
               !tr.observations.empty() && tr.observations.back().t_cam_ns == t) {
      tracks_.Restore(std::move(tr));  // pure: tracked on, it may qualify later
    } else {
      const int n = static_cast<int>(tr.observations.size());
      out.observations.unused_track += n;
      // Pure: lost before it spanned init_length_ frames (a feature that does not live long
      // enough for this setting; the health monitor's "starved").
      if (n < init_length_ && n >= updater_.options().min_track_length) {
        ++out.msckf.ended_before_init;
      }
    }
  };
  for (MsckfTrack& tr : ended) {
    const bool tracked = !tr.observations.empty() && tr.observations.back().t_cam_ns == t;
    if (!bootstrap && tracked && static_cast<int>(tr.observations.size()) >= init_length_ &&
        room > 0) {
      --room;
      candidates.push_back(std::move(tr));
    } else {
      not_a_landmark(std::move(tr));
    }
  }
  // 6. The new landmarks (the persistent ones unseen the longest make room at the cap); the
  // poorly conditioned (low-parallax) tracks are not landmarks.
  if (!candidates.empty()) {
    while (static_cast<int>(state->landmarks().size() + candidates.size()) > slam_.max_landmarks &&
           EvictOldestUnseen(state, t)) {
    }
    while (static_cast<int>(state->landmarks().size() + candidates.size()) > slam_.max_landmarks) {
      not_a_landmark(std::move(candidates.back()));
      candidates.pop_back();
    }
    MsckfCounters counts;
    std::vector<LandmarkInitStatus> st;
    try {
      st = slam_updater_.Initialize(state, candidates, &counts, slam_.max_init_relative_sigma);
      if (counts.updates > 0) {
        ++updates_done_;
        out.status = FrameStatus::kUpdated;
      }
    } catch (const UpdateRejected& e) {
      // The landmarks are in (initialised); the null-space rows were not applied.
      out.update_rejected = true;
      out.message += std::string(out.message.empty() ? "" : "; ") +
                     "landmark initialisation update rejected: " + e.what();
    }
    for (size_t i = 0; i < candidates.size(); ++i) {
      MsckfTrack& c = candidates[i];
      if (state->landmark(c.feature_id) != nullptr) {
        Seen& s = seen_[c.feature_id];
        s.frames = static_cast<int>(c.observations.size());
        s.last_t_ns = t;
      } else if (i < st.size() && (st[i] == LandmarkInitStatus::kPoorlyConditioned ||
                                   st[i] == LandmarkInitStatus::kLinearizationFailed)) {
        not_a_landmark(std::move(c));
      }
    }
    out.observations.used += counts.observations_used;
    out.msckf.Add(counts);
  }
  // 7. Hybrid (and the first window of both): the MSCKF update with the other ended tracks.
  if (!constraints.empty()) UpdateWithTracks(state, constraints, &out);
  // 8. The window.
  MarginalizeOldClones(state);
  return out;
}

}  // namespace tdvio
