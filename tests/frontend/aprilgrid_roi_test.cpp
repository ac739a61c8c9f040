// The region-of-interest helpers of the AprilGrid detector: the largest corner motion
// between two detections, and the grown, tile-aligned, clipped box of a detection's tags.
#include "frontend/aprilgrid_roi.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

namespace tdvio {
namespace {

using aprilgrid::AlignedGrownBox;
using aprilgrid::LargestCornerMotionPx;

FeatureObservation Corner(int64_t id, double u, double v) {
  FeatureObservation f;
  f.feature_id = id;
  f.uv_px = Eigen::Vector2d(u, v);
  return f;
}

TagDetection Tag(double x0, double y0, double x1, double y1) {
  TagDetection t;
  t.tag_id = 0;
  t.corners_px = {Eigen::Vector2d(x0, y1), Eigen::Vector2d(x1, y1), Eigen::Vector2d(x1, y0),
                  Eigen::Vector2d(x0, y0)};
  return t;
}

TEST(AprilGridRoi, LargestMotionOverTheCommonCornerIdsOnly) {
  const std::vector<FeatureObservation> before = {Corner(1, 10, 10), Corner(4, 50, 50),
                                                  Corner(9, 0, 0)};
  const std::vector<FeatureObservation> after = {Corner(0, 500, 500), Corner(1, 13, 14),
                                                 Corner(4, 50, 51), Corner(12, 300, 0)};
  EXPECT_DOUBLE_EQ(LargestCornerMotionPx(before, after), 5.0);  // id 1: (3, 4)
  EXPECT_DOUBLE_EQ(LargestCornerMotionPx(after, before), 5.0);
  // No common id, nothing at all: unknown.
  EXPECT_LT(LargestCornerMotionPx(before, {Corner(2, 0, 0)}), 0.0);
  EXPECT_LT(LargestCornerMotionPx({}, after), 0.0);
  // At rest: 0, which is known.
  EXPECT_EQ(LargestCornerMotionPx(before, before), 0.0);
  // A common corner that is not finite: unknown.
  std::vector<FeatureObservation> bad = after;
  bad[1].uv_px.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_LT(LargestCornerMotionPx(before, bad), 0.0);
}

TEST(AprilGridRoi, BoxGrownAlignedToTilesAndClipped) {
  const cv::Size image(752, 480);
  cv::Rect roi;
  // Corners span [100.5, 300.2] x [50.3, 200.9]; grown by 20 px: [80.5, 320.2] x [30.3, 220.9],
  // near edges down and far edges (+1 px, the corner's own pixel) up to multiples of 12.
  ASSERT_TRUE(AlignedGrownBox({Tag(100.5, 50.3, 200, 120), Tag(250, 150, 300.2, 200.9)}, 20.0,
                              12, image, &roi));
  EXPECT_EQ(roi, cv::Rect(72, 24, 324 - 72, 228 - 24));
  EXPECT_EQ(roi.x % 12, 0);
  EXPECT_EQ(roi.y % 12, 0);
  EXPECT_LE(roi.x, 80.5);
  EXPECT_GE(roi.x + roi.width, 321.2);
  // Clipped to the image (the far edge at the image border need not be aligned).
  ASSERT_TRUE(AlignedGrownBox({Tag(5, 5, 740, 470)}, 30.0, 12, image, &roi));
  EXPECT_EQ(roi, cv::Rect(0, 0, 752, 480));
  // Alignment 1: the grown box itself, rounded outwards.
  ASSERT_TRUE(AlignedGrownBox({Tag(100.5, 50.3, 200, 120)}, 0.0, 1, image, &roi));
  EXPECT_EQ(roi, cv::Rect(100, 50, 201 - 100, 121 - 50));
}

TEST(AprilGridRoi, NothingToCropTo) {
  const cv::Size image(752, 480);
  cv::Rect roi(1, 2, 3, 4);
  const cv::Rect untouched = roi;
  EXPECT_FALSE(AlignedGrownBox({}, 10.0, 12, image, &roi));  // no tag
  TagDetection nan_tag = Tag(10, 10, 50, 50);
  nan_tag.corners_px[2].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(AlignedGrownBox({nan_tag}, 10.0, 12, image, &roi));
  EXPECT_FALSE(AlignedGrownBox({Tag(10, 10, 50, 50)}, -1.0, 12, image, &roi));
  EXPECT_FALSE(AlignedGrownBox({Tag(10, 10, 50, 50)}, std::nan(""), 12, image, &roi));
  EXPECT_FALSE(AlignedGrownBox({Tag(10, 10, 50, 50)}, 1e300, 12, image, &roi));
  EXPECT_FALSE(AlignedGrownBox({Tag(10, 10, 50, 50)}, 10.0, 0, image, &roi));
  // Wholly outside the image, or far outside it.
  EXPECT_FALSE(AlignedGrownBox({Tag(900, 10, 950, 50)}, 10.0, 12, image, &roi));
  EXPECT_FALSE(AlignedGrownBox({Tag(-2e6, 10, -1.9e6, 50)}, 10.0, 12, image, &roi));
  EXPECT_EQ(roi, untouched);
}

}  // namespace
}  // namespace tdvio
