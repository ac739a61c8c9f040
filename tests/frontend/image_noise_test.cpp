// EstimatePixelNoiseSigma: Gaussian noise of known sigma added to a board-like image (large
// flat squares, so that edges touch a minority of the pairs) is recovered to 15 % plus the
// 8-bit quantisation (0.15 grey level; the pairs across edges bias the median up a little);
// no noise gives less than the quantisation; bad input is an InputError.
#include "frontend/image_noise.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

// 752x480 checkerboard of 40 px squares (grey 40 and 200) plus N(0, sigma^2) per pixel.
cv::Mat NoisyCheckerboard(double sigma, uint64_t seed) {
  sim::SimRng rng = testing::TestRng(seed);
  cv::Mat image(480, 752, CV_8UC1);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const double base = ((x / 40 + y / 40) % 2 == 0) ? 40.0 : 200.0;
      const double noise = rng.Normal() * sigma;
      image.at<uint8_t>(y, x) =
          static_cast<uint8_t>(std::clamp(std::lround(base + noise), 0L, 255L));
    }
  }
  return image;
}

TEST(EstimatePixelNoiseSigma, RecoversTheNoiseOfAFlatPiecewiseImage) {
  for (const double sigma : {1.0, 2.0, 3.0, 6.0, 10.0}) {
    const cv::Mat image = NoisyCheckerboard(sigma, 7);
    for (const int stride : {1, 2, 3}) {
      const double est = EstimatePixelNoiseSigma(image, stride);
      EXPECT_NEAR(est, sigma, 0.15 * sigma + 0.15) << "sigma " << sigma << ", stride " << stride;
    }
  }
}

TEST(EstimatePixelNoiseSigma, NearZeroWithoutNoise) {
  EXPECT_LT(EstimatePixelNoiseSigma(NoisyCheckerboard(0.0, 1), 3), 0.3);
  EXPECT_EQ(EstimatePixelNoiseSigma(cv::Mat(20, 20, CV_8UC1, cv::Scalar(9)), 3), 0.0);
  EXPECT_EQ(EstimatePixelNoiseSigma(cv::Mat(1, 2, CV_8UC1, cv::Scalar(9)), 3), 0.0);  // no pair
}

TEST(EstimatePixelNoiseSigma, RejectsBadInput) {
  EXPECT_THROW(EstimatePixelNoiseSigma(cv::Mat(), 3), InputError);
  EXPECT_THROW(EstimatePixelNoiseSigma(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)), 3), InputError);
  EXPECT_THROW(EstimatePixelNoiseSigma(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), 0), InputError);
}

}  // namespace
}  // namespace tdvio
