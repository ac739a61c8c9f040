// KltTracker: option/input checks, a synthetic sub-pixel shift, and the real EuRoC
// V1_01 micro sequence checked against the ground-truth motion.
#include "frontend/klt_tracker.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "sim/sim_config.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;

cv::Mat Texture(int w, int h, unsigned seed) {
  cv::Mat noise(h, w, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::Mat out;
  cv::GaussianBlur(noise, out, cv::Size(0, 0), 2.0);
  cv::normalize(out, out, 0, 255, cv::NORM_MINMAX);
  return out;
}

TEST(KltTracker, OptionsAndInputsAreChecked) {
  KltTrackerOptions o;
  EXPECT_EQ(o.validate(), "");
  o.win_size_px = 14;
  EXPECT_NE(o.validate(), "");
  EXPECT_THROW((KltTracker{sim::CameraSimConfig::EurocIntrinsics(), o}), InputError);
  KltTracker t(sim::CameraSimConfig::EurocIntrinsics());
  EXPECT_THROW(t.Track(cv::Mat(), 0), InputError);
  EXPECT_THROW(t.Track(cv::Mat(100, 100, CV_8UC1), 0), InputError);
  const cv::Mat img = Texture(752, 480, 1);
  EXPECT_FALSE(t.Track(img, 100).empty());
  EXPECT_THROW(t.Track(img, 100), InputError);  // not strictly increasing
  EXPECT_NO_THROW(t.Track(img, 101));
}

// A pure sub-pixel image shift (no RANSAC: a pixel shift is no camera motion under
// distortion): every feature moves by the shift within 0.1 px and keeps its id.
TEST(KltTracker, SyntheticShiftIsTrackedToATenthOfAPixel) {
  KltTrackerOptions o;
  o.ransac = false;
  KltTracker t(sim::CameraSimConfig::EurocIntrinsics(), o);
  const cv::Mat a = Texture(752, 480, 3);
  const cv::Vec2d shift(2.3, -1.6);
  cv::Mat b;
  const cv::Matx23d M(1, 0, shift[0], 0, 1, shift[1]);
  cv::warpAffine(a, b, M, a.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  const auto f0 = t.Track(a, 0);
  const auto f1 = t.Track(b, 50000000);
  ASSERT_GE(f0.size(), 100u);
  std::map<int64_t, Eigen::Vector2d> p0;
  for (const auto& f : f0) p0[f.feature_id] = f.uv_px;
  int matched = 0, good = 0;
  for (const auto& f : f1) {
    auto it = p0.find(f.feature_id);
    if (it == p0.end()) continue;
    ++matched;
    const Eigen::Vector2d d = f.uv_px - it->second - Eigen::Vector2d(shift[0], shift[1]);
    if (d.norm() < 0.1) ++good;
  }
  EXPECT_GE(matched, static_cast<int>(f0.size()) * 9 / 10);
  EXPECT_GE(good, matched * 95 / 100) << good << " of " << matched;
  EXPECT_EQ(t.last_stats().tracked, matched);
}

// A moving object: in the second of two real EuRoC frames a block is turned by 10 degrees
// about its centre. Its features track well (the block is rigid, so the forward-backward
// check keeps them), but they break the epipolar geometry of the nearly static rest:
// without RANSAC they stay; RANSAC must drop at least 40 % of them while rejecting almost
// nothing else. (Only a part: with a nearly static camera the fundamental matrix is
// nearly degenerate and a family of F fits the background, some of which fit part of the
// block too. A block merely translated is not caught at all: F = [e]x with e along the
// translation fits both. Measured: 14 -> 7 block features kept.)
TEST(KltTracker, RansacRejectsAnIndependentlyMovingBlock) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "euroc_v1_01_micro/mav0/cam0/data");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 11u);
  const cv::Mat a = cv::imread(files[0].string(), cv::IMREAD_GRAYSCALE);
  cv::Mat b = cv::imread(files[10].string(), cv::IMREAD_GRAYSCALE);
  const cv::Rect block(200, 100, 300, 250);
  cv::Mat b2 = b.clone();
  const cv::Point2f centre(block.width / 2.f, block.height / 2.f);
  const cv::Mat rot = cv::getRotationMatrix2D(centre, 10.0, 1.0);  // block coordinates
  {
    cv::Mat rotated;
    cv::warpAffine(b(block), rotated, rot, block.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
    rotated.copyTo(b2(block));
  }
  // Displacement that the block's rotation gives a point of frame a (block features only).
  auto block_motion_px = [&](const Eigen::Vector2d& p) {
    const double x = p.x() - block.x, y = p.y() - block.y;
    const double xr = rot.at<double>(0, 0) * x + rot.at<double>(0, 1) * y + rot.at<double>(0, 2);
    const double yr = rot.at<double>(1, 0) * x + rot.at<double>(1, 1) * y + rot.at<double>(1, 2);
    return std::hypot(xr - x, yr - y);
  };
  // Features well inside the block (in frame a), away from its pasted border.
  const cv::Rect inner(block.x + 16, block.y + 16, block.width - 32, block.height - 32);
  int kept_without = 0;
  for (bool ransac : {false, true}) {
    KltTrackerOptions o;
    o.ransac = ransac;
    o.max_features = 400;  // enough features inside the block
    o.min_distance_px = 10;
    KltTracker t(sim::CameraSimConfig::EurocIntrinsics(), o);
    const auto f0 = t.Track(a, 0);
    const auto f1 = t.Track(b2, 500000000);
    std::map<int64_t, Eigen::Vector2d> p0;
    for (const auto& f : f0) p0[f.feature_id] = f.uv_px;
    // Block features that the rotation moves by more than 3 px (3 x the RANSAC threshold).
    auto inside = [&](const Eigen::Vector2d& p) {
      return inner.contains(cv::Point(static_cast<int>(p.x()), static_cast<int>(p.y()))) &&
             block_motion_px(p) > 3.0;
    };
    int in_block_before = 0, in_block_after = 0;
    for (const auto& f : f0) in_block_before += inside(f.uv_px);
    for (const auto& f : f1) {
      auto it = p0.find(f.feature_id);
      if (it != p0.end() && inside(it->second)) ++in_block_after;
    }
    std::cout << "ransac " << ransac << ": block features " << in_block_before
              << " -> tracked " << in_block_after << ", RANSAC rejected "
              << t.last_stats().lost_ransac << "\n";
    ASSERT_GE(in_block_before, 10);
    if (ransac) {
      EXPECT_LE(in_block_after, 0.6 * kept_without);
      EXPECT_LE(t.last_stats().lost_ransac - (kept_without - in_block_after), 3)
          << "background features rejected";
    } else {
      kept_without = in_block_after;
      EXPECT_GE(in_block_after, in_block_before / 2);
    }
  }
}

struct Pose {
  double t_s;
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};

// T_G_I at time t_s (linear / slerp); false outside the ground truth.
bool Interp(const std::vector<Pose>& gt, double t_s, Eigen::Isometry3d* T) {
  if (gt.empty() || t_s < gt.front().t_s || t_s > gt.back().t_s) return false;
  auto it = std::lower_bound(gt.begin(), gt.end(), t_s,
                             [](const Pose& p, double t) { return p.t_s < t; });
  if (it == gt.begin()) ++it;
  const Pose& a = *(it - 1);
  const Pose& b = *it;
  const double s = (t_s - a.t_s) / (b.t_s - a.t_s);
  T->setIdentity();
  T->linear() = a.q.slerp(s, b.q).toRotationMatrix();
  T->translation() = (1 - s) * a.p + s * b.p;
  return true;
}

TEST(KltTracker, EurocMicroTracksSurviveAndAgreeWithGroundTruth) {
  TDVIO_SHARED_DATA_OR_RETURN(micro_dir, "euroc_v1_01_micro");
  const fs::path micro(micro_dir);
  // Frames.
  std::vector<std::pair<int64_t, std::string>> frames;
  {
    std::ifstream in(micro / "mav0" / "cam0" / "data.csv");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      const auto comma = line.find(',');
      std::string name = line.substr(comma + 1);
      while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
      frames.emplace_back(std::stoll(line.substr(0, comma)), name);
    }
  }
  ASSERT_EQ(frames.size(), 95u);
  // Ground truth (TUM: t_s tx ty tz qx qy qz qw, IMU in G) and T_I_C (= T_BS of cam0).
  std::vector<Pose> gt;
  {
    std::ifstream in(micro / "groundtruth_tum.txt");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ss(line);
      Pose p;
      double qx, qy, qz, qw;
      ss >> p.t_s >> p.p.x() >> p.p.y() >> p.p.z() >> qx >> qy >> qz >> qw;
      p.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
      gt.push_back(p);
    }
  }
  cv::FileStorage fsy((micro / "mav0" / "cam0" / "sensor.yaml").string(),
                      cv::FileStorage::READ);
  ASSERT_TRUE(fsy.isOpened());
  std::vector<double> tbs;
  fsy["T_BS"]["data"] >> tbs;
  ASSERT_EQ(tbs.size(), 16u);
  Eigen::Isometry3d T_I_C = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) T_I_C.matrix()(r, c) = tbs[4 * r + c];

  KltTracker tracker(sim::CameraSimConfig::EurocIntrinsics());
  std::map<int64_t, std::vector<std::pair<int, Eigen::Vector2d>>> tracks;  // id -> (frame, uv)
  std::vector<int> per_frame;
  int lost_ransac = 0, lost_fb = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    const cv::Mat img = cv::imread((micro / "mav0" / "cam0" / "data" / frames[i].second).string(),
                                   cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << frames[i].second;
    const auto obs = tracker.Track(img, frames[i].first);
    per_frame.push_back(static_cast<int>(obs.size()));
    lost_ransac += tracker.last_stats().lost_ransac;
    lost_fb += tracker.last_stats().lost_fb;
    for (const auto& f : obs) tracks[f.feature_id].emplace_back(static_cast<int>(i), f.uv_px);
  }
  // Track-length statistics.
  std::vector<int> lengths;
  for (const auto& [id, t] : tracks) lengths.push_back(static_cast<int>(t.size()));
  std::sort(lengths.begin(), lengths.end());
  const int median_len = lengths[lengths.size() / 2];
  const int full = static_cast<int>(std::count(lengths.begin(), lengths.end(), 95));
  const int min_feat = *std::min_element(per_frame.begin() + 1, per_frame.end());
  std::cout << "tracks: " << tracks.size() << ", median length " << median_len
            << " frames, 90th pct " << lengths[lengths.size() * 9 / 10] << ", over all 95 frames: "
            << full << ", min features per frame " << min_feat << ", lost to FB " << lost_fb
            << ", to RANSAC " << lost_ransac << "\n";
  EXPECT_GE(min_feat, 100);
  EXPECT_GE(median_len, 20);
  EXPECT_GE(full, 50);

  // Triangulate each track with >= 10 observations inside the ground truth from the GT
  // camera poses (linear, normalised coordinates) and reproject into every frame.
  const CameraModel cam(sim::CameraSimConfig::EurocIntrinsics());
  std::vector<double> errors;
  int used_tracks = 0;
  for (const auto& [id, t] : tracks) {
    std::vector<Eigen::Isometry3d> T_C_G;
    std::vector<Eigen::Vector2d> xn, uv;
    for (const auto& [fi, p] : t) {
      Eigen::Isometry3d T_G_I;
      if (!Interp(gt, NsToSeconds(frames[fi].first), &T_G_I)) continue;
      Eigen::Vector2d x;
      if (!cam.Undistort(p, &x)) continue;
      T_C_G.push_back((T_G_I * T_I_C).inverse());
      xn.push_back(x);
      uv.push_back(p);
    }
    if (xn.size() < 10) continue;
    Eigen::MatrixXd A(2 * xn.size(), 4);
    for (size_t k = 0; k < xn.size(); ++k) {
      const Eigen::Matrix<double, 3, 4> P = T_C_G[k].matrix().topRows<3>();
      A.row(2 * k) = xn[k].x() * P.row(2) - P.row(0);
      A.row(2 * k + 1) = xn[k].y() * P.row(2) - P.row(1);
    }
    const Eigen::Vector4d X = Eigen::JacobiSVD<Eigen::MatrixXd>(A, Eigen::ComputeFullV)
                                  .matrixV()
                                  .col(3);
    if (std::abs(X.w()) < 1e-12) continue;
    const Eigen::Vector3d p_G = X.head<3>() / X.w();
    bool in_front = true;
    std::vector<double> e;
    for (size_t k = 0; k < xn.size(); ++k) {
      Eigen::Vector2d proj;
      if (!cam.Project(T_C_G[k] * p_G, &proj, nullptr, 0.1)) {
        in_front = false;
        break;
      }
      e.push_back((proj - uv[k]).norm());
    }
    if (!in_front) continue;
    ++used_tracks;
    errors.insert(errors.end(), e.begin(), e.end());
  }
  ASSERT_GE(used_tracks, 50);
  std::sort(errors.begin(), errors.end());
  const double median_err = errors[errors.size() / 2];
  std::cout << "GT reprojection: " << used_tracks << " tracks, " << errors.size()
            << " observations, median " << median_err << " px, 90th pct "
            << errors[errors.size() * 9 / 10] << " px\n";
  EXPECT_LE(median_err, 1.5);
}

}  // namespace
}  // namespace tdvio
