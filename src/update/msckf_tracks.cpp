#include "update/msckf_tracks.h"

#include <algorithm>
#include <set>
#include <utility>
#include <string>

#include "tdvio/core/error.h"

namespace tdvio {

MsckfTrackCollector::MsckfTrackCollector(int max_track_length)
    : max_track_length_(max_track_length) {
  if (max_track_length < 2) {
    throw InputError("MsckfTrackCollector: max_track_length must be >= 2 (got " +
                     std::to_string(max_track_length) + ")");
  }
}

std::vector<MsckfTrack> MsckfTrackCollector::AddFrame(
    int64_t t_cam_ns, const std::vector<FeatureObservation>& features) {
  std::set<int64_t> seen;
  for (const FeatureObservation& o : features) {
    MsckfTrack& tr = tracks_[o.feature_id];
    tr.feature_id = o.feature_id;
    tr.observations.push_back({t_cam_ns, o.uv_px});
    seen.insert(o.feature_id);
  }
  std::vector<MsckfTrack> ended;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (seen.count(it->first) == 0 ||
        static_cast<int>(it->second.observations.size()) >= max_track_length_) {
      ended.push_back(std::move(it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  return ended;
}

std::vector<MsckfTrack> MsckfTrackCollector::EndTracksWithAtLeast(int min_observations) {
  std::vector<MsckfTrack> ended;
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    if (static_cast<int>(it->second.observations.size()) >= min_observations) {
      ended.push_back(std::move(it->second));
      it = tracks_.erase(it);
    } else {
      ++it;
    }
  }
  return ended;
}

void MsckfTrackCollector::Restore(MsckfTrack track) {
  const int64_t id = track.feature_id;
  tracks_[id] = std::move(track);
}

void MsckfTrackCollector::RemoveFrame(int64_t t_cam_ns) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    auto& obs = it->second.observations;
    obs.erase(std::remove_if(obs.begin(), obs.end(),
                             [&](const MsckfObservation& o) { return o.t_cam_ns == t_cam_ns; }),
              obs.end());
    it = obs.empty() ? tracks_.erase(it) : std::next(it);
  }
}

}  // namespace tdvio
