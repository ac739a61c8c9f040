#include "pipeline/image_frontend.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/landmark_layout.h"
#include "sim/render_scene.h"
#include "sim/scenarios.h"
#include "sim/sim_config.h"
#include "sim/simulator.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

CameraIntrinsics Intrinsics(int w, int h) {
  CameraIntrinsics c;
  c.fu_px = c.fv_px = 400;
  c.cu_px = w / 2.0;
  c.cv_px = h / 2.0;
  c.width_px = w;
  c.height_px = h;
  return c;
}

std::string TempDir() {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tdvio_image_frontend_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir.string();
}

cv::Mat Texture(int w, int h) {
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(128));
  sim::SimRng rng = testing::TestRng(3);
  for (int i = 0; i < 200; ++i) {
    // One draw per statement: the order of function arguments is unspecified.
    const int x = static_cast<int>(rng.Index(w - 20)), y = static_cast<int>(rng.Index(h - 20));
    const int rw = 6 + static_cast<int>(rng.Index(14)), rh = 6 + static_cast<int>(rng.Index(14));
    const bool dark = rng.Index(2) == 1;
    cv::rectangle(img, cv::Rect(x, y, rw, rh), cv::Scalar(dark ? 20 : 235), cv::FILLED);
  }
  return img;
}

TEST(ImageFrontend, BadImagesAreCountedSkipsWithTheReason) {
  const std::string dir = TempDir();
  ImageFrontend fe(Intrinsics(320, 240), KltTrackerOptions{});
  std::string why;

  CameraFrame missing;
  missing.t_ns = 1;
  EXPECT_FALSE(fe.Process(&missing, &why));
  EXPECT_NE(why.find("missing"), std::string::npos);

  CameraFrame garbage;
  garbage.t_ns = 2;
  garbage.image_path = dir + "/garbage.png";
  std::ofstream(garbage.image_path) << "not a png";
  EXPECT_FALSE(fe.Process(&garbage, &why));
  EXPECT_NE(why.find("unreadable"), std::string::npos);

  CameraFrame wrong;
  wrong.t_ns = 3;
  wrong.image_path = dir + "/wrong.png";
  cv::imwrite(wrong.image_path, Texture(640, 480));
  EXPECT_FALSE(fe.Process(&wrong, &why));
  EXPECT_NE(why.find("640x480"), std::string::npos) << why;

  EXPECT_EQ(fe.counters().images_missing, 1);
  EXPECT_EQ(fe.counters().images_unreadable, 1);
  EXPECT_EQ(fe.counters().images_wrong_size, 1);
  EXPECT_EQ(fe.counters().images_processed, 0);
  std::filesystem::remove_all(dir);
}

TEST(ImageFrontend, KltTracksFeaturesAcrossShiftedImages) {
  const std::string dir = TempDir();
  const cv::Mat base = Texture(340, 240);
  ImageFrontend fe(Intrinsics(320, 240), KltTrackerOptions{});
  std::vector<FeatureObservation> prev;
  for (int k = 0; k < 3; ++k) {
    CameraFrame f;
    f.t_ns = 1000 + k;
    f.image_path = dir + "/f" + std::to_string(k) + ".png";
    cv::imwrite(f.image_path, base(cv::Rect(2 * k, 0, 320, 240)).clone());
    std::string why;
    ASSERT_TRUE(fe.Process(&f, &why)) << why;
    ASSERT_GT(f.features.size(), 20u);
    if (k > 0) {
      // Features seen in both frames moved by -2 px in u (the crop moved by +2 px).
      int matched = 0;
      for (const auto& a : f.features) {
        for (const auto& b : prev) {
          if (a.feature_id != b.feature_id) continue;
          EXPECT_NEAR(a.uv_px.x() - b.uv_px.x(), -2.0, 0.1);
          EXPECT_NEAR(a.uv_px.y() - b.uv_px.y(), 0.0, 0.1);
          ++matched;
        }
      }
      EXPECT_GT(matched, 20);
    }
    prev = f.features;
  }
  EXPECT_EQ(fe.counters().images_processed, 3);
  std::filesystem::remove_all(dir);
}

// AprilGrid mode over rendered ks-board3 PNGs (seed 3): the front end detects through its
// own AprilGridTrack (the cropped frames counted), gives the corners of the single-image
// detection of each file, and forgets the history after a missing frame.
TEST(ImageFrontend, AprilGridUsesThePreviousFrameAndResetsAfterASkip) {
  const sim::SimulationConfig config = sim::Noiseless(sim::ScenarioConfig("ks-board3"));
  constexpr uint64_t kSeed = 3;
  const sim::SimulatedRun run = sim::Simulate(config, kSeed);
  const sim::ImageRenderer renderer = sim::MakeScenarioRenderer(config, kSeed);
  const sim::Trajectory trajectory(config.trajectory);
  const AprilGridTarget grid = sim::BoardTarget(config.landmarks);
  const std::string dir = TempDir();
  ImageFrontend fe(config.camera.intrinsics, grid);
  const AprilGridDetector single(grid);
  // Frames 20..27; the file of frame 24 is missing.
  for (size_t k = 20; k < 28; ++k) {
    CameraFrame f;
    f.t_ns = run.dataset.frames[k].t_ns;
    std::string why;
    if (k == 24) {
      EXPECT_FALSE(fe.Process(&f, &why));
      EXPECT_EQ(fe.counters().grid_hint_used, 2);
      continue;
    }
    f.image_path = dir + "/f" + std::to_string(k) + ".png";
    ASSERT_TRUE(cv::imwrite(f.image_path, sim::RenderFrame(renderer, trajectory, config, kSeed, k)));
    ASSERT_TRUE(fe.Process(&f, &why)) << why;
    const AprilGridDetection ref =
        single.Detect(cv::imread(f.image_path, cv::IMREAD_GRAYSCALE));
    ASSERT_GT(ref.corners.size(), 20u) << "frame " << k;
    ASSERT_EQ(f.features.size(), ref.corners.size()) << "frame " << k;
    for (size_t i = 0; i < ref.corners.size(); ++i) {
      EXPECT_EQ(f.features[i].feature_id, ref.corners[i].feature_id);
      EXPECT_LT((f.features[i].uv_px - ref.corners[i].uv_px).norm(), 0.05) << "frame " << k;
    }
    // A crop on every frame but the first two of each run (the motion between two
    // detections must be known): 22, 23, then 27.
    const int64_t expected_hints = k < 24 ? std::max<int64_t>(0, static_cast<int64_t>(k) - 21)
                                           : 2 + std::max<int64_t>(0, static_cast<int64_t>(k) - 26);
    EXPECT_EQ(fe.counters().grid_hint_used, expected_hints) << "frame " << k;
  }
  EXPECT_EQ(fe.counters().images_processed, 7);
  EXPECT_EQ(fe.counters().images_missing, 1);
  EXPECT_GT(fe.counters().read_s, 0.0);
  EXPECT_LE(fe.counters().read_s, fe.counters().wall_s);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace tdvio
