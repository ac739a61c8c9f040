#include "frontend/image_noise.h"

#include <array>
#include <cstdint>
#include <cstdlib>

#include "tdvio/core/error.h"

namespace tdvio {

double EstimatePixelNoiseSigma(const cv::Mat& gray, int stride) {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw InputError("EstimatePixelNoiseSigma: expected a non-empty CV_8UC1 image");
  if (stride < 1) throw InputError("EstimatePixelNoiseSigma: stride must be >= 1");
  std::array<int64_t, 256> histogram{};
  int64_t n = 0;
  for (int y = 0; y < gray.rows; y += stride) {
    const uint8_t* row = gray.ptr<uint8_t>(y);
    for (int x = 0; x + stride < gray.cols; x += stride) {
      ++histogram[static_cast<size_t>(std::abs(int{row[x + stride]} - int{row[x]}))];
      ++n;
    }
  }
  if (n == 0 || histogram[0] == n) return 0.0;  // no pair, or a flat image
  // Median of the integer differences, interpolated inside its bin (value d covers
  // [d - 0.5, d + 0.5], 0 covers [0, 0.5]): the noise of a few grey levels would otherwise
  // be quantised to whole levels.
  const double half = 0.5 * static_cast<double>(n);
  int64_t below = 0;
  double median = 0.0;
  for (size_t d = 0; d < histogram.size(); ++d) {
    if (static_cast<double>(below + histogram[d]) >= half) {
      const double lo = d == 0 ? 0.0 : static_cast<double>(d) - 0.5;
      const double width = d == 0 ? 0.5 : 1.0;
      median = lo + width * (half - static_cast<double>(below)) /
                        static_cast<double>(histogram[d]);
      break;
    }
    below += histogram[d];
  }
  constexpr double kMedianAbsDiffPerSigma = 0.6744897501960817 * 1.4142135623730951;
  return median / kMedianAbsDiffPerSigma;
}

}  // namespace tdvio
