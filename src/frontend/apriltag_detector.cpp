#include "frontend/apriltag_detector.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
}

#include "tdvio/core/error.h"
#include "core/option_check.h"

namespace tdvio {

std::string AprilTagDetectorOptions::validate() const { return CheckOptions(*this); }

namespace {

// libapriltag (3.3) pixel convention: its corner coordinates are OpenCV's + 0.5 (see the
// header and docs/math/frontend.md; checked by the synthetic test).
constexpr double kApriltagToOpenCvPx = -0.5;

// Width of the black-bordered square in bits for tag36h11 with the given border.
int WidthAtBorder(int black_border_bits) { return 6 + 2 * black_border_bits; }

void CheckGray(const cv::Mat& image, const char* what) {
  if (image.empty() || image.type() != CV_8UC1) {
    throw InputError(std::string("AprilTagDetector: ") + what +
                     " must be a non-empty 8-bit single-channel image (CV_8UC1)");
  }
}

// Bilinear intensity at (x, y) in OpenCV convention; false outside the image.
bool Sample(const cv::Mat& g, double x, double y, double* v) {
  if (!(x >= 0 && y >= 0 && x < g.cols - 1 && y < g.rows - 1)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const uint8_t* r0 = g.ptr<uint8_t>(y0);
  const uint8_t* r1 = g.ptr<uint8_t>(y0 + 1);
  *v = (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
  return true;
}

// Edge refinement: along each side of the quad, points where the intensity crosses the
// mean of the black border and the white outside (the 50 % level of a symmetric blur),
// a total-least-squares line through them, corners = intersections of adjacent lines.
// Returns false (corners unchanged) when a side has too few edge points.
bool RefineEdges(const cv::Mat& g, double bit_px, std::array<Eigen::Vector2d, 4>* c) {
  std::array<Eigen::Vector3d, 4> lines;  // a x + b y + d = 0, (a, b) unit, for side k->k+1
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& p : *c) centre += p / 4;
  const double reach = std::max(1.0, 0.5 * bit_px);  // black/white sample distance
  const double search = std::max(1.5, 0.4 * bit_px);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d a = (*c)[k], b = (*c)[(k + 1) % 4];
    const Eigen::Vector2d dir = (b - a).normalized();
    Eigen::Vector2d n(-dir.y(), dir.x());
    if (n.dot(a - centre) < 0) n = -n;  // outward
    std::vector<Eigen::Vector2d> pts;
    const int m = std::max(8, static_cast<int>((b - a).norm() / 2));
    for (int i = 0; i < m; ++i) {
      const double t = 0.15 + 0.7 * (i + 0.5) / m;
      const Eigen::Vector2d p = a + t * (b - a);
      double black, white;
      if (!Sample(g, p.x() - reach * n.x(), p.y() - reach * n.y(), &black) ||
          !Sample(g, p.x() + reach * n.x(), p.y() + reach * n.y(), &white))
        continue;
      if (white - black < 10) continue;
      const double mid = 0.5 * (black + white);
      // Walk from inside to outside; first crossing of mid, linearly interpolated.
      const double step = 0.1;
      double prev_v = 0, prev_s = -search;
      bool have_prev = false, found = false;
      double s_cross = 0;
      for (double sd = -search; sd <= search + 1e-9; sd += step) {
        double v;
        if (!Sample(g, p.x() + sd * n.x(), p.y() + sd * n.y(), &v)) break;
        if (have_prev && prev_v < mid && v >= mid) {
          s_cross = prev_s + step * (mid - prev_v) / (v - prev_v);
          found = true;
          break;
        }
        prev_v = v;
        prev_s = sd;
        have_prev = true;
      }
      if (found) pts.push_back(p + s_cross * n);
    }
    if (pts.size() < 4) return false;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& q : pts) mean += q / static_cast<double>(pts.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& q : pts) cov += (q - mean) * (q - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    const Eigen::Vector2d normal = es.eigenvectors().col(0);  // smallest eigenvalue
    lines[k] = Eigen::Vector3d(normal.x(), normal.y(), -normal.dot(mean));
  }
  std::array<Eigen::Vector2d, 4> out;
  for (int k = 0; k < 4; ++k) {
    // corner k is the intersection of side k-1 (k-1 -> k) and side k (k -> k+1)
    const Eigen::Vector3d x = lines[(k + 3) % 4].cross(lines[k]);
    if (std::abs(x.z()) < 1e-12) return false;
    out[k] = x.head<2>() / x.z();
    if ((out[k] - (*c)[k]).norm() > std::max(1.5, 0.5 * bit_px)) return false;
  }
  *c = out;
  return true;
}

}  // namespace

struct AprilTagDetector::Impl {
  AprilTagDetectorOptions options;
  apriltag_family_t* base = nullptr;   // tag36h11_create()
  apriltag_family_t family{};          // copy with the border geometry of `options`
  std::vector<uint32_t> bit_x, bit_y;  // owned bit positions of `family`
  apriltag_detector_t* td = nullptr;

  explicit Impl(const AprilTagDetectorOptions& opt) : options(opt) {
    base = tag36h11_create();
    family = *base;
    family.impl = nullptr;
    const int shift = opt.black_border_bits - 1;
    bit_x.resize(base->nbits);
    bit_y.resize(base->nbits);
    for (uint32_t i = 0; i < base->nbits; ++i) {
      bit_x[i] = base->bit_x[i] + static_cast<uint32_t>(shift);
      bit_y[i] = base->bit_y[i] + static_cast<uint32_t>(shift);
    }
    family.bit_x = bit_x.data();
    family.bit_y = bit_y.data();
    family.width_at_border = WidthAtBorder(opt.black_border_bits);
    family.total_width = family.width_at_border + 2;
    td = apriltag_detector_create();
    apriltag_detector_add_family_bits(td, &family, opt.max_hamming);
    td->quad_decimate = static_cast<float>(opt.quad_decimate);
    td->quad_sigma = static_cast<float>(opt.quad_sigma);
    td->refine_edges = opt.refine_edges;
    td->decode_sharpening = opt.decode_sharpening;
    td->nthreads = opt.nthreads;
    td->debug = false;
  }
  ~Impl() {
    if (td) apriltag_detector_destroy(td);  // frees the family's quick-decode table
    if (base) tag36h11_destroy(base);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
};

AprilTagDetector::AprilTagDetector(const AprilTagDetectorOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("AprilTagDetectorOptions: " + why);
  impl_ = std::make_unique<Impl>(options);
}

AprilTagDetector::~AprilTagDetector() = default;
AprilTagDetector::AprilTagDetector(AprilTagDetector&&) noexcept = default;
AprilTagDetector& AprilTagDetector::operator=(AprilTagDetector&&) noexcept = default;

const AprilTagDetectorOptions& AprilTagDetector::options() const { return impl_->options; }

void AprilTagDetector::RefineCorners(const cv::Mat& gray, TagDetection* det) const {
  const AprilTagDetectorOptions& o = impl_->options;
  det->corner_refined = {false, false, false, false};
  det->edges_refined = false;
  // Bit size in pixels from the shorter side of the quad.
  double side_px = 1e9;
  for (int k = 0; k < 4; ++k)
    side_px = std::min(side_px, (det->corners_px[k] - det->corners_px[(k + 1) % 4]).norm());
  const double bit_px = side_px / WidthAtBorder(o.black_border_bits);
  if (o.edge_refine) det->edges_refined = RefineEdges(gray, bit_px, &det->corners_px);
  if (!o.subpix_refine) return;
  // Per corner: a corner too close to the image border for the window stays unrefined.
  const double max_shift_px = std::max(1.0, o.subpix_max_shift_bits * bit_px);
  for (int k = 0; k < 4; ++k)
    det->corner_refined[k] = RefinePoint(gray, bit_px, max_shift_px, &det->corners_px[k]);
}

bool AprilTagDetector::RefinePoint(const cv::Mat& gray, double bit_px, double max_shift_px,
                                   Eigen::Vector2d* uv) const {
  const AprilTagDetectorOptions& o = impl_->options;
  const double border_px = bit_px * o.black_border_bits;
  const int half = std::clamp(static_cast<int>(std::lround(o.subpix_window_bits * border_px)),
                              2, 15);
  if (!(uv->x() >= half + 1 && uv->y() >= half + 1 && uv->x() < gray.cols - half - 2 &&
        uv->y() < gray.rows - half - 2))
    return false;  // too close to the border for the window
  std::vector<cv::Point2f> pt = {
      cv::Point2f(static_cast<float>(uv->x()), static_cast<float>(uv->y()))};
  cv::cornerSubPix(gray, pt, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT,
                                    o.subpix_max_iterations, o.subpix_epsilon_px));
  const Eigen::Vector2d r(pt[0].x, pt[0].y);
  if (!(std::isfinite(r.x()) && std::isfinite(r.y())) || (r - *uv).norm() > max_shift_px)
    return false;
  *uv = r;
  return true;
}

std::vector<TagDetection> AprilTagDetector::Detect(const cv::Mat& detect_image,
                                                   const cv::Mat& refine_image) const {
  CheckGray(detect_image, "detect_image");
  return Detect(detect_image, refine_image, cv::Rect(0, 0, detect_image.cols, detect_image.rows));
}

std::vector<TagDetection> AprilTagDetector::Detect(const cv::Mat& detect_image,
                                                   const cv::Mat& refine_image,
                                                   const cv::Rect& roi) const {
  CheckGray(detect_image, "detect_image");
  CheckGray(refine_image, "refine_image");
  if (detect_image.size() != refine_image.size())
    throw InputError("AprilTagDetector: detect_image and refine_image differ in size");
  std::vector<TagDetection> out =
      DetectUnrefined(detect_image, roi, impl_->options.min_white_black_diff);
  for (TagDetection& t : out) RefineCorners(refine_image, &t);
  return out;
}

std::vector<TagDetection> AprilTagDetector::DetectUnrefined(const cv::Mat& detect_image,
                                                            const cv::Rect& roi_in,
                                                            int min_white_black_diff) const {
  CheckGray(detect_image, "detect_image");
  if (min_white_black_diff < 1)
    throw InputError("AprilTagDetector: min_white_black_diff must be >= 1, got " +
                     std::to_string(min_white_black_diff));
  const cv::Rect roi = roi_in & cv::Rect(0, 0, detect_image.cols, detect_image.rows);
  std::vector<TagDetection> out;
  if (roi.width < 8 || roi.height < 8) return out;  // no tag fits
  image_u8_t im{roi.width, roi.height, static_cast<int32_t>(detect_image.step),
                const_cast<uint8_t*>(detect_image.ptr<uint8_t>(roi.y) + roi.x)};
  impl_->td->qtp.min_white_black_diff = min_white_black_diff;
  zarray_t* dets = apriltag_detector_detect(impl_->td, &im);
  // libapriltag's pixels (+0.5 convention) of the crop -> OpenCV pixels of the full image.
  const Eigen::Vector2d offset(roi.x + kApriltagToOpenCvPx, roi.y + kApriltagToOpenCvPx);
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, i, &d);
    if (d->decision_margin < impl_->options.min_decision_margin) continue;
    TagDetection t;
    t.tag_id = d->id;
    t.hamming = d->hamming;
    t.decision_margin = d->decision_margin;
    for (int k = 0; k < 4; ++k) t.corners_px[k] = Eigen::Vector2d(d->p[k][0], d->p[k][1]) + offset;
    Eigen::Matrix3d H;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H(r, c) = MATD_EL(d->H, r, c);
    Eigen::Matrix3d shift = Eigen::Matrix3d::Identity();
    shift(0, 2) = offset.x();
    shift(1, 2) = offset.y();
    t.H_img_tag = shift * H;
    out.push_back(t);
  }
  apriltag_detections_destroy(dets);
  std::stable_sort(out.begin(), out.end(), [](const TagDetection& a, const TagDetection& b) {
    return a.tag_id < b.tag_id;
  });
  return out;
}

cv::Mat RenderTag36h11(int tag_id, int black_border_bits, const Eigen::Matrix3d& H_img_tag,
                       const cv::Size& size, int supersample, uint8_t background,
                       double corner_square_ratio) {
  if (black_border_bits < 1 || black_border_bits > 3)
    throw InputError("RenderTag36h11: black_border_bits must be 1..3");
  if (supersample < 1) throw InputError("RenderTag36h11: supersample must be >= 1");
  apriltag_family_t* fam = tag36h11_create();
  if (tag_id < 0 || static_cast<uint32_t>(tag_id) >= fam->ncodes) {
    const uint32_t n = fam->ncodes;
    tag36h11_destroy(fam);
    throw InputError("RenderTag36h11: tag_id " + std::to_string(tag_id) + " not in 0.." +
                     std::to_string(n - 1));
  }
  // Cell grid: W x W cells inside the outer black edge, plus one white quiet-zone cell.
  const int W = WidthAtBorder(black_border_bits);
  cv::Mat cells(W + 2, W + 2, CV_8UC1, cv::Scalar(255));  // index = cell + 1
  cells(cv::Rect(1, 1, W, W)).setTo(0);
  const uint64_t code = fam->codes[tag_id];
  for (uint32_t i = 0; i < fam->nbits; ++i) {
    if (code & (uint64_t{1} << (fam->nbits - i - 1))) {
      const int cx = static_cast<int>(fam->bit_x[i]) + black_border_bits - 1;
      const int cy = static_cast<int>(fam->bit_y[i]) + black_border_bits - 1;
      cells.at<uint8_t>(cy + 1, cx + 1) = 255;
    }
  }
  tag36h11_destroy(fam);
  const Eigen::Matrix3d H_tag_img = H_img_tag.inverse();
  cv::Mat out(size, CV_8UC1);
  const double step = 1.0 / supersample;
  for (int v = 0; v < size.height; ++v) {
    for (int u = 0; u < size.width; ++u) {
      double sum = 0;
      for (int sy = 0; sy < supersample; ++sy) {
        for (int sx = 0; sx < supersample; ++sx) {
          // Pixel (u, v) covers [u-0.5, u+0.5] x [v-0.5, v+0.5] (OpenCV convention).
          const Eigen::Vector3d p(u - 0.5 + (sx + 0.5) * step, v - 0.5 + (sy + 0.5) * step, 1);
          const Eigen::Vector3d t = H_tag_img * p;
          const double tx = t.x() / t.z(), ty = t.y() / t.z();
          // tag coordinate -> cell coordinate (0..W inside the black edge)
          const double cx = (tx + 1.0) * 0.5 * W, cy = (ty + 1.0) * 0.5 * W;
          const int ix = static_cast<int>(std::floor(cx)) + 1;
          const int iy = static_cast<int>(std::floor(cy)) + 1;
          const double ax = std::abs(tx), ay = std::abs(ty);
          if (corner_square_ratio > 0 && ax > 1 && ay > 1 && ax < 1 + 2 * corner_square_ratio &&
              ay < 1 + 2 * corner_square_ratio)
            sum += 0;  // AprilGrid square touching the tag corner
          else if (ix < 0 || iy < 0 || ix >= W + 2 || iy >= W + 2)
            sum += background;
          else
            sum += cells.at<uint8_t>(iy, ix);
        }
      }
      out.at<uint8_t>(v, u) =
          static_cast<uint8_t>(std::lround(sum / (supersample * supersample)));
    }
  }
  return out;
}

}  // namespace tdvio
