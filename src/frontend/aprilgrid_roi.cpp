#include "frontend/aprilgrid_roi.h"

#include <algorithm>
#include <cmath>

namespace tdvio {
namespace aprilgrid {

double LargestCornerMotionPx(const std::vector<FeatureObservation>& before,
                             const std::vector<FeatureObservation>& after) {
  double largest = -1.0;
  auto a = before.begin();
  auto b = after.begin();
  while (a != before.end() && b != after.end()) {
    if (a->feature_id < b->feature_id) {
      ++a;
    } else if (b->feature_id < a->feature_id) {
      ++b;
    } else {
      const double d = (b->uv_px - a->uv_px).norm();
      if (!std::isfinite(d)) return -1.0;
      largest = std::max(largest, d);
      ++a;
      ++b;
    }
  }
  return largest;
}

bool AlignedGrownBox(const std::vector<TagDetection>& tags, double grow_px, int align,
                     const cv::Size& size, cv::Rect* roi) {
  if (tags.empty() || !(grow_px >= 0.0) || !std::isfinite(grow_px) || align < 1) return false;
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const TagDetection& t : tags) {
    for (const Eigen::Vector2d& c : t.corners_px) {
      if (!c.allFinite()) return false;
      x0 = std::min(x0, c.x());
      y0 = std::min(y0, c.y());
      x1 = std::max(x1, c.x());
      y1 = std::max(y1, c.y());
    }
  }
  // Far outside any image (also keeps the integer conversions below in range).
  const double lim = 1e6;
  if (!(x0 - grow_px > -lim && y0 - grow_px > -lim && x1 + grow_px < lim && y1 + grow_px < lim))
    return false;
  auto down = [align](double v) { return static_cast<int>(std::floor(v / align)) * align; };
  auto up = [align](double v) { return static_cast<int>(std::ceil(v / align)) * align; };
  const int ix0 = std::max(0, down(x0 - grow_px));
  const int iy0 = std::max(0, down(y0 - grow_px));
  // + 1: the far corner's own pixel is inside the crop.
  const int ix1 = std::min(size.width, up(x1 + grow_px + 1.0));
  const int iy1 = std::min(size.height, up(y1 + grow_px + 1.0));
  if (ix1 - ix0 < 8 || iy1 - iy0 < 8) return false;
  *roi = cv::Rect(ix0, iy0, ix1 - ix0, iy1 - iy0);
  return true;
}

}  // namespace aprilgrid
}  // namespace tdvio
