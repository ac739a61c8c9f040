#include "tdvio/frontend/aprilgrid_target.h"

#include <cmath>
#include <string>

namespace tdvio {

std::string AprilGridTarget::validate() const {
  if (tag_rows <= 0 || tag_cols <= 0) {
    return "tag rows and columns must be positive (got " + std::to_string(tag_rows) + "x" +
           std::to_string(tag_cols) + ")";
  }
  if (!(std::isfinite(tag_size_m) && tag_size_m > 0)) {
    return "tag size must be finite and positive (got " + std::to_string(tag_size_m) + ")";
  }
  if (!(std::isfinite(tag_spacing_ratio) && tag_spacing_ratio >= 0)) {
    return "tag spacing ratio must be finite and non-negative (got " +
           std::to_string(tag_spacing_ratio) + ")";
  }
  if (tag_family.empty()) return "tag family must not be empty";
  return "";
}

Eigen::Vector3d AprilGridTarget::Corner(int tag_id, int corner) const {
  const double pitch = tag_size_m * (1.0 + tag_spacing_ratio);
  const int row = tag_id / tag_cols, col = tag_id % tag_cols;
  const double x0 = col * pitch, y0 = row * pitch;
  const double dx = (corner == 1 || corner == 2) ? tag_size_m : 0.0;
  const double dy = (corner == 2 || corner == 3) ? tag_size_m : 0.0;
  return Eigen::Vector3d(x0 + dx, y0 + dy, 0.0);
}

std::vector<Landmark> AprilGridTarget::CornerLandmarks() const {
  std::vector<Landmark> out;
  if (!validate().empty()) return out;
  out.reserve(static_cast<size_t>(4 * tag_rows * tag_cols));
  for (int t = 0; t < tag_rows * tag_cols; ++t) {
    for (int c = 0; c < 4; ++c) {
      Landmark lm;
      lm.id = 4 * t + c;
      lm.p_m = Corner(t, c);
      out.push_back(lm);
    }
  }
  return out;
}

}  // namespace tdvio
