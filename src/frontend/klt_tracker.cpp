#include "frontend/klt_tracker.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "tdvio/core/error.h"

namespace tdvio {

std::string KltTrackerOptions::validate() const {
  std::ostringstream s;
  if (max_features < 1) s << "max_features must be >= 1, got " << max_features;
  else if (grid_cols < 1 || grid_rows < 1) s << "grid_cols and grid_rows must be >= 1";
  else if (!(min_distance_px >= 0)) s << "min_distance_px must be >= 0";
  else if (!(quality_level > 0 && quality_level < 1)) s << "quality_level must be in (0, 1)";
  else if (corner_block_size < 3) s << "corner_block_size must be >= 3";
  else if (border_px < 0) s << "border_px must be >= 0";
  else if (!(refill_ratio > 0 && refill_ratio <= 1)) s << "refill_ratio must be in (0, 1]";
  else if (win_size_px < 5 || win_size_px % 2 == 0) s << "win_size_px must be odd and >= 5";
  else if (pyramid_levels < 0 || pyramid_levels > 8) s << "pyramid_levels must be 0..8";
  else if (lk_max_iterations < 1) s << "lk_max_iterations must be >= 1";
  else if (!(lk_epsilon > 0)) s << "lk_epsilon must be > 0";
  else if (max_frames_between_detections < 1) s << "max_frames_between_detections must be >= 1";
  else if (!(fb_max_error_px > 0)) s << "fb_max_error_px must be > 0";
  else if (!(ransac_threshold_px > 0)) s << "ransac_threshold_px must be > 0";
  else if (!(ransac_confidence > 0 && ransac_confidence < 1))
    s << "ransac_confidence must be in (0, 1)";
  return s.str();
}

namespace {
const CameraIntrinsics& CheckedIntrinsics(const CameraIntrinsics& in,
                                          const KltTrackerOptions& o) {
  std::string why = in.validate();
  if (!why.empty()) throw InputError("KltTracker: intrinsics: " + why);
  why = o.validate();
  if (!why.empty()) throw InputError("KltTrackerOptions: " + why);
  return in;
}
}  // namespace

KltTracker::KltTracker(const CameraIntrinsics& intrinsics, const KltTrackerOptions& options)
    : camera_(CheckedIntrinsics(intrinsics, options)), options_(options) {}

void KltTracker::Reset() {
  prev_pyramid_.clear();
  prev_pts_.clear();
  prev_ids_.clear();
  has_prev_ = false;
  count_after_detect_ = 0;
  frames_since_detect_ = 0;
  stats_ = {};
}

void KltTracker::Detect(const cv::Mat& gray, std::vector<cv::Point2f>* pts,
                        std::vector<int64_t>* ids) {
  const KltTrackerOptions& o = options_;
  const int want = o.max_features - static_cast<int>(pts->size());
  if (want <= 0) return;
  cv::Mat mask(gray.size(), CV_8UC1, cv::Scalar(0));
  const int b = o.border_px;
  if (gray.cols - 2 * b <= 0 || gray.rows - 2 * b <= 0) return;
  mask(cv::Rect(b, b, gray.cols - 2 * b, gray.rows - 2 * b)).setTo(255);
  for (const auto& p : *pts)
    cv::circle(mask, p, static_cast<int>(std::ceil(o.min_distance_px)), cv::Scalar(0), -1);
  std::vector<cv::Point2f> cand;
  cv::goodFeaturesToTrack(gray, cand, 3 * o.max_features, o.quality_level, o.min_distance_px,
                          mask, o.corner_block_size);
  // Grid bucketing: strongest first (goodFeaturesToTrack's order), capped per cell,
  // counting the features already tracked in the cell.
  const int cells = o.grid_cols * o.grid_rows;
  const int cap = (o.max_features + cells - 1) / cells;
  std::vector<int> count(cells, 0);
  auto cell_of = [&](const cv::Point2f& p) {
    const int cx = std::clamp(static_cast<int>(p.x * o.grid_cols / gray.cols), 0, o.grid_cols - 1);
    const int cy = std::clamp(static_cast<int>(p.y * o.grid_rows / gray.rows), 0, o.grid_rows - 1);
    return cy * o.grid_cols + cx;
  };
  for (const auto& p : *pts) ++count[cell_of(p)];
  int added = 0;
  for (const auto& p : cand) {
    if (added >= want) break;
    int& c = count[cell_of(p)];
    if (c >= cap) continue;
    ++c;
    pts->push_back(p);
    ids->push_back(next_id_++);
    ++added;
  }
  stats_.created = added;
}

std::vector<uint8_t> KltTracker::RansacInliers(const std::vector<cv::Point2f>& a,
                                               const std::vector<cv::Point2f>& b) const {
  std::vector<uint8_t> inlier(a.size(), 1);
  if (!options_.ransac || a.size() < 8) return inlier;
  // Undistort with the camera model and express in pinhole pixels of the same focal
  // length, so the threshold is in pixels.
  const CameraIntrinsics& in = camera_.intrinsics();
  std::vector<cv::Point2f> ua, ub;
  std::vector<size_t> idx;
  ua.reserve(a.size());
  ub.reserve(a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    Eigen::Vector2d xa, xb;
    if (!camera_.Undistort(Eigen::Vector2d(a[i].x, a[i].y), &xa) ||
        !camera_.Undistort(Eigen::Vector2d(b[i].x, b[i].y), &xb)) {
      inlier[i] = 0;
      continue;
    }
    ua.emplace_back(static_cast<float>(in.fu_px * xa.x() + in.cu_px),
                    static_cast<float>(in.fv_px * xa.y() + in.cv_px));
    ub.emplace_back(static_cast<float>(in.fu_px * xb.x() + in.cu_px),
                    static_cast<float>(in.fv_px * xb.y() + in.cv_px));
    idx.push_back(i);
  }
  if (ua.size() < 8) return inlier;
  std::vector<uint8_t> m;
  const cv::Mat F = cv::findFundamentalMat(ua, ub, cv::FM_RANSAC, options_.ransac_threshold_px,
                                           options_.ransac_confidence, m);
  if (F.empty() || m.size() != ua.size()) return inlier;  // degenerate: keep all
  for (size_t k = 0; k < idx.size(); ++k) inlier[idx[k]] = m[k];
  return inlier;
}

std::vector<FeatureObservation> KltTracker::Track(const cv::Mat& gray, int64_t t_ns) {
  const CameraIntrinsics& in = camera_.intrinsics();
  if (gray.empty() || gray.type() != CV_8UC1)
    throw InputError("KltTracker::Track: frame at t_ns " + std::to_string(t_ns) +
                     ": expected a non-empty CV_8UC1 image");
  if (gray.cols != in.width_px || gray.rows != in.height_px)
    throw InputError("KltTracker::Track: frame at t_ns " + std::to_string(t_ns) + " is " +
                     std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                     ", expected " + std::to_string(in.width_px) + "x" +
                     std::to_string(in.height_px));
  if (has_prev_ && t_ns <= prev_t_ns_)
    throw InputError("KltTracker::Track: t_ns " + std::to_string(t_ns) +
                     " not after the previous frame's " + std::to_string(prev_t_ns_));
  const KltTrackerOptions& o = options_;
  stats_ = {};
  const cv::Size win(o.win_size_px, o.win_size_px);
  std::vector<cv::Mat> pyramid;
  cv::buildOpticalFlowPyramid(gray, pyramid, win, o.pyramid_levels, true);
  std::vector<cv::Point2f> pts;
  std::vector<int64_t> ids;
  if (has_prev_ && !prev_pts_.empty()) {
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                o.lk_max_iterations, o.lk_epsilon);
    std::vector<cv::Point2f> fwd, back;
    std::vector<uint8_t> st_f, st_b;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(prev_pyramid_, pyramid, prev_pts_, fwd, st_f, err, win,
                             o.pyramid_levels, term);
    back = prev_pts_;
    cv::calcOpticalFlowPyrLK(pyramid, prev_pyramid_, fwd, back, st_b, err, win,
                             o.pyramid_levels, term, cv::OPTFLOW_USE_INITIAL_FLOW);
    std::vector<cv::Point2f> a, c;
    std::vector<int64_t> kept_ids;
    const cv::Rect2f inside(0.f, 0.f, static_cast<float>(gray.cols - 1),
                            static_cast<float>(gray.rows - 1));
    for (size_t i = 0; i < prev_pts_.size(); ++i) {
      if (!st_f[i] || !inside.contains(fwd[i])) {
        ++stats_.lost_lk;
        continue;
      }
      if (!st_b[i] || cv::norm(back[i] - prev_pts_[i]) > o.fb_max_error_px) {
        ++stats_.lost_fb;
        continue;
      }
      a.push_back(prev_pts_[i]);
      c.push_back(fwd[i]);
      kept_ids.push_back(prev_ids_[i]);
    }
    const std::vector<uint8_t> inl = RansacInliers(a, c);
    for (size_t i = 0; i < c.size(); ++i) {
      if (!inl[i]) {
        ++stats_.lost_ransac;
        continue;
      }
      pts.push_back(c[i]);
      ids.push_back(kept_ids[i]);
    }
  }
  stats_.tracked = static_cast<int>(pts.size());
  // Refill when tracks were lost since the last detection (the grid cap may keep the count
  // below max_features in weakly textured views; detecting then would find nothing new and
  // cost most of the frame time).
  ++frames_since_detect_;
  const double n = static_cast<double>(pts.size());
  if (pts.empty() || n < o.refill_ratio * static_cast<double>(count_after_detect_) ||
      (n < o.refill_ratio * o.max_features &&
       frames_since_detect_ >= o.max_frames_between_detections)) {
    Detect(gray, &pts, &ids);
    count_after_detect_ = static_cast<int>(pts.size());
    frames_since_detect_ = 0;
  }
  std::vector<FeatureObservation> out(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    out[i].feature_id = ids[i];
    out[i].uv_px = Eigen::Vector2d(pts[i].x, pts[i].y);
  }
  prev_pyramid_ = std::move(pyramid);
  prev_pts_ = std::move(pts);
  prev_ids_ = std::move(ids);
  prev_t_ns_ = t_ns;
  has_prev_ = true;
  return out;
}

}  // namespace tdvio
