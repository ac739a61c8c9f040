#include "filter/estimator_mode.h"

#include "tdvio/core/error.h"
#include "filter/map_mode.h"
#include "filter/msckf_mode.h"
#include "filter/slam_mode.h"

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
    case FilterMode::kSlam: return std::make_unique<SlamMode>(options, intrinsics);
  }
  throw InputError("Estimator: unknown mode " +
                   std::to_string(static_cast<int>(options.mode)));
}

}  // namespace tdvio
