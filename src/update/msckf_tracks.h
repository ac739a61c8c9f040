// Feature tracks of the MSCKF (Li & Mourikis 2014 sec. 5.2): a feature's observations over
// the clone window, collected frame by frame until the track ends.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/types.h"

namespace tdvio {

/// One observation of a track: the frame's camera stamp (the clone key) and the raw pixel.
struct MsckfObservation {
  int64_t t_cam_ns = 0;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
};

/// A feature track over the clone window (observations in any order; one per frame).
struct MsckfTrack {
  int64_t feature_id = 0;
  std::vector<MsckfObservation> observations;
};

/// Feature tracks over the clone window, kept for the Estimator (docs/math/msckf.md,
/// "Integration"): after augmenting the clone of a frame, AddFrame() extends the tracks with
/// its observations and returns those that end with it — tracks not observed in this frame
/// (lost) and tracks that reached max_track_length (their feature starts a new track at its
/// next observation) — for MsckfUpdater::Update. RemoveFrame() forgets the observations of
/// a marginalised clone.
class MsckfTrackCollector {
 public:
  /// Throws InputError if max_track_length < 2.
  explicit MsckfTrackCollector(int max_track_length);

  std::vector<MsckfTrack> AddFrame(int64_t t_cam_ns,
                                   const std::vector<FeatureObservation>& features);
  void RemoveFrame(int64_t t_cam_ns);
  /// Ends (removes and returns) the live tracks with at least min_observations observations,
  /// as if they had reached max_track_length (the msckf mode's first update, when it spans
  /// fewer clones than the window: msckf.first_update_clones).
  std::vector<MsckfTrack> EndTracksWithAtLeast(int min_observations);
  /// Puts a track ended by EndTracksWithAtLeast back, live again (the SLAM mode, for a
  /// track not yet fit to become a landmark; filter/slam_mode.h). Replaces a live track of
  /// the same feature.
  void Restore(MsckfTrack track);
  /// Live tracks.
  size_t size() const { return tracks_.size(); }
  int max_track_length() const { return max_track_length_; }

 private:
  int max_track_length_;
  std::map<int64_t, MsckfTrack> tracks_;  ///< by feature id
};

}  // namespace tdvio
