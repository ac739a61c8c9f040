// Pixel noise of an 8-bit grey image, estimated robustly for the AprilGrid detector's
// threshold (docs/math/frontend.md, "Noise-adaptive threshold"): the median absolute
// difference of pixels `stride` apart along rows (every stride-th row), divided by
// 0.6745 * sqrt(2) (the median of |a - b| for two independent N(mu, sigma^2) pixels). Edges
// and texture touch a minority of the pairs, so the median is the flat areas' noise; pairs
// `stride` apart are what libapriltag's point-sampling decimation by `stride` sees, and
// are independent of a blur narrower than the stride.
#pragma once

#include <opencv2/core.hpp>

namespace tdvio {

/// sigma of the pixel noise in grey levels (0 for an image without noise or too small to
/// have a pair). Throws InputError for an empty or non-CV_8UC1 image or stride < 1.
double EstimatePixelNoiseSigma(const cv::Mat& gray, int stride);

}  // namespace tdvio
