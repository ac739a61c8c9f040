#include "tdvio/update/update_counters.h"

#include <sstream>

namespace tdvio {

const char* TriangulationStatusName(TriangulationStatus status) {
  switch (status) {
    case TriangulationStatus::kOk: return "ok";
    case TriangulationStatus::kTooFewObservations: return "too_few_observations";
    case TriangulationStatus::kInvalidInput: return "invalid_input";
    case TriangulationStatus::kTooLittleParallax: return "too_little_parallax";
    case TriangulationStatus::kBehindCamera: return "behind_camera";
    case TriangulationStatus::kNotConverged: return "not_converged";
    case TriangulationStatus::kLargeReprojectionError: return "large_reprojection_error";
  }
  return "unknown";
}

void ObservationCounts::Add(const ObservationCounts& o) {
  used += o.used;
  unknown_landmark += o.unknown_landmark;
  non_finite += o.non_finite;
  behind_camera += o.behind_camera;
  pnp_outlier += o.pnp_outlier;
  gated += o.gated;
  unused_track += o.unused_track;
  nis_used += o.nis_used;
  nis_dof += o.nis_dof;
}

void MsckfCounters::Add(const MsckfCounters& o) {
  tracks += o.tracks;
  tracks_used += o.tracks_used;
  too_short += o.too_short;
  triangulation_failed += o.triangulation_failed;
  for (int i = 0; i < kNumTriangulationStatus; ++i) triangulation[i] += o.triangulation[i];
  projection_failed += o.projection_failed;
  poorly_conditioned += o.poorly_conditioned;
  gated += o.gated;
  ended_before_init += o.ended_before_init;
  nis_used += o.nis_used;
  nis_dof += o.nis_dof;
  observations_used += o.observations_used;
  observations_without_clone += o.observations_without_clone;
  observations_undistort_failed += o.observations_undistort_failed;
  observations_duplicate += o.observations_duplicate;
  updates += o.updates;
  rows_before_compression += o.rows_before_compression;
  rows_after_compression += o.rows_after_compression;
}

std::string MsckfCounters::Summary() const {
  std::ostringstream os;
  os << "tracks=" << tracks << " used=" << tracks_used << " too_short=" << too_short
     << " triangulation{";
  bool first = true;
  for (int i = 1; i < kNumTriangulationStatus; ++i) {
    if (triangulation[i] == 0) continue;
    os << (first ? "" : " ") << TriangulationStatusName(static_cast<TriangulationStatus>(i))
       << "=" << triangulation[i];
    first = false;
  }
  os << "} projection_failed=" << projection_failed
     << " poorly_conditioned=" << poorly_conditioned << " gated=" << gated
     << " obs_used=" << observations_used << " obs_without_clone=" << observations_without_clone
     << " obs_undistort_failed=" << observations_undistort_failed
     << " obs_duplicate=" << observations_duplicate << " updates=" << updates
     << " rows=" << rows_before_compression << "->" << rows_after_compression;
  if (ended_before_init > 0) os << " ended_before_init=" << ended_before_init;
  return os.str();
}

}  // namespace tdvio
