// Rendered images (image_renderer.h, render_textures.h, render_scene.h): board corners found
// by the frontend's AprilGridDetector on rendered ks-board1 frames agree with the simulator's
// exact projections; KLT tracks on rendered lm-room walls move as the true 3D points behind
// them do; rendering is deterministic in the seed; bad input is refused.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tdvio/core/error.h"
#include "camera/camera_model.h"
#include "frontend/aprilgrid_detector.h"
#include "frontend/klt_tracker.h"
#include "sim/image_renderer.h"
#include "sim/landmark_layout.h"
#include "sim/render_scene.h"
#include "sim/render_textures.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace sim {
namespace {

constexpr uint64_t kSeed = 7;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::min<double>(v.size() - 1, q * (v.size() - 1) + 0.5))];
}

std::map<int64_t, Eigen::Vector2d> ById(const std::vector<FeatureObservation>& obs) {
  std::map<int64_t, Eigen::Vector2d> out;
  for (const FeatureObservation& o : obs) out[o.feature_id] = o.uv_px;
  return out;
}

// Noiseless observations are the exact projections at the true capture time; the images
// carry their own (default) noise of 2 gray levels.
TEST(ImageRendererTest, BoardCornersDetectedAtTrueProjections) {
  const SimulationConfig config = Noiseless(ScenarioConfig("ks-board1"));
  const SimulatedRun run = Simulate(config, kSeed);
  const ImageRenderer renderer = MakeScenarioRenderer(config, kSeed);
  const Trajectory trajectory(config.trajectory);
  const AprilGridDetector detector(BoardTarget(config.landmarks));
  const CameraModel camera(config.camera.intrinsics);

  std::vector<double> err, err_wrong_time, err_subpix;
  size_t n_truth = 0, n_detected = 0;
  for (size_t k = 0; k < run.dataset.frames.size(); k += 6) {
    const cv::Mat image = RenderFrame(renderer, trajectory, config, kSeed, k);
    ASSERT_EQ(image.type(), CV_8UC1);
    ASSERT_EQ(image.cols, config.camera.intrinsics.width_px);
    const std::map<int64_t, Eigen::Vector2d> truth = ById(run.dataset.frames[k].features);
    n_truth += truth.size();
    const AprilGridDetection det = detector.Detect(image);
    // cornerSubPix started 0.64 px off every true corner at least 8 px inside the image.
    std::vector<cv::Point2f> pts;
    std::vector<Eigen::Vector2d> pts_truth;
    for (const auto& kv : truth) {
      if (!camera.InImage(kv.second, 8.0)) continue;
      pts.emplace_back(static_cast<float>(kv.second.x() + 0.5), static_cast<float>(kv.second.y() - 0.4));
      pts_truth.push_back(kv.second);
    }
    cv::cornerSubPix(image, pts, cv::Size(3, 3), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3));
    for (size_t i = 0; i < pts.size(); ++i) {
      err_subpix.push_back((Eigen::Vector2d(pts[i].x, pts[i].y) - pts_truth[i]).norm());
    }
    // Projections of the corners at the stamp minus td (the wrong sign of td): the rendered
    // image must not match them.
    const double t_stamp_s = 1e-9 * static_cast<double>(run.dataset.frames[k].t_ns - config.t0_ns);
    const double t_wrong_s = t_stamp_s - run.truth.frame_td_s[k];
    Eigen::Isometry3d T_C_I = Eigen::Isometry3d::Identity();
    T_C_I.linear() = config.camera.q_C_I.toRotationMatrix();
    T_C_I.translation() = config.camera.p_C_I;
    const Eigen::Isometry3d T_C_B =
        (trajectory.Evaluate(t_wrong_s).T_G_I() * T_C_I.inverse()).inverse() * run.truth.T_G_B;
    for (const FeatureObservation& c : det.corners) {
      const auto it = truth.find(c.feature_id);
      ASSERT_NE(it, truth.end()) << "detected corner " << c.feature_id << " is not visible";
      ++n_detected;
      err.push_back((c.uv_px - it->second).norm());
      Eigen::Vector2d uv_wrong;
      const Landmark& lm = run.dataset.landmarks[static_cast<size_t>(c.feature_id)];
      ASSERT_EQ(lm.id, c.feature_id);
      if (camera.Project(T_C_B * lm.p_m, &uv_wrong)) {
        err_wrong_time.push_back((c.uv_px - uv_wrong).norm());
      }
    }
  }
  const double max_subpix = *std::max_element(err_subpix.begin(), err_subpix.end());
  double mean_subpix = 0;
  for (double e : err_subpix) mean_subpix += e / err_subpix.size();
  const size_t n_outliers =
      static_cast<size_t>(std::count_if(err.begin(), err.end(), [](double e) { return e > 0.3; }));
  std::printf("board: cornerSubPix at %zu true corners: error mean %.3f, max %.3f px\n"
              "board: AprilGridDetector found %zu of %zu visible corners; error median %.3f, "
              "p95 %.3f, max %.2f px, %zu above 0.3 px; vs projections at stamp - td: median "
              "%.2f px\n",
              err_subpix.size(), mean_subpix, max_subpix, n_detected, n_truth,
              Percentile(err, 0.5), Percentile(err, 0.95), Percentile(err, 1.0), n_outliers,
              Percentile(err_wrong_time, 0.5));
  // The rendered corners are where the projections are.
  EXPECT_GT(err_subpix.size(), n_truth * 9 / 10);
  EXPECT_LT(max_subpix, 0.3);
  EXPECT_LT(mean_subpix, 0.1);
  // The detector finds most corners there, all sub-pixel (its local-homography check drops
  // or re-refines the unrefined corners that used to be 2-9 px off: 0 above 0.3 px here,
  // max 0.22 px).
  EXPECT_GT(n_detected, n_truth * 9 / 10);
  EXPECT_LT(Percentile(err, 0.5), 0.1);
  EXPECT_LT(Percentile(err, 0.95), 0.3);
  EXPECT_LE(n_outliers, n_detected / 200);
  EXPECT_LT(Percentile(err, 1.0), 1.0);
  EXPECT_GT(Percentile(err_wrong_time, 0.5), 1.0);
}

// The first ray-box hit from inside the room (the room's planes are all textured).
bool HitRoom(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const LandmarkConfig& lm,
             Eigen::Vector3d* hit) {
  double best = 1e300;
  for (int axis = 0; axis < 3; ++axis) {
    for (const double wall : {lm.room_min_m(axis), lm.room_max_m(axis)}) {
      if (std::abs(d(axis)) < 1e-12) continue;
      const double t = (wall - o(axis)) / d(axis);
      if (t > 0 && t < best) best = t;
    }
  }
  if (best >= 1e300) return false;
  *hit = o + best * d;
  return true;
}

TEST(ImageRendererTest, KltTracksOnWallsFollowTheTrueGeometry) {
  const SimulationConfig config = Noiseless(ScenarioConfig("lm-room"));
  const ImageRenderer renderer = MakeScenarioRenderer(config, kSeed);
  const Trajectory trajectory(config.trajectory);
  const CameraModel camera(config.camera.intrinsics);
  KltTracker tracker(config.camera.intrinsics);
  std::vector<double> reproj, epipolar;
  std::map<int64_t, Eigen::Vector2d> prev;
  Eigen::Isometry3d T_G_Cprev = Eigen::Isometry3d::Identity();
  const size_t n_frames = 12;
  for (size_t k = 0; k < n_frames; ++k) {
    const cv::Mat image = RenderFrame(renderer, trajectory, config, kSeed, k);
    const std::map<int64_t, Eigen::Vector2d> cur =
        ById(tracker.Track(image, config.t0_ns + static_cast<int64_t>(k) * 50000000));
    const Eigen::Isometry3d T_G_C = FrameCameraPose(trajectory, config, k);
    if (k > 0) {
      const Eigen::Isometry3d T_C_Cprev = T_G_C.inverse() * T_G_Cprev;
      const Eigen::Matrix3d R = T_C_Cprev.linear();
      const Eigen::Vector3d t = T_C_Cprev.translation();
      Eigen::Matrix3d tx;
      tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
      const Eigen::Matrix3d E = tx * R;  // x_cur^T E x_prev = 0
      for (const auto& kv : cur) {
        const auto it = prev.find(kv.first);
        if (it == prev.end()) continue;
        Eigen::Vector2d xp, xc;
        ASSERT_TRUE(camera.Undistort(it->second, &xp));
        ASSERT_TRUE(camera.Undistort(kv.second, &xc));
        // The 3D point behind the previous observation, projected into this frame.
        Eigen::Vector3d X;
        const Eigen::Vector3d d_G = T_G_Cprev.linear() * Eigen::Vector3d(xp.x(), xp.y(), 1.0);
        ASSERT_TRUE(HitRoom(T_G_Cprev.translation(), d_G, config.landmarks, &X));
        Eigen::Vector2d uv;
        ASSERT_TRUE(camera.Project(T_G_C.inverse() * X, &uv));
        reproj.push_back((uv - kv.second).norm());
        // Epipolar distance in (pinhole) pixels of the current frame.
        const Eigen::Vector3d line = E * Eigen::Vector3d(xp.x(), xp.y(), 1.0);
        const double dist = std::abs(line.dot(Eigen::Vector3d(xc.x(), xc.y(), 1.0))) /
                            line.head<2>().norm();
        epipolar.push_back(dist * config.camera.intrinsics.fu_px);
      }
    }
    prev = cur;
    T_G_Cprev = T_G_C;
  }
  std::printf("walls: %zu frame-to-frame tracks; reprojection via the true walls median %.3f, "
              "p90 %.3f px; epipolar median %.3f, p90 %.3f px\n",
              reproj.size(), Percentile(reproj, 0.5), Percentile(reproj, 0.9),
              Percentile(epipolar, 0.5), Percentile(epipolar, 0.9));
  ASSERT_GT(reproj.size(), 100 * (n_frames - 1));
  EXPECT_LT(Percentile(reproj, 0.5), 0.15);
  EXPECT_LT(Percentile(reproj, 0.9), 0.5);
  EXPECT_LT(Percentile(epipolar, 0.5), 0.1);
  EXPECT_LT(Percentile(epipolar, 0.9), 0.4);
}

TEST(ImageRendererTest, DeterministicInTheSeed) {
  const SimulationConfig config = ScenarioConfig("lm-room");
  const Trajectory trajectory(config.trajectory);
  const ImageRenderer a = MakeScenarioRenderer(config, kSeed);
  const ImageRenderer b = MakeScenarioRenderer(config, kSeed);
  const ImageRenderer c = MakeScenarioRenderer(config, kSeed + 1);
  const cv::Mat ia = RenderFrame(a, trajectory, config, kSeed, 3);
  const cv::Mat ib = RenderFrame(b, trajectory, config, kSeed, 3);
  const cv::Mat ic = RenderFrame(c, trajectory, config, kSeed + 1, 3);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(ia, ic, cv::NORM_L1) / ia.total(), 5.0);  // other textures
  // Same scene, other noise seed: differs by the noise only (sigma 2 gray levels).
  const cv::Mat in = a.Render(FrameCameraPose(trajectory, config, 3), 12345);
  cv::Mat diff;
  cv::absdiff(ia, in, diff);
  const double mad = cv::mean(diff)[0];
  EXPECT_GT(mad, 1.0);
  EXPECT_LT(mad, 4.0);
}

// The board's backdrop (SceneRenderOptions::board_backdrop_m): a textured wall behind the
// board replaces the uniform background around it and leaves the board's own pixels alone.
TEST(ImageRendererTest, BoardBackdropTexturesTheBackgroundOnly) {
  const SimulationConfig config = ScenarioConfig("ks-board3");
  const Trajectory trajectory(config.trajectory);
  SceneRenderOptions plain, backdrop;
  plain.image.noise_sigma_gray = backdrop.image.noise_sigma_gray = 0.0;
  backdrop.board_backdrop_m = 0.6;
  const ImageRenderer a = MakeScenarioRenderer(config, kSeed, plain);
  const ImageRenderer b = MakeScenarioRenderer(config, kSeed, backdrop);
  const cv::Mat ia = RenderFrame(a, trajectory, config, kSeed, 10, plain);
  const cv::Mat ib = RenderFrame(b, trajectory, config, kSeed, 10, backdrop);
  // Background pixels: exactly the uniform background gray in the plain image.
  const cv::Mat background = ia == static_cast<uint8_t>(plain.image.background_gray);
  const cv::Mat board = ~background;
  const double n_background = cv::countNonZero(background);
  ASSERT_GT(n_background, 0.05 * static_cast<double>(ia.total()));
  cv::Mat diff;
  cv::absdiff(ia, ib, diff);
  const double changed_background = cv::countNonZero((diff > 10) & background);
  EXPECT_GT(changed_background, 0.5 * n_background);  // the wall's texture shows
  cv::Mat board_inner;
  cv::erode(board, board_inner, cv::Mat(), cv::Point(-1, -1), 3);  // away from the edge
  EXPECT_EQ(cv::countNonZero((diff > 1) & board_inner), 0);
  SceneRenderOptions bad;
  bad.board_backdrop_m = -1;
  EXPECT_THROW(MakeScenarioRenderer(config, kSeed, bad), InputError);
}

// A fronto-parallel plane at a known depth: a texture with one bright texel column lands on
// the pixel predicted by the camera model (checks the texel convention of image_renderer.h
// through warp, distortion remap and box filter), with and without supersampling.
TEST(ImageRendererTest, TexelConventionThroughDistortion) {
  for (const int ss : {1, 2, 3}) {
    CameraIntrinsics k = ScenarioConfig("lm-room").camera.intrinsics;
    ImageRenderOptions o;
    o.supersample = ss;
    o.noise_sigma_gray = 0.0;
    ImageRenderer renderer(k, o);
    // Plane z_C = 2 m, 4 x 3 m, centred on the optical axis; a 1-texel bright line at x_P.
    const double ppm = 400.0;
    TexturedPlane plane;
    plane.px_per_m = ppm;
    plane.size_m = Eigen::Vector2d(4.0, 3.0);
    plane.texture = cv::Mat(1200, 1600, CV_8UC1, cv::Scalar(0));
    const int col = 900, row = 500;
    // Lines 5 texels wide (about 3 px), centred on texel column `col` and row `row`.
    plane.texture.colRange(col - 2, col + 3).setTo(255);
    plane.texture.rowRange(row - 2, row + 3).setTo(255);
    plane.T_G_P.translation() = Eigen::Vector3d(-2.0, 1.5, 2.0);
    plane.T_G_P.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();  // y_P = -y_C, z_P = -z_C
    renderer.AddPlane(plane);
    const cv::Mat img = renderer.Render(Eigen::Isometry3d::Identity(), 0);
    // Point of the line's centre texel (a = col, b = row): x_P = (a + 0.5)/ppm, y_P = 3 - (b + 0.5)/ppm.
    const Eigen::Vector3d p_C = plane.T_G_P * Eigen::Vector3d((col + 0.5) / ppm, 3.0 - (row + 0.5) / ppm, 0);
    const CameraModel cam(k);
    Eigen::Vector2d uv;
    ASSERT_TRUE(cam.Project(p_C, &uv));
    // Intensity centroids of the lines along a row / column through the crossing, 6 px away.
    const int v0 = static_cast<int>(std::lround(uv.y())) + 6;
    const int u0 = static_cast<int>(std::lround(uv.x())) + 6;
    double su = 0, sw = 0, sv = 0, sw2 = 0;
    for (int u = u0 - 12; u <= u0 - 1; ++u) {
      su += u * img.at<uint8_t>(v0, u);
      sw += img.at<uint8_t>(v0, u);
    }
    for (int v = v0 - 12; v <= v0 - 1; ++v) {
      sv += v * img.at<uint8_t>(v, u0);
      sw2 += img.at<uint8_t>(v, u0);
    }
    ASSERT_GT(sw, 0);
    ASSERT_GT(sw2, 0);
    // The vertical line crosses row v0 where the camera model puts the point (col, v0).
    Eigen::Vector2d xn;
    ASSERT_TRUE(cam.Undistort(Eigen::Vector2d(su / sw, v0), &xn));
    const double err_u_px = std::abs(xn.x() * p_C.z() - p_C.x()) / p_C.z() * k.fu_px;
    ASSERT_TRUE(cam.Undistort(Eigen::Vector2d(u0, sv / sw2), &xn));
    const double err_v_px = std::abs(xn.y() * p_C.z() - p_C.y()) / p_C.z() * k.fv_px;
    std::printf("supersample %d: line position error %.3f px (u), %.3f px (v)\n", ss, err_u_px,
                err_v_px);
    // Without supersampling the bilinear sampling of a 0.6 px texel grid aliases more.
    const double tol_px = ss == 1 ? 0.25 : 0.1;
    EXPECT_LT(err_u_px, tol_px) << "supersample " << ss;
    EXPECT_LT(err_v_px, tol_px) << "supersample " << ss;
  }
}

// Motion blur over an exposure centred on the capture time: one sample is the plain image;
// with 8 samples over 20 ms the image is smoother, and the board corners stay centred on
// the projections at the capture time (ks-board1 moves the corners by up to ~8 px in 20 ms).
TEST(ImageRendererTest, ExposureBlurIsCentredOnTheCaptureTime) {
  const SimulationConfig config = Noiseless(ScenarioConfig("ks-board1"));
  const SimulatedRun run = Simulate(config, kSeed);
  SceneRenderOptions o;
  o.image.noise_sigma_gray = 0.0;
  const ImageRenderer renderer = MakeScenarioRenderer(config, kSeed, o);
  const Trajectory trajectory(config.trajectory);
  const CameraModel camera(config.camera.intrinsics);
  o.exposure_s = 0.02;
  o.exposure_samples = 1;
  const size_t k = 30;
  const cv::Mat sharp = RenderFrame(renderer, trajectory, config, kSeed, k);
  EXPECT_EQ(cv::norm(sharp, RenderFrame(renderer, trajectory, config, kSeed, k, o), cv::NORM_INF),
            0.0);
  o.exposure_samples = 8;
  const cv::Mat blurred = RenderFrame(renderer, trajectory, config, kSeed, k, o);
  auto gradient_energy = [](const cv::Mat& img) {
    cv::Mat gx;
    cv::Sobel(img, gx, CV_32F, 1, 0);
    return cv::norm(gx, cv::NORM_L2SQR);
  };
  EXPECT_LT(gradient_energy(blurred), 0.8 * gradient_energy(sharp));
  // Corners of the blurred image (cornerSubPix from the truth) vs the projections at c_k.
  std::vector<cv::Point2f> pts;
  std::vector<Eigen::Vector2d> truth;
  for (const FeatureObservation& f : run.dataset.frames[k].features) {
    if (!camera.InImage(f.uv_px, 12.0)) continue;
    pts.emplace_back(static_cast<float>(f.uv_px.x()), static_cast<float>(f.uv_px.y()));
    truth.push_back(f.uv_px);
  }
  ASSERT_GT(pts.size(), 50u);
  cv::cornerSubPix(blurred, pts, cv::Size(4, 4), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 1e-3));
  std::vector<double> err;
  for (size_t i = 0; i < pts.size(); ++i) {
    err.push_back((Eigen::Vector2d(pts[i].x, pts[i].y) - truth[i]).norm());
  }
  // How far the corners move during the exposure.
  const Eigen::Isometry3d T_C_B0 =
      FrameCameraPose(trajectory, config, k).inverse() * run.truth.T_G_B;
  Eigen::Isometry3d T_C_I = Eigen::Isometry3d::Identity();
  T_C_I.linear() = config.camera.q_C_I.toRotationMatrix();
  T_C_I.translation() = config.camera.p_C_I;
  const Eigen::Isometry3d T_C_B1 =
      (trajectory.Evaluate(FrameCaptureTimeS(config, k) + 0.01).T_G_I() * T_C_I.inverse())
          .inverse() *
      run.truth.T_G_B;
  std::vector<double> motion;
  for (const Landmark& lm : run.dataset.landmarks) {
    Eigen::Vector2d a, b;
    if (camera.Project(T_C_B0 * lm.p_m, &a) && camera.Project(T_C_B1 * lm.p_m, &b)) {
      motion.push_back(2.0 * (a - b).norm());
    }
  }
  std::printf("exposure 20 ms: corners move %.1f px (median) during it; blurred corners vs "
              "capture-time projections: median %.3f, p90 %.3f px\n",
              Percentile(motion, 0.5), Percentile(err, 0.5), Percentile(err, 0.9));
  EXPECT_GT(Percentile(motion, 0.5), 2.0);  // the blur is real
  EXPECT_LT(Percentile(err, 0.5), 0.3);
  o.exposure_s = 0.2;  // longer than the 1/15 s frame period
  EXPECT_THROW(RenderFrame(renderer, trajectory, config, kSeed, k, o), InputError);
}

TEST(ImageRendererTest, BadInputIsRefused) {
  ImageRenderOptions o;
  EXPECT_EQ(o.validate(), "");
  o.supersample = 0;
  EXPECT_NE(o.validate().find("supersample"), std::string::npos);
  o = ImageRenderOptions();
  o.noise_sigma_gray = -1;
  EXPECT_NE(o.validate().find("noise_sigma_gray"), std::string::npos);
  EXPECT_THROW(ImageRenderer(ScenarioConfig("lm-room").camera.intrinsics, o), InputError);
  ProceduralTextureOptions t;
  EXPECT_EQ(t.validate(), "");
  t.scales_m = {0.001};
  EXPECT_NE(t.validate().find("scales_m"), std::string::npos);
  AprilGridTextureOptions g;
  EXPECT_EQ(g.validate(), "");
  g.black_border_bits = 0;
  EXPECT_NE(g.validate().find("black_border_bits"), std::string::npos);

  ImageRenderer r(ScenarioConfig("lm-room").camera.intrinsics);
  TexturedPlane p;
  p.size_m = Eigen::Vector2d(1, 1);
  p.px_per_m = 10;
  EXPECT_THROW(r.AddPlane(p), InputError);  // empty texture
  p.texture = cv::Mat(10, 10, CV_32F, cv::Scalar(0));
  EXPECT_THROW(r.AddPlane(p), InputError);  // not 8-bit
  p.texture = cv::Mat(10, 10, CV_8UC1, cv::Scalar(0));
  p.px_per_m = 0;
  EXPECT_THROW(r.AddPlane(p), InputError);
  try {
    MakeScenarioRenderer(ScenarioConfig("qs-vio"), 1);
    FAIL() << "layout none rendered";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("layout"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sim
}  // namespace tdvio
