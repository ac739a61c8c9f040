#include "pipeline/board_detections.h"

#include <string>

#include "tdvio/core/error.h"
#include "pipeline/image_frontend.h"

namespace tdvio {

BoardDetectionCounts DetectBoardCorners(Dataset* dataset, const CameraIntrinsics& intrinsics,
                                        const AprilGridTarget& target) {
  if (!dataset->has_images) {
    throw InputError("board detection: the dataset " + dataset->root +
                     " has no images (mav0/cam0/data/*.png)");
  }
  BoardDetectionCounts counts;
  ImageFrontend frontend(intrinsics, target);
  for (CameraFrame& f : dataset->frames) {
    std::string why;
    if (frontend.Process(&f, &why)) {
      ++counts.frames_detected;
    } else {
      f.features.clear();
      ++counts.frames_failed;
    }
  }
  dataset->landmarks = target.CornerLandmarks();
  dataset->has_features = true;
  return counts;
}

}  // namespace tdvio
