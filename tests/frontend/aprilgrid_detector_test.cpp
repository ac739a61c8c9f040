// AprilGridDetector: synthetic Kalibr-style tags (2-bit border, squares touching the
// corners) and the three real EuRoC AprilGrid photos.
#include "tdvio/io/kalibr.h"
#include "frontend/aprilgrid_detector.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tdvio/core/error.h"
#include "camera/camera_model.h"
#include "sim/landmark_layout.h"
#include "sim/render_scene.h"
#include "sim/scenarios.h"
#include "sim/sim_config.h"
#include "sim/simulator.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;

AprilGridTarget EurocGrid() {
  AprilGridTarget g;
  g.tag_rows = 6;
  g.tag_cols = 6;
  g.tag_size_m = 0.088;
  g.tag_spacing_ratio = 0.3;
  return g;
}

// Board position of corner k of tag t (the layout documented in tdvio/io/kalibr.h).
Eigen::Vector2d BoardCorner(const AprilGridTarget& g, int tag, int k) {
  const double pitch = g.tag_size_m * (1.0 + g.tag_spacing_ratio);
  const Eigen::Vector2d o((tag % g.tag_cols) * pitch, (tag / g.tag_cols) * pitch);
  const double s = g.tag_size_m;
  const Eigen::Vector2d d[4] = {{0, 0}, {s, 0}, {s, s}, {0, s}};
  return o + d[k];
}

TEST(AprilGridDetector, BoardLayoutMatchesLandmarksCsv) {
  const fs::path csv = testing::RepoDataPath("euroc_imu_april/landmarks.csv");
  std::ifstream in(csv);
  ASSERT_TRUE(in.good()) << csv;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    for (char& c : line) {
      if (c == ',') c = ' ';
    }
    std::istringstream ss(line);
    int id;
    double x, y, z;
    ss >> id >> x >> y >> z;
    ASSERT_FALSE(ss.fail()) << line;
    const Eigen::Vector2d p = BoardCorner(EurocGrid(), id / 4, id % 4);
    EXPECT_NEAR(p.x(), x, 1e-9) << id;
    EXPECT_NEAR(p.y(), y, 1e-9) << id;
    EXPECT_EQ(z, 0.0);
    ++n;
  }
  EXPECT_EQ(n, 144);
}

// io's loader reads the same grid from the Kalibr yaml, and its CornerLandmarks() is the
// layout the detector's ids refer to.
TEST(AprilGridDetector, KalibrYamlGridHasTheDetectorsLayout) {
  const fs::path yaml = testing::RepoDataPath("euroc_imu_april/aprilgrid.yaml");
  const AprilGridTarget g = LoadAprilGrid(yaml.string());
  EXPECT_EQ(g.tag_rows, 6);
  EXPECT_EQ(g.tag_cols, 6);
  EXPECT_DOUBLE_EQ(g.tag_size_m, 0.088);
  EXPECT_DOUBLE_EQ(g.tag_spacing_ratio, 0.3);
  const auto lm = g.CornerLandmarks();
  ASSERT_EQ(lm.size(), 144u);
  for (const Landmark& l : lm) {
    const Eigen::Vector2d p = BoardCorner(EurocGrid(), static_cast<int>(l.id / 4),
                                          static_cast<int>(l.id % 4));
    EXPECT_NEAR((l.p_m.head<2>() - p).norm(), 0.0, 1e-12) << l.id;
  }
  EXPECT_NO_THROW(AprilGridDetector{g});
}

TEST(AprilGridDetector, RejectsBadGridAndOptions) {
  AprilGridTarget g = EurocGrid();
  g.tag_rows = 0;
  EXPECT_THROW(AprilGridDetector{g}, InputError);
  g = EurocGrid();
  g.tag_family = "tag16h5";
  EXPECT_THROW(AprilGridDetector{g}, InputError);
  AprilGridDetectorOptions o;
  EXPECT_EQ(o.validate(), "");
  o.square_margin_ratio = -1;
  EXPECT_NE(o.validate(), "");
  EXPECT_THROW((AprilGridDetector{EurocGrid(), o}), InputError);
  o = {};
  o.coarse_decimate = 0.5;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.outlier_threshold_px = 0;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.outlier_threshold_ratio = -0.1;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.crop_margin_tags = -1;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.track_motion_gain = -0.1;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.track_margin_px = std::nan("");
  EXPECT_NE(o.validate(), "");
  o = {};
  o.track_full_frame_period = -1;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.track_min_fraction = 1.5;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.noise_contrast_factor = -1;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.noise_contrast_max = 0;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.tag.min_white_black_diff = 0;
  EXPECT_EQ(o.validate().rfind("tag.min_white_black_diff", 0), 0u) << o.validate();
  o = {};
  o.tag.subpix_epsilon_px = 0;
  EXPECT_NE(o.validate(), "");
  AprilGridDetector det(EurocGrid());
  EXPECT_THROW(det.Detect(cv::Mat()), InputError);
}

// A Kalibr tag with its four grid squares, rendered with known corners: the corners,
// refined at the X-junctions, are within 0.1 px of the rendered ones. (A lone tag whose
// squares touch it is often not found by libapriltag, which is the problem the grid detector's
// square painting solves once a first tag is found; here the tag is detected on the same
// rendering without squares and refined on the one with squares.)
TEST(AprilGridDetector, SyntheticGridTagCornersWithinTenthPixel) {
  AprilTagDetector det(AprilGridDetectorOptions().tag);
  for (int trial = 0; trial < 4; ++trial) {
    const double ang = 0.2 + 0.7 * trial;
    const Eigen::Vector2d centre(160.4 + trial, 120.3 - trial);
    std::array<Eigen::Vector2d, 4> c;
    const double tx[4] = {-1, 1, 1, -1}, ty[4] = {1, 1, -1, -1};
    std::vector<cv::Point2f> src, dst;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d p(tx[k] * 50 + 3 * trial * (k == 2), ty[k] * 50 - 2.0 * (k == 0));
      c[k] = centre + Eigen::Rotation2D<double>(ang) * p;
      src.emplace_back(static_cast<float>(tx[k]), static_cast<float>(ty[k]));
      dst.emplace_back(static_cast<float>(c[k].x()), static_cast<float>(c[k].y()));
    }
    const cv::Mat Hcv = cv::getPerspectiveTransform(src, dst);
    Eigen::Matrix3d H;
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) H(r, k) = Hcv.at<double>(r, k);
    const int tag_id = 7 + trial;
    const cv::Mat with_squares = RenderTag36h11(tag_id, 2, H, {320, 240}, 8, 255, 0.3);
    const cv::Mat plain = RenderTag36h11(tag_id, 2, H, {320, 240}, 8, 255, 0.0);
    const auto tags = det.Detect(plain, with_squares);
    ASSERT_EQ(tags.size(), 1u) << "trial " << trial;
    EXPECT_EQ(tags[0].tag_id, tag_id);
    for (int k = 0; k < 4; ++k) {
      EXPECT_TRUE(tags[0].corner_refined[k]);
      EXPECT_LT((tags[0].corners_px[k] - c[k]).norm(), 0.1) << "trial " << trial << " k " << k;
    }
  }
}

// EuRoC's cam0 intrinsics (mav0/cam0/sensor.yaml of V1_01 and of the calibration run).
const cv::Matx33d kEurocK(458.654, 0, 367.215, 0, 457.296, 248.375, 0, 0, 1);
const std::vector<double> kEurocD = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};

// The three real EuRoC frames: >= 29 of 36 tags each; the corners (id = 4 * tag + k),
// undistorted, fit one board homography to within 1 px, which fails for a wrong corner
// order or tag id mapping.
TEST(AprilGridDetector, EurocPhotosFindAtLeast29TagsWithConsistentCorners) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "apriltag_images/euroc_aprilgrid");
  AprilGridDetector det(EurocGrid());
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".png") continue;
    ++files;
    const cv::Mat img = cv::imread(entry.path().string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty());
    const AprilGridDetection out = det.Detect(img);
    std::cout << entry.path().filename().string() << ": " << out.tags.size() << " / 36 tags, "
              << out.passes << " passes, " << out.corners.size() << " corners, "
              << out.corners_rerefined << " re-refined, " << out.corners_dropped << " dropped\n";
    EXPECT_GE(out.tags.size(), 29u) << entry.path();  // the requirement
    EXPECT_GE(out.tags.size(), 34u) << entry.path();  // regression guard (36 found today)
    // The cheap path (issue 4): one decimated pass and one painted decimated pass today.
    EXPECT_LE(out.passes, 3) << entry.path();
    EXPECT_EQ(out.corners.size() + static_cast<size_t>(out.corners_dropped), 4 * out.tags.size());
    EXPECT_GE(out.corners.size(), 140u) << entry.path();
    int refined = 0;
    for (const auto& t : out.tags)
      for (bool r : t.corner_refined) refined += r;
    EXPECT_GE(refined, static_cast<int>(out.corners.size()) * 9 / 10);
    // cam1 has other intrinsics; its distortion is similar but not the same, so the
    // homography check uses cam0's model only on cam0-like images with a looser bound.
    const bool cam1 = entry.path().filename().string().rfind("cam1", 0) == 0;
    std::vector<cv::Point2f> px, board;
    for (const auto& f : out.corners) {
      px.emplace_back(static_cast<float>(f.uv_px.x()), static_cast<float>(f.uv_px.y()));
      const Eigen::Vector2d b = BoardCorner(EurocGrid(), static_cast<int>(f.feature_id / 4),
                                            static_cast<int>(f.feature_id % 4));
      board.emplace_back(static_cast<float>(b.x()), static_cast<float>(b.y()));
    }
    std::vector<cv::Point2f> und;
    cv::undistortPoints(px, und, kEurocK, kEurocD, cv::noArray(), kEurocK);
    const cv::Mat H = cv::findHomography(board, und, 0);
    ASSERT_FALSE(H.empty());
    std::vector<cv::Point2f> proj;
    cv::perspectiveTransform(board, proj, H);
    std::vector<double> err;
    for (size_t i = 0; i < und.size(); ++i) err.push_back(cv::norm(proj[i] - und[i]));
    std::sort(err.begin(), err.end());
    const double median = err[err.size() / 2], worst = err.back();
    std::cout << "  board homography residual: median " << median << " px, max " << worst
              << " px\n";
    EXPECT_LT(median, cam1 ? 1.5 : 0.5);
    EXPECT_LT(worst, cam1 ? 4.0 : 2.0);
  }
  EXPECT_EQ(files, 3);
}

// Rendered ks-board3 frames (fixed seed; the noiseless simulation gives the exact corner
// projections): with the outlier check (defaults) no corner is more than 1 px from the
// truth and >= 90 % of the visible corners come out; without it (check_outliers and
// drop_unrefined off) the same frames give corners 2-14 px off, which is what the check
// is for.
TEST(AprilGridDetector, RenderedBoardCornersWithinOnePixelOfTruth) {
  const sim::SimulationConfig config = sim::Noiseless(sim::ScenarioConfig("ks-board3"));
  constexpr uint64_t kSeed = 3;
  const sim::SimulatedRun run = sim::Simulate(config, kSeed);
  const sim::ImageRenderer renderer = sim::MakeScenarioRenderer(config, kSeed);
  const sim::Trajectory trajectory(config.trajectory);
  const AprilGridTarget g = sim::BoardTarget(config.landmarks);
  const AprilGridDetector checked(g);
  AprilGridDetectorOptions raw_options;
  raw_options.check_outliers = false;
  raw_options.drop_unrefined = false;
  const AprilGridDetector raw(g, raw_options);
  size_t n_visible = 0, n_checked = 0, n_raw = 0, off_checked = 0, off_raw = 0;
  std::vector<double> err;
  for (size_t k = 0; k < run.dataset.frames.size(); k += 3) {
    const cv::Mat image = sim::RenderFrame(renderer, trajectory, config, kSeed, k);
    std::map<int64_t, Eigen::Vector2d> truth;
    for (const FeatureObservation& f : run.dataset.frames[k].features) truth[f.feature_id] = f.uv_px;
    n_visible += truth.size();
    for (const AprilGridDetector* det : {&checked, &raw}) {
      const AprilGridDetection out = det->Detect(image);
      for (const FeatureObservation& c : out.corners) {
        const auto it = truth.find(c.feature_id);
        const double e = it == truth.end() ? 1e9 : (c.uv_px - it->second).norm();
        if (det == &checked) {
          ++n_checked;
          off_checked += e > 1.0;
          err.push_back(e);
        } else {
          ++n_raw;
          off_raw += e > 1.0;
        }
      }
    }
  }
  std::sort(err.begin(), err.end());
  std::cout << "ks-board3: " << n_visible << " visible corners; checked: " << n_checked
            << " found, " << off_checked << " > 1 px, median " << err[err.size() / 2]
            << " px; unchecked: " << n_raw << " found, " << off_raw << " > 1 px\n";
  EXPECT_EQ(off_checked, 0u);
  EXPECT_GE(n_checked, n_visible * 9 / 10);
  EXPECT_LT(err[err.size() / 2], 0.1);
  EXPECT_GT(off_raw, 0u);
}

// Boards rendered unlike the project's defaults (issue #15): dim, low-contrast paper (black
// 60, white 150 on a dark background), a textured wall behind the board (clutter), both.
// Every variant keeps >= 90 % of the visible corners, none more than 1 px from the truth.
// (Before the squares were painted with the paper's own white, the dim board lost more than
// half of its corners: libapriltag's tile threshold between a 255 square and the dim paper
// turned the paper black.)
struct RenderVariant {
  const char* name;
  double black_gray, white_gray, background_gray, backdrop_m;
};
void PrintTo(const RenderVariant& v, std::ostream* os) { *os << v.name; }
class AprilGridRenderVariants : public ::testing::TestWithParam<RenderVariant> {};

TEST_P(AprilGridRenderVariants, KeepNinetyPercentOfTheCornersWithinOnePixel) {
  const RenderVariant v = GetParam();
  const sim::SimulationConfig config = sim::Noiseless(sim::ScenarioConfig("ks-board3"));
  constexpr uint64_t kSeed = 5;
  const sim::SimulatedRun run = sim::Simulate(config, kSeed);
  sim::SceneRenderOptions ro;
  ro.image.noise_sigma_gray = 3.0;
  ro.image.blur_sigma_px = 0.5;
  ro.image.background_gray = v.background_gray;
  ro.board_texture.black_gray = v.black_gray;
  ro.board_texture.white_gray = v.white_gray;
  ro.board_backdrop_m = v.backdrop_m;
  const sim::ImageRenderer renderer = sim::MakeScenarioRenderer(config, kSeed, ro);
  const sim::Trajectory trajectory(config.trajectory);
  const AprilGridDetector det(sim::BoardTarget(config.landmarks));
  size_t n_visible = 0, n_found = 0, n_off = 0;
  AprilGridTrack track;
  for (size_t k = 0; k < run.dataset.frames.size(); k += 3) {
    const cv::Mat image = sim::RenderFrame(renderer, trajectory, config, kSeed, k, ro);
    std::map<int64_t, Eigen::Vector2d> truth;
    for (const FeatureObservation& f : run.dataset.frames[k].features) truth[f.feature_id] = f.uv_px;
    n_visible += truth.size();
    const AprilGridDetection out = det.Track(image, &track);
    for (const FeatureObservation& c : out.corners) {
      const auto it = truth.find(c.feature_id);
      ++n_found;
      n_off += it == truth.end() || (c.uv_px - it->second).norm() > 1.0;
    }
  }
  std::cout << v.name << ": " << n_visible << " visible corners, " << n_found << " found, "
            << n_off << " > 1 px\n";
  EXPECT_GE(n_found, n_visible * 9 / 10);
  EXPECT_EQ(n_off, 0u);
}

// The corners of `b` whose id `a` has too, and of those the ones within tol_px of a's.
struct CornerAgreement {
  size_t common = 0, close = 0;
};
CornerAgreement CompareCorners(const AprilGridDetection& a, const AprilGridDetection& b,
                               double tol_px) {
  std::map<int64_t, Eigen::Vector2d> uv;
  for (const FeatureObservation& c : a.corners) uv[c.feature_id] = c.uv_px;
  CornerAgreement out;
  for (const FeatureObservation& c : b.corners) {
    const auto it = uv.find(c.feature_id);
    if (it == uv.end()) continue;
    ++out.common;
    out.close += (c.uv_px - it->second).norm() <= tol_px;
  }
  return out;
}

// Issue 15's speed-ups against the detector before them (libapriltag's min_white_black_diff
// 5 in every pass, the edge fit before cornerSubPix, cornerSubPix to 0.001 px), on noisy
// boards (noise 2 and 6 grey levels; at 6 the adaptive threshold is 40): the same corners
// found to 1 %, and nearly all of them within 0.02 px of the old position.
TEST(AprilGridDetector, SpeedSettingsKeepTheCornersOfTheSlowerDetector) {
  const sim::SimulationConfig config = sim::ScenarioConfig("ks-board3");
  constexpr uint64_t kSeed = 3;
  const sim::SimulatedRun run = sim::Simulate(config, kSeed);
  const AprilGridTarget g = sim::BoardTarget(config.landmarks);
  const AprilGridDetector fast(g);
  AprilGridDetectorOptions slow_options;
  slow_options.noise_contrast_factor = 0.0;
  slow_options.tag.edge_refine = true;
  slow_options.tag.subpix_epsilon_px = 1e-3;
  const AprilGridDetector slow(g, slow_options);
  for (const double noise : {2.0, 6.0}) {
    sim::SceneRenderOptions ro;
    ro.image.noise_sigma_gray = noise;
    const sim::ImageRenderer renderer = sim::MakeScenarioRenderer(config, kSeed, ro);
    const sim::Trajectory trajectory(config.trajectory);
    size_t n_fast = 0, n_slow = 0, n_common = 0, n_close = 0;
    for (size_t k = 0; k < run.dataset.frames.size(); k += 6) {
      const cv::Mat image = sim::RenderFrame(renderer, trajectory, config, kSeed, k, ro);
      const AprilGridDetection a = fast.Detect(image), b = slow.Detect(image);
      n_fast += a.corners.size();
      n_slow += b.corners.size();
      const CornerAgreement agree = CompareCorners(b, a, 0.02);
      n_common += agree.common;
      n_close += agree.close;
    }
    std::cout << "noise " << noise << ": corners " << n_fast << " (before: " << n_slow << "), "
              << n_common << " common, " << n_close << " within 0.02 px\n";
    EXPECT_GT(n_slow, 2000u);
    EXPECT_NEAR(static_cast<double>(n_fast), static_cast<double>(n_slow), 0.01 * n_slow);
    EXPECT_GE(n_common, n_slow * 99 / 100);
    EXPECT_GE(n_close, n_common * 98 / 100);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Boards, AprilGridRenderVariants,
    ::testing::Values(RenderVariant{"dim", 60, 150, 70, 0}, RenderVariant{"backdrop", 20, 235, 100, 0.6},
                      RenderVariant{"dim_backdrop", 60, 150, 70, 0.6}),
    [](const ::testing::TestParamInfo<RenderVariant>& i) { return std::string(i.param.name); });

// Largest corner distance between two detections; -1 when the corner ids differ.
double MaxCornerDifference(const AprilGridDetection& a, const AprilGridDetection& b) {
  if (a.corners.size() != b.corners.size()) return -1;
  double worst = 0;
  for (size_t i = 0; i < a.corners.size(); ++i) {
    if (a.corners[i].feature_id != b.corners[i].feature_id) return -1;
    worst = std::max(worst, (a.corners[i].uv_px - b.corners[i].uv_px).norm());
  }
  return worst;
}

struct RenderedSequence {
  AprilGridTarget grid;
  std::vector<cv::Mat> images;
};

// Consecutive rendered ks-board3 frames [first, first + count) (seed 3): noiseless with the
// default background, or with `ro` (e.g. a textured wall behind the board, pixel noise).
RenderedSequence RenderKsBoard3(size_t first, size_t count,
                                const sim::SceneRenderOptions* ro = nullptr) {
  const sim::SimulationConfig config = sim::Noiseless(sim::ScenarioConfig("ks-board3"));
  constexpr uint64_t kSeed = 3;
  const sim::SimulatedRun run = sim::Simulate(config, kSeed);
  const sim::SceneRenderOptions options = ro != nullptr ? *ro : sim::SceneRenderOptions{};
  const sim::ImageRenderer renderer = sim::MakeScenarioRenderer(config, kSeed, options);
  const sim::Trajectory trajectory(config.trajectory);
  RenderedSequence seq;
  seq.grid = sim::BoardTarget(config.landmarks);
  for (size_t k = first; k < std::min(first + count, run.dataset.frames.size()); ++k)
    seq.images.push_back(sim::RenderFrame(renderer, trajectory, config, kSeed, k, options));
  return seq;
}

sim::SceneRenderOptions TexturedWall() {
  sim::SceneRenderOptions ro;
  ro.image.noise_sigma_gray = 3.0;
  ro.image.blur_sigma_px = 0.5;
  ro.board_backdrop_m = 0.6;
  return ro;
}

// The region of interest over every frame of the rendered ks-board3 sequence (20 Hz, the
// board seen from many angles, partly outside the image), on the default background and
// with a textured wall behind the board: each frame, detected through Track, gives the
// same corner ids as the whole-image detection and the same positions to 0.02 px, not
// 1e-6 px: libapriltag computes in float in the crop's own coordinates, so a quad's corners
// come out ~3e-5 px apart (float rounding at a few hundred px) and cornerSubPix, started
// there, stops anywhere within its 0.01 px step (tag.subpix_epsilon_px); the tolerance is
// twice that. The crop is used on most frames, almost never falls back, and a whole-image
// first pass runs at least every track_full_frame_period frames.
TEST(AprilGridDetector, RegionOfInterestGivesWholeImageCornersOnRenderedSequences) {
  const sim::SceneRenderOptions wall = TexturedWall();
  for (const sim::SceneRenderOptions* ro : {static_cast<const sim::SceneRenderOptions*>(nullptr),
                                            &wall}) {
    const RenderedSequence seq = RenderKsBoard3(0, 1000, ro);
    ASSERT_GT(seq.images.size(), 100u);
    const AprilGridDetector det(seq.grid);
    const int period = det.options().track_full_frame_period;
    ASSERT_GT(period, 1);
    AprilGridTrack track;
    int cropped = 0, fell_back = 0, identical = 0, in_a_row = 0;
    double worst = 0, area = 0;
    size_t corners = 0;
    for (size_t k = 0; k < seq.images.size(); ++k) {
      const AprilGridDetection whole = det.Detect(seq.images[k]);
      const AprilGridDetection tracked = det.Track(seq.images[k], &track);
      // Never on the first two frames (no motion known yet).
      if (k < 2) EXPECT_FALSE(tracked.hint_used) << "frame " << k;
      const bool crop_only = tracked.hint_used && !tracked.hint_fell_back;
      in_a_row = crop_only ? in_a_row + 1 : 0;
      EXPECT_LT(in_a_row, period) << "frame " << k;
      EXPECT_EQ(track.cropped_frames, in_a_row) << "frame " << k;
      cropped += tracked.hint_used;
      fell_back += tracked.hint_fell_back;
      if (tracked.hint_used) {
        EXPECT_FALSE(tracked.first_pass_roi.empty());
        area += static_cast<double>(tracked.first_pass_roi.area()) /
                static_cast<double>(seq.images[k].total());
      }
      const double d = MaxCornerDifference(whole, tracked);
      EXPECT_GE(d, 0.0) << "frame " << k << ": corner ids differ (" << whole.corners.size()
                        << " whole image, " << tracked.corners.size() << " tracked)";
      EXPECT_LE(d, 0.02) << "frame " << k;
      identical += d == 0.0;
      worst = std::max(worst, d);
      corners += tracked.corners.size();
    }
    const int n = static_cast<int>(seq.images.size());
    std::cout << (ro ? "textured wall" : "default background") << ": " << n << " frames, "
              << corners << " corners, cropped " << cropped << " (mean area "
              << area / std::max(cropped, 1) << " of the image), fell back " << fell_back
              << ", identical to the whole image on " << identical << " frames, max difference "
              << worst << " px\n";
    // Frames 0 and 1 and every period-th one are whole-image passes by the policy.
    EXPECT_GE(cropped, (n - 2) * (period - 1) / period - 2);
    EXPECT_LE(fell_back, cropped / 10);
  }
}

// The board leaves the view and comes back: the frames of the sequence shifted sideways
// step by step until no tag is left in the image, two empty frames, and back. Every frame
// gives the whole-image detection's corners; once a frame has no board the next one is a
// whole-image pass (nothing to crop to), and on re-entry the crop resumes only after two
// frames with the board (the motion must be known again).
TEST(AprilGridDetector, RegionOfInterestFallsBackWhenTheBoardLeavesAndReenters) {
  const RenderedSequence seq = RenderKsBoard3(30, 1);
  ASSERT_EQ(seq.images.size(), 1u);
  const cv::Mat& base = seq.images[0];
  const AprilGridDetector det(seq.grid);
  ASSERT_GE(det.Detect(base).tags.size(), 20u);
  std::vector<int> shifts;
  for (int s = 0; s <= 800; s += 40) shifts.push_back(s);    // leaves to the right
  shifts.push_back(800);                                     // ... stays out
  for (int s = 800; s >= -40; s -= 40) shifts.push_back(s);  // comes back
  AprilGridTrack track;
  bool left = false, reentered = false;
  int frames_with_board = 0;
  for (size_t i = 0; i < shifts.size(); ++i) {
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, shifts[i], 0, 1, 0);
    cv::Mat image;
    cv::warpAffine(base, image, m, base.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT,
                   cv::Scalar(100));
    const AprilGridDetection whole = det.Detect(image);
    const AprilGridDetection tracked = det.Track(image, &track);
    EXPECT_EQ(tracked.tags.size(), whole.tags.size()) << "shift " << shifts[i];
    const double d = MaxCornerDifference(whole, tracked);
    EXPECT_GE(d, 0.0) << "shift " << shifts[i];
    EXPECT_LE(d, 0.02) << "shift " << shifts[i];
    // Consecutive frames with the board before this one: a crop needs two.
    const int run_before = frames_with_board;
    if (run_before < 2) EXPECT_FALSE(tracked.hint_used) << "shift " << shifts[i];
    const bool found = !tracked.tags.empty();
    frames_with_board = found ? frames_with_board + 1 : 0;
    if (!found) left = true;
    if (left && found) reentered = true;
    if (reentered && run_before == 2) EXPECT_TRUE(tracked.hint_used) << "shift " << shifts[i];
  }
  EXPECT_TRUE(left);
  EXPECT_TRUE(reentered);
  EXPECT_GE(frames_with_board, 5);
}

// A jump: the history is from far away in the sequence (frames skipped and not reset) or
// its board sits where the current board is not. When the crop finds fewer than half of
// the previous tags (always in the second case), the whole-image pass runs and the result
// is the whole-image one; otherwise the corners found are the whole image's.
TEST(AprilGridDetector, RegionOfInterestFallsBackAfterAJump) {
  const RenderedSequence seq = RenderKsBoard3(0, 1000);
  ASSERT_GT(seq.images.size(), 100u);
  const AprilGridDetector det(seq.grid);
  int fell_back = 0;
  for (size_t k = 0; k + 60 < seq.images.size(); k += 20) {
    const AprilGridDetection single = det.Detect(seq.images[k]);
    ASSERT_GE(single.tags.size(), 4u) << "frame " << k;
    // Real skip: the detection 3 s later as the history, motion at rest.
    AprilGridTrack skipped_track;
    skipped_track.previous = det.Detect(seq.images[k + 60]);
    skipped_track.motion_px = 0.0;
    const AprilGridDetection skipped = det.Track(seq.images[k], &skipped_track);
    EXPECT_TRUE(skipped.hint_used);
    fell_back += skipped.hint_fell_back;
    if (skipped.hint_fell_back) {
      EXPECT_EQ(MaxCornerDifference(single, skipped), 0.0) << "frame " << k;
    } else {
      // The crop found enough tags: a tag the crop misses and the painted passes do not
      // free can be lost until the next whole-image pass; the corners found agree.
      EXPECT_GE(skipped.corners.size(), single.corners.size() * 9 / 10) << "frame " << k;
      const CornerAgreement agree = CompareCorners(single, skipped, 0.02);
      EXPECT_EQ(agree.common, skipped.corners.size()) << "frame " << k;
      EXPECT_EQ(agree.close, agree.common) << "frame " << k;
    }
    // Synthetic jump: the board's tags squeezed into an 8 px box in the image corner
    // farthest from the current board (no tag fits in the crop), all tags kept.
    double cx = 0, cy = 0;
    for (const auto& c : single.corners) {
      cx += c.uv_px.x() / static_cast<double>(single.corners.size());
      cy += c.uv_px.y() / static_cast<double>(single.corners.size());
    }
    const Eigen::Vector2d origin(cx < seq.images[k].cols / 2 ? seq.images[k].cols - 40 : 0,
                                 cy < seq.images[k].rows / 2 ? seq.images[k].rows - 40 : 0);
    AprilGridTrack moved;
    moved.previous = single;
    moved.motion_px = 0.0;
    for (auto& t : moved.previous.tags)
      for (int i = 0; i < 4; ++i)
        t.corners_px[i] = origin + Eigen::Vector2d(i == 1 || i == 2 ? 8 : 0, i >= 2 ? 8 : 0);
    const AprilGridDetection jumped = det.Track(seq.images[k], &moved);
    EXPECT_TRUE(jumped.hint_used) << "frame " << k;
    EXPECT_TRUE(jumped.hint_fell_back) << "frame " << k;
    EXPECT_EQ(MaxCornerDifference(single, jumped), 0.0) << "frame " << k;
    EXPECT_EQ(jumped.passes, single.passes + 1) << "frame " << k;
    EXPECT_EQ(moved.cropped_frames, 0);  // the fallback was a whole-image pass
  }
  std::cout << "skips of 60 frames: " << fell_back << " fell back\n";
  // No history: exactly the whole-image path, and the track now holds this frame.
  AprilGridTrack none;
  const AprilGridDetection a = det.Track(seq.images[0], &none);
  EXPECT_FALSE(a.hint_used);
  EXPECT_EQ(MaxCornerDifference(a, det.Detect(seq.images[0])), 0.0);
  EXPECT_EQ(MaxCornerDifference(none.previous, a), 0.0);
  EXPECT_LT(none.motion_px, 0.0);
}

// Bad input to the stateful path: an empty image, a colour or 16-bit image, or no track
// state throw InputError; the track is left as it was, and the next good frame continues
// from it (cropped, with the result of the whole-image detection).
TEST(AprilGridDetector, RegionOfInterestRejectsBadImagesAndKeepsTheTrack) {
  const RenderedSequence seq = RenderKsBoard3(40, 4);
  ASSERT_EQ(seq.images.size(), 4u);
  const AprilGridDetector det(seq.grid);
  AprilGridTrack track;
  for (size_t k = 0; k < 3; ++k) det.Track(seq.images[k], &track);
  ASSERT_GE(track.motion_px, 0.0);
  const AprilGridTrack before = track;
  cv::Mat colour, wide;
  cv::cvtColor(seq.images[3], colour, cv::COLOR_GRAY2BGR);
  seq.images[3].convertTo(wide, CV_16U);
  for (const cv::Mat* bad : {&colour, &wide}) {
    EXPECT_THROW(det.Track(*bad, &track), InputError);
    EXPECT_EQ(MaxCornerDifference(track.previous, before.previous), 0.0);
    EXPECT_EQ(track.motion_px, before.motion_px);
    EXPECT_EQ(track.cropped_frames, before.cropped_frames);
  }
  EXPECT_THROW(det.Track(cv::Mat(), &track), InputError);
  EXPECT_THROW(det.Track(seq.images[3], nullptr), InputError);
  EXPECT_THROW(det.Detect(colour), InputError);
  EXPECT_EQ(track.cropped_frames, before.cropped_frames);
  const AprilGridDetection next = det.Track(seq.images[3], &track);
  EXPECT_TRUE(next.hint_used);
  EXPECT_LE(MaxCornerDifference(next, det.Detect(seq.images[3])), 0.02);
  EXPECT_GE(MaxCornerDifference(next, det.Detect(seq.images[3])), 0.0);
}

}  // namespace
}  // namespace tdvio
