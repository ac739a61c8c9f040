#include "sim/image_renderer.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "tdvio/core/error.h"
#include "sim/random.h"

namespace tdvio {
namespace sim {

namespace {

// Stream of the image noise (beyond the streams of random.h, which the renderer does not use).
constexpr uint64_t kImageNoiseStream = 101;
// Largest |normalised coordinate| of the pinhole intermediate image (about 143 deg of field
// of view per axis); samples of a wider (fisheye) camera beyond it show the background.
constexpr double kMaxNormalised = 3.0;
// Size of the pinhole intermediate image is capped at this many times the output samples.
constexpr double kMaxPinholeAreaRatio = 16.0;

using Polygon = std::vector<Eigen::Vector3d>;
using Polygon2 = std::vector<Eigen::Vector2d>;

// Sutherland-Hodgman against the half-space z >= z_min.
Polygon ClipNear(const Polygon& in, double z_min) {
  Polygon out;
  for (size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % in.size()];
    const bool a_in = a.z() >= z_min, b_in = b.z() >= z_min;
    if (a_in) out.push_back(a);
    if (a_in != b_in) out.push_back(a + (z_min - a.z()) / (b.z() - a.z()) * (b - a));
  }
  return out;
}

// Sutherland-Hodgman against n . p + d >= 0.
Polygon2 ClipHalfPlane(const Polygon2& in, const Eigen::Vector2d& n, double d) {
  Polygon2 out;
  for (size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector2d& a = in[i];
    const Eigen::Vector2d& b = in[(i + 1) % in.size()];
    const double fa = n.dot(a) + d, fb = n.dot(b) + d;
    if (fa >= 0) out.push_back(a);
    if ((fa >= 0) != (fb >= 0)) out.push_back(a + fa / (fa - fb) * (b - a));
  }
  return out;
}

cv::Matx33d ToCv(const Eigen::Matrix3d& m) {
  cv::Matx33d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m(r, c);
  return out;
}

}  // namespace

std::string ImageRenderOptions::validate() const {
  std::ostringstream why;
  if (supersample < 1 || supersample > 8) {
    why << "supersample must be in 1..8 (got " << supersample << ")";
  } else if (!(std::isfinite(noise_sigma_gray) && noise_sigma_gray >= 0)) {
    why << "noise_sigma_gray must be finite and >= 0 (got " << noise_sigma_gray << ")";
  } else if (!(std::isfinite(blur_sigma_px) && blur_sigma_px >= 0 && blur_sigma_px <= 20)) {
    why << "blur_sigma_px must be in [0, 20] (got " << blur_sigma_px << ")";
  } else if (!(background_gray >= 0 && background_gray <= 255)) {
    why << "background_gray must be in [0, 255] (got " << background_gray << ")";
  } else if (!(std::isfinite(near_clip_m) && near_clip_m > 0)) {
    why << "near_clip_m must be positive (got " << near_clip_m << ")";
  }
  return why.str();
}

ImageRenderer::ImageRenderer(const CameraIntrinsics& intrinsics, const ImageRenderOptions& options)
    : camera_(intrinsics), options_(options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("ImageRenderOptions: " + why);
  const int W = intrinsics.width_px, H = intrinsics.height_px;
  const int ss = options.supersample;

  // Exact undistortion at the output pixel centres, one pixel beyond the image on every side
  // (grid index (i, j) = pixel (i - 1, j - 1)); sub-samples interpolate bilinearly between
  // them (for EuRoC's radtan at most 1.2e-3 pinhole px against exact undistortion at the
  // sub-samples; measured once over the image, see docs/math/simulator.md).
  const int gw = W + 2, gh = H + 2;
  cv::Mat xn_grid(gh, gw, CV_64FC2);
  for (int j = 0; j < gh; ++j) {
    for (int i = 0; i < gw; ++i) {
      Eigen::Vector2d xn;
      cv::Vec2d& g = xn_grid.at<cv::Vec2d>(j, i);
      if (camera_.Undistort(Eigen::Vector2d(i - 1.0, j - 1.0), &xn) &&
          xn.cwiseAbs().maxCoeff() <= kMaxNormalised) {
        g = cv::Vec2d(xn.x(), xn.y());
      } else {
        g = cv::Vec2d(std::nan(""), std::nan(""));
      }
    }
  }
  // Normalised coordinates of every sample; sample (i, j) of the supersampled image sits at
  // pixel ((i + 0.5) / ss - 0.5, (j + 0.5) / ss - 0.5) of the output image.
  cv::Mat xn_samples(H * ss, W * ss, CV_64FC2);
  double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
  for (int j = 0; j < H * ss; ++j) {
    const double v = (j + 0.5) / ss - 0.5 + 1.0;  // grid coordinate
    const int j0 = std::min(static_cast<int>(std::floor(v)), gh - 2);
    const double fy = v - j0;
    for (int i = 0; i < W * ss; ++i) {
      const double u = (i + 0.5) / ss - 0.5 + 1.0;
      const int i0 = std::min(static_cast<int>(std::floor(u)), gw - 2);
      const double fx = u - i0;
      const cv::Vec2d g = (1 - fy) * ((1 - fx) * xn_grid.at<cv::Vec2d>(j0, i0) +
                                      fx * xn_grid.at<cv::Vec2d>(j0, i0 + 1)) +
                          fy * ((1 - fx) * xn_grid.at<cv::Vec2d>(j0 + 1, i0) +
                                fx * xn_grid.at<cv::Vec2d>(j0 + 1, i0 + 1));
      xn_samples.at<cv::Vec2d>(j, i) = g;
      if (std::isfinite(g[0]) && std::isfinite(g[1])) {
        x_lo = std::min(x_lo, g[0]);
        x_hi = std::max(x_hi, g[0]);
        y_lo = std::min(y_lo, g[1]);
        y_hi = std::max(y_hi, g[1]);
      }
    }
  }
  if (!(x_lo < x_hi && y_lo < y_hi)) {
    throw InputError("ImageRenderer: no pixel of the camera could be undistorted");
  }
  // Pinhole intermediate: focal lengths ss * f, 2 px margin on every side.
  const double fu = ss * intrinsics.fu_px, fv = ss * intrinsics.fv_px;
  const double margin = 2.0;
  K_pinhole_ << fu, 0, margin - fu * x_lo, 0, fv, margin - fv * y_lo, 0, 0, 1;
  pinhole_size_ = cv::Size(static_cast<int>(std::ceil(fu * (x_hi - x_lo) + 2 * margin)) + 1,
                           static_cast<int>(std::ceil(fv * (y_hi - y_lo) + 2 * margin)) + 1);
  if (static_cast<double>(pinhole_size_.area()) >
      kMaxPinholeAreaRatio * static_cast<double>(W * ss) * (H * ss)) {
    std::ostringstream msg;
    msg << "ImageRenderer: the field of view needs a pinhole image of " << pinhole_size_.width
        << "x" << pinhole_size_.height << " samples (more than " << kMaxPinholeAreaRatio
        << " times the output); use a smaller supersample";
    throw InputError(msg.str());
  }
  map_x_.create(H * ss, W * ss, CV_32F);
  map_y_.create(H * ss, W * ss, CV_32F);
  for (int j = 0; j < H * ss; ++j) {
    for (int i = 0; i < W * ss; ++i) {
      const cv::Vec2d g = xn_samples.at<cv::Vec2d>(j, i);
      const bool ok = std::isfinite(g[0]) && std::isfinite(g[1]);
      map_x_.at<float>(j, i) = ok ? static_cast<float>(fu * g[0] + K_pinhole_(0, 2)) : -1e4f;
      map_y_.at<float>(j, i) = ok ? static_cast<float>(fv * g[1] + K_pinhole_(1, 2)) : -1e4f;
    }
  }
}

void ImageRenderer::AddPlane(const TexturedPlane& plane) {
  if (plane.texture.empty() || plane.texture.type() != CV_8UC1) {
    throw InputError("ImageRenderer::AddPlane: the texture must be a non-empty CV_8UC1 image");
  }
  if (!(plane.size_m.x() > 0 && plane.size_m.y() > 0 && plane.px_per_m > 0 &&
        std::isfinite(plane.px_per_m) && plane.size_m.allFinite())) {
    throw InputError("ImageRenderer::AddPlane: size_m and px_per_m must be positive");
  }
  PlaneData data;
  data.plane = plane;
  cv::Mat level;
  plane.texture.convertTo(level, CV_32F);
  data.pyramid.push_back(level);
  while (std::min(level.cols, level.rows) >= 16) {
    cv::Mat next;
    cv::pyrDown(level, next);
    data.pyramid.push_back(next);
    level = next;
  }
  planes_.push_back(std::move(data));
}

void ImageRenderer::DrawPlane(const PlaneData& p, const Eigen::Isometry3d& T_C_G,
                              cv::Mat* canvas) const {
  const TexturedPlane& plane = p.plane;
  const Eigen::Isometry3d T_C_P = T_C_G * plane.T_G_P;
  // Back-face culling: the camera must be on the +z side of the plane.
  const Eigen::Vector3d p_P_C = T_C_P.inverse().translation();
  if (!(p_P_C.z() > 0)) return;

  const double sx = plane.size_m.x(), sy = plane.size_m.y();
  const Polygon corners_C = {T_C_P * Eigen::Vector3d(0, 0, 0), T_C_P * Eigen::Vector3d(sx, 0, 0),
                             T_C_P * Eigen::Vector3d(sx, sy, 0), T_C_P * Eigen::Vector3d(0, sy, 0)};
  const Polygon front = ClipNear(corners_C, options_.near_clip_m);
  if (front.size() < 3) return;
  Polygon2 poly;
  for (const Eigen::Vector3d& c : front) {
    const Eigen::Vector3d h = K_pinhole_ * c;
    poly.push_back(h.head<2>() / h.z());
  }
  // Clip to the canvas (one pixel beyond it) so that the pixel coordinates stay small.
  const double w = canvas->cols, hgt = canvas->rows;
  poly = ClipHalfPlane(poly, Eigen::Vector2d(1, 0), 1.0);
  poly = ClipHalfPlane(poly, Eigen::Vector2d(-1, 0), w);
  poly = ClipHalfPlane(poly, Eigen::Vector2d(0, 1), 1.0);
  poly = ClipHalfPlane(poly, Eigen::Vector2d(0, -1), hgt);
  if (poly.size() < 3) return;
  double u_lo = 1e300, u_hi = -1e300, v_lo = 1e300, v_hi = -1e300;
  for (const Eigen::Vector2d& q : poly) {
    u_lo = std::min(u_lo, q.x());
    u_hi = std::max(u_hi, q.x());
    v_lo = std::min(v_lo, q.y());
    v_hi = std::max(v_hi, q.y());
  }
  const cv::Rect box = cv::Rect(cv::Point(static_cast<int>(std::floor(u_lo)),
                                          static_cast<int>(std::floor(v_lo))),
                                cv::Point(static_cast<int>(std::ceil(u_hi)) + 1,
                                          static_cast<int>(std::ceil(v_hi)) + 1)) &
                       cv::Rect(0, 0, canvas->cols, canvas->rows);
  if (box.area() <= 0) return;

  // Plane point (x_P, y_P, 1) -> canvas pixel: K [r1 r2 t] (homogeneous).
  Eigen::Matrix3d M;
  M.col(0) = T_C_P.linear().col(0);
  M.col(1) = T_C_P.linear().col(1);
  M.col(2) = T_C_P.translation();
  const Eigen::Matrix3d H_img_plane = K_pinhole_ * M;
  const Eigen::Matrix3d H_plane_img = H_img_plane.inverse();

  // Texture level: the finest level that is not magnified less than 1:1... i.e. choose the
  // level from the smallest number of level-0 texels per canvas pixel over the visible part
  // (the nearest part stays sharp; farther parts are more minified).
  double min_texels_per_px = 1e300;
  auto texels_per_px = [&](const Eigen::Vector2d& q) {
    // d(x_P, y_P) / d(u, v) of the projective map, times px_per_m.
    const Eigen::Vector3d h = H_plane_img * Eigen::Vector3d(q.x(), q.y(), 1.0);
    Eigen::Matrix<double, 2, 2> J;
    for (int k = 0; k < 2; ++k) {
      J(0, k) = (H_plane_img(0, k) - h.x() / h.z() * H_plane_img(2, k)) / h.z();
      J(1, k) = (H_plane_img(1, k) - h.y() / h.z() * H_plane_img(2, k)) / h.z();
    }
    return std::sqrt(std::abs(J.determinant())) * plane.px_per_m;
  };
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& q : poly) {
    min_texels_per_px = std::min(min_texels_per_px, texels_per_px(q));
    centroid += q / static_cast<double>(poly.size());
  }
  min_texels_per_px = std::min(min_texels_per_px, texels_per_px(centroid));
  int level = 0;
  while (level + 1 < static_cast<int>(p.pyramid.size()) &&
         min_texels_per_px >= std::pow(2.0, level + 1)) {
    ++level;
  }
  // Texture pixel (a, b) of level L is level-0 pixel (2^L a, 2^L b) (cv::pyrDown), i.e. the
  // plane point x = (2^L a + 0.5) / ppm, y = sy - (2^L b + 0.5) / ppm.
  const double scale = std::pow(2.0, level) / plane.px_per_m;
  Eigen::Matrix3d A;
  A << scale, 0, 0.5 / plane.px_per_m, 0, -scale, sy - 0.5 / plane.px_per_m, 0, 0, 1;
  Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
  shift(0, 2) = -box.x;
  shift(1, 2) = -box.y;
  const Eigen::Matrix3d H_box_tex = shift * H_img_plane * A;

  cv::Mat warped;
  cv::warpPerspective(p.pyramid[level], warped, ToCv(H_box_tex), box.size(), cv::INTER_LINEAR,
                      cv::BORDER_REPLICATE);
  cv::Mat mask = cv::Mat::zeros(box.size(), CV_8UC1);
  constexpr int kShift = 8;
  std::vector<cv::Point> pts;
  for (const Eigen::Vector2d& q : poly) {
    pts.emplace_back(static_cast<int>(std::lround((q.x() - box.x) * (1 << kShift))),
                     static_cast<int>(std::lround((q.y() - box.y) * (1 << kShift))));
  }
  cv::fillConvexPoly(mask, pts, cv::Scalar(255), cv::LINE_8, kShift);
  cv::Mat target = (*canvas)(box);
  warped.copyTo(target, mask);
}

cv::Mat ImageRenderer::RenderPinhole(const Eigen::Isometry3d& T_G_C) const {
  cv::Mat canvas(pinhole_size_, CV_32F, cv::Scalar(options_.background_gray));
  const Eigen::Isometry3d T_C_G = T_G_C.inverse();
  // Painter's order: far planes first (distance from the camera to the plane's centre).
  std::vector<std::pair<double, size_t>> order;
  for (size_t i = 0; i < planes_.size(); ++i) {
    const TexturedPlane& pl = planes_[i].plane;
    const Eigen::Vector3d c_G = pl.T_G_P * Eigen::Vector3d(0.5 * pl.size_m.x(), 0.5 * pl.size_m.y(), 0);
    order.emplace_back(-(T_C_G * c_G).norm(), i);
  }
  std::sort(order.begin(), order.end());
  for (const auto& o : order) DrawPlane(planes_[o.second], T_C_G, &canvas);
  return canvas;
}

cv::Mat ImageRenderer::RenderFloat(const Eigen::Isometry3d& T_G_C) const {
  const cv::Mat pinhole = RenderPinhole(T_G_C);
  cv::Mat distorted;
  cv::remap(pinhole, distorted, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(options_.background_gray));
  if (options_.supersample == 1) return distorted;
  const CameraIntrinsics& k = camera_.intrinsics();
  cv::Mat image;
  cv::resize(distorted, image, cv::Size(k.width_px, k.height_px), 0, 0, cv::INTER_AREA);
  return image;
}

cv::Mat ImageRenderer::Finish(cv::Mat image, uint64_t noise_seed) const {
  if (options_.blur_sigma_px > 0) {
    cv::GaussianBlur(image, image, cv::Size(0, 0), options_.blur_sigma_px, options_.blur_sigma_px,
                     cv::BORDER_REFLECT);
  }
  cv::Mat out(image.size(), CV_8UC1);
  SimRng rng(noise_seed, static_cast<RngStream>(kImageNoiseStream));
  const double sigma = options_.noise_sigma_gray;
  for (int v = 0; v < image.rows; ++v) {
    const float* src = image.ptr<float>(v);
    uint8_t* dst = out.ptr<uint8_t>(v);
    for (int u = 0; u < image.cols; ++u) {
      const double value = src[u] + (sigma > 0 ? sigma * rng.Normal() : 0.0);
      dst[u] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
    }
  }
  return out;
}

cv::Mat ImageRenderer::Render(const Eigen::Isometry3d& T_G_C, uint64_t noise_seed) const {
  return Finish(RenderFloat(T_G_C), noise_seed);
}

cv::Mat ImageRenderer::RenderExposure(const std::vector<Eigen::Isometry3d>& T_G_C,
                                      uint64_t noise_seed) const {
  if (T_G_C.empty()) throw InputError("ImageRenderer::RenderExposure: no pose given");
  if (T_G_C.size() == 1) return Render(T_G_C.front(), noise_seed);
  cv::Mat sum = RenderFloat(T_G_C.front());
  for (size_t i = 1; i < T_G_C.size(); ++i) sum += RenderFloat(T_G_C[i]);
  sum /= static_cast<double>(T_G_C.size());
  return Finish(sum, noise_seed);
}

}  // namespace sim
}  // namespace tdvio
