#include "sim/render_textures.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <opencv2/imgproc.hpp>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "sim/random.h"

namespace tdvio {
namespace sim {

namespace {

constexpr uint64_t kTextureStream = 102;
constexpr double kMaxTexels = 268435456.0;  // 2^28

cv::Size TextureSize(const Eigen::Vector2d& size_m, double px_per_m, const char* who) {
  const double w = std::ceil(size_m.x() * px_per_m - 1e-9);
  const double h = std::ceil(size_m.y() * px_per_m - 1e-9);
  if (!(w >= 1 && h >= 1) || w * h > kMaxTexels) {
    std::ostringstream msg;
    msg << who << ": a texture of " << w << " x " << h << " texels (size " << size_m.x() << " x "
        << size_m.y() << " m at " << px_per_m << " px/m) is empty or above 2^28 texels";
    throw InputError(msg.str());
  }
  return cv::Size(static_cast<int>(w), static_cast<int>(h));
}

// Adds `delta` times the exact area coverage of the rectangle [x0, x1] x [y0, y1] (plane
// coordinates, y up) to every texel of `img` (CV_32F; texel (a, b) covers x in
// [a, a+1] / ppm, y in [sy - (b+1) / ppm, sy - b / ppm]).
void AddRect(double x0, double y0, double x1, double y1, double delta, double ppm, double sy,
             cv::Mat* img) {
  const double X0 = x0 * ppm, X1 = x1 * ppm;
  const double Y0 = (sy - y1) * ppm, Y1 = (sy - y0) * ppm;
  const int a0 = std::max(0, static_cast<int>(std::floor(X0)));
  const int a1 = std::min(img->cols - 1, static_cast<int>(std::ceil(X1)) - 1);
  const int b0 = std::max(0, static_cast<int>(std::floor(Y0)));
  const int b1 = std::min(img->rows - 1, static_cast<int>(std::ceil(Y1)) - 1);
  for (int b = b0; b <= b1; ++b) {
    const double cy = std::min(b + 1.0, Y1) - std::max(static_cast<double>(b), Y0);
    if (cy <= 0) continue;
    float* row = img->ptr<float>(b);
    for (int a = a0; a <= a1; ++a) {
      const double cx = std::min(a + 1.0, X1) - std::max(static_cast<double>(a), X0);
      if (cx > 0) row[a] += static_cast<float>(delta * cx * cy);
    }
  }
}

}  // namespace

std::string ProceduralTextureOptions::validate() const {
  std::ostringstream why;
  if (!(std::isfinite(px_per_m) && px_per_m > 0)) {
    why << "px_per_m must be positive (got " << px_per_m << ")";
  } else if (scales_m.empty()) {
    why << "scales_m must not be empty";
  } else if (!std::all_of(scales_m.begin(), scales_m.end(),
                          [&](double s) { return std::isfinite(s) && s * px_per_m >= 2.0; })) {
    why << "every scale in scales_m must span at least 2 texels (px_per_m " << px_per_m << ")";
  } else if (!(std::isfinite(coverage) && coverage >= 0 && coverage <= 20)) {
    why << "coverage must be in [0, 20] (got " << coverage << ")";
  } else if (!(min_gray >= 0 && max_gray <= 255 && min_gray <= max_gray)) {
    why << "need 0 <= min_gray <= max_gray <= 255";
  } else if (!(std::isfinite(noise_gray) && noise_gray >= 0 && std::isfinite(noise_blur_texels) &&
               noise_blur_texels >= 0)) {
    why << "noise_gray and noise_blur_texels must be finite and >= 0";
  }
  return why.str();
}

TexturedPlane MakeProceduralPlane(const Eigen::Isometry3d& T_G_P, const Eigen::Vector2d& size_m,
                                  const ProceduralTextureOptions& options, uint64_t seed) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("ProceduralTextureOptions: " + why);
  const double ppm = options.px_per_m;
  const cv::Size size = TextureSize(size_m, ppm, "MakeProceduralPlane");
  SimRng rng(seed, static_cast<RngStream>(kTextureStream));
  cv::Mat tex(size, CV_8UC1,
              cv::Scalar(std::round(0.5 * (options.min_gray + options.max_gray))));
  const double area_m2 = (size.width / ppm) * (size.height / ppm);
  std::vector<double> scales = options.scales_m;
  std::sort(scales.rbegin(), scales.rend());
  constexpr int kShift = 4;
  for (const double s : scales) {
    const double count_d = options.coverage * area_m2 / (s * s);
    const int64_t count = static_cast<int64_t>(std::llround(count_d));
    for (int64_t n = 0; n < count; ++n) {
      // A random convex-ish polygon (3..6 vertices at sorted angles) of radius ~ s / 2.
      const double cu = rng.Uniform(-0.1, 1.1) * size.width;
      const double cv_ = rng.Uniform(-0.1, 1.1) * size.height;
      const int k = 3 + static_cast<int>(rng.Index(4));
      std::vector<double> angles(k);
      for (double& a : angles) a = rng.Uniform(0.0, 2.0 * kPi);
      std::sort(angles.begin(), angles.end());
      std::vector<cv::Point> pts;
      for (const double a : angles) {
        const double r = s * ppm * rng.Uniform(0.3, 0.6);
        pts.emplace_back(static_cast<int>(std::lround((cu + r * std::cos(a)) * (1 << kShift))),
                         static_cast<int>(std::lround((cv_ + r * std::sin(a)) * (1 << kShift))));
      }
      const double gray = rng.Uniform(options.min_gray, options.max_gray);
      cv::fillPoly(tex, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(std::round(gray)),
                   cv::LINE_AA, kShift);
    }
  }
  if (options.noise_gray > 0) {
    cv::Mat noise(size, CV_32F);
    for (int b = 0; b < size.height; ++b) {
      float* row = noise.ptr<float>(b);
      for (int a = 0; a < size.width; ++a) row[a] = static_cast<float>(rng.Normal());
    }
    double gain = options.noise_gray;
    if (options.noise_blur_texels > 0) {
      cv::GaussianBlur(noise, noise, cv::Size(0, 0), options.noise_blur_texels);
      // Keep the noise's standard deviation at noise_gray after blurring (2-D Gaussian
      // blur of white noise divides its sigma by 2 sqrt(pi) sigma_blur).
      gain *= 2.0 * std::sqrt(kPi) * options.noise_blur_texels;
    }
    cv::Mat tex_f;
    tex.convertTo(tex_f, CV_32F);
    tex_f += gain * noise;
    tex_f.convertTo(tex, CV_8UC1);  // rounds and saturates
  }
  TexturedPlane plane;
  plane.T_G_P = T_G_P;
  plane.px_per_m = ppm;
  plane.size_m = Eigen::Vector2d(size.width / ppm, size.height / ppm);
  plane.texture = tex;
  return plane;
}

std::string AprilGridTextureOptions::validate() const {
  std::ostringstream why;
  if (texels_per_bit < 1 || texels_per_bit > 200) {
    why << "texels_per_bit must be in 1..200 (got " << texels_per_bit << ")";
  } else if (black_border_bits < 1 || black_border_bits > 3) {
    why << "black_border_bits must be 1..3 (got " << black_border_bits << ")";
  } else if (!(std::isfinite(margin_ratio) && margin_ratio >= 0)) {
    why << "margin_ratio must be >= 0 (got " << margin_ratio << ")";
  } else if (!(black_gray >= 0 && white_gray <= 255 && black_gray < white_gray)) {
    why << "need 0 <= black_gray < white_gray <= 255";
  }
  return why.str();
}

TexturedPlane MakeAprilGridPlane(const AprilGridTarget& grid, const Eigen::Isometry3d& T_G_B,
                                 const AprilGridTextureOptions& options) {
  const std::string grid_why = grid.validate();
  if (!grid_why.empty()) throw InputError("MakeAprilGridPlane: aprilgrid: " + grid_why);
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("AprilGridTextureOptions: " + why);
  apriltag_family_t* fam = tag36h11_create();
  const int n_tags = grid.tag_rows * grid.tag_cols;
  if (n_tags > static_cast<int>(fam->ncodes)) {
    const uint32_t ncodes = fam->ncodes;
    tag36h11_destroy(fam);
    throw InputError("MakeAprilGridPlane: " + std::to_string(n_tags) + " tags, but tag36h11 has " +
                     std::to_string(ncodes));
  }
  const int border = options.black_border_bits;
  const int W = 6 + 2 * border;  // cells across the tag, black border included
  const double s = grid.tag_size_m, bit = s / W;
  const double pitch = s * (1.0 + grid.tag_spacing_ratio), sq = grid.tag_spacing_ratio * s;
  const double ppm = options.texels_per_bit / bit;
  // Board extent in B: squares reach sq beyond the outer tags, then the white margin.
  const double pad = (options.corner_squares ? sq : 0.0) + options.margin_ratio * s;
  const double x_lo = -pad, y_lo = -pad;
  const Eigen::Vector2d size_req((grid.tag_cols - 1) * pitch + s + 2 * pad,
                                 (grid.tag_rows - 1) * pitch + s + 2 * pad);
  cv::Size size;
  try {
    size = TextureSize(size_req, ppm, "MakeAprilGridPlane");
  } catch (...) {
    tag36h11_destroy(fam);
    throw;
  }
  const double sx = size.width / ppm, sy = size.height / ppm;
  const double black = options.black_gray, white = options.white_gray;
  cv::Mat tex_f(size, CV_32F, cv::Scalar(white));
  // Plane coordinates x_P = x_B - x_lo, y_P = y_B - y_lo.
  auto rect_B = [&](double x0, double y0, double x1, double y1, double delta) {
    AddRect(x0 - x_lo, y0 - y_lo, x1 - x_lo, y1 - y_lo, delta, ppm, sy, &tex_f);
  };
  for (int t = 0; t < n_tags; ++t) {
    const Eigen::Vector3d c0 = grid.Corner(t, 0);  // lower-left (bottom-left as printed)
    rect_B(c0.x(), c0.y(), c0.x() + s, c0.y() + s, black - white);
    const uint64_t code = fam->codes[t];
    for (uint32_t i = 0; i < fam->nbits; ++i) {
      if ((code & (uint64_t{1} << (fam->nbits - i - 1))) == 0) continue;
      // Cell (cx, cy) of the W x W grid, cy counted down from the printed top row (as in
      // libapriltag's bit_x/bit_y with a 1-bit border, shifted by the extra border bits).
      const int cx = static_cast<int>(fam->bit_x[i]) + border - 1;
      const int cy = static_cast<int>(fam->bit_y[i]) + border - 1;
      const double x0 = c0.x() + cx * bit;
      const double y1 = c0.y() + s - cy * bit;
      rect_B(x0, y1 - bit, x0 + bit, y1, white - black);
    }
  }
  tag36h11_destroy(fam);
  if (options.corner_squares && sq > 0) {
    for (int j = 0; j <= grid.tag_rows; ++j) {
      for (int i = 0; i <= grid.tag_cols; ++i) {
        rect_B(i * pitch - sq, j * pitch - sq, i * pitch, j * pitch, black - white);
      }
    }
  }
  cv::Mat tex;
  tex_f.convertTo(tex, CV_8UC1);
  Eigen::Isometry3d T_B_P = Eigen::Isometry3d::Identity();
  T_B_P.translation() = Eigen::Vector3d(x_lo, y_lo, 0.0);
  TexturedPlane plane;
  plane.T_G_P = T_G_B * T_B_P;
  plane.px_per_m = ppm;
  plane.size_m = Eigen::Vector2d(sx, sy);
  plane.texture = tex;
  return plane;
}

}  // namespace sim
}  // namespace tdvio
