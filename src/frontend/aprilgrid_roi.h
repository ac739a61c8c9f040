// Region of interest of the AprilGrid detector's first pass, predicted from the previous
// frames of the same camera stream (AprilGridDetector::Track; the policy is stated in
// frontend/aprilgrid_detector.h, the reasoning in docs/math/frontend.md, "Region of
// interest from the previous board").
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "tdvio/core/types.h"
#include "frontend/apriltag_detector.h"

namespace tdvio {
namespace aprilgrid {

/// Largest image motion [px] of a corner id found in both `before` and `after` (each sorted
/// by feature_id, as AprilGridDetection::corners is); -1 when no id is common or a common
/// corner is not finite.
double LargestCornerMotionPx(const std::vector<FeatureObservation>& before,
                             const std::vector<FeatureObservation>& after);

/// The crop: the bounding box of all four corners of every tag of `tags`, grown on every
/// side by grow_px, its near edges moved down and its far edges up to multiples of `align`
/// px (libapriltag point-samples every decimate-th pixel and thresholds in 4x4 tiles of
/// the decimated image: with align = 4 * decimate a tag inside the crop meets the same
/// pixels and tiles as in the whole image), clipped to an image of `size`. False when
/// there is nothing to crop to: no tag, a corner not finite, grow_px negative or not
/// finite, a box far outside the image, or a crop under 8 x 8 px.
bool AlignedGrownBox(const std::vector<TagDetection>& tags, double grow_px, int align,
                     const cv::Size& size, cv::Rect* roi);

}  // namespace aprilgrid
}  // namespace tdvio
