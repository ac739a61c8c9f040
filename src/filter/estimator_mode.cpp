#include "filter/estimator_mode.h"

#include "tdvio/core/error.h"
#include "filter/map_mode.h"
#include "filter/msckf_mode.h"

namespace tdvio {

void EstimatorMode::SetMapLandmarks(const std::vector<Landmark>& /*landmarks*/,
                                    LandmarkFrame /*frame*/) {
  throw InputError("Estimator::SetMapLandmarks: only in map mode");
}

std::unique_ptr<EstimatorMode> MakeEstimatorMode(const EstimatorOptions& options,
                                                 const CameraIntrinsics& intrinsics) {
  switch (options.mode) {
    case FilterMode::kMap: return std::make_unique<MapMode>(options, intrinsics);
    case FilterMode::kMsckf: return std::make_unique<MsckfMode>(options, intrinsics);
    case FilterMode::kSlam: break;
  }
  throw InputError("Estimator: mode '" + FilterModeName(options.mode) +
                   "' is not implemented (map or msckf)");
}

}  // namespace tdvio
