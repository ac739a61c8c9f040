// AprilTagDetector: pixel convention on synthetic tags rendered with known corners, and
// real photographs (AprilTag's own test images, duckietown images with known poses).
#include "frontend/apriltag_detector.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "test_support/shared_data.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;

// Homography mapping tag coordinates [-1,1]^2 to the four given pixel corners (OpenCV
// convention) in libapriltag's corner order (-1,1), (1,1), (1,-1), (-1,-1).
Eigen::Matrix3d HomographyFromCorners(const std::array<Eigen::Vector2d, 4>& c) {
  std::vector<cv::Point2f> src = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}}, dst;
  for (const auto& p : c) dst.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  const cv::Mat H = cv::getPerspectiveTransform(src, dst);
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) out(r, k) = H.at<double>(r, k);
  return out;
}

struct SyntheticCase {
  int border_bits;
  int tag_id;
  std::array<Eigen::Vector2d, 4> corners;
};

std::vector<SyntheticCase> SyntheticCases() {
  std::vector<SyntheticCase> cases;
  sim::SimRng rng = testing::TestRng(7);
  for (int border : {1, 2}) {
    for (int trial = 0; trial < 4; ++trial) {
      // A rotated, perspective-distorted quad of about 120 px with non-integer corners.
      const double ang = 0.3 + 0.9 * trial;
      const Eigen::Vector2d centre(160.3 + 3 * trial, 121.7 - 2 * trial);
      std::array<Eigen::Vector2d, 4> c;
      const double tx[4] = {-1, 1, 1, -1}, ty[4] = {1, 1, -1, -1};
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d p(tx[k] * 60, ty[k] * 60);
        const Eigen::Rotation2Dd R(ang);
        const double jx = rng.Uniform(-6.0, 6.0), jy = rng.Uniform(-6.0, 6.0);
        c[k] = centre + R * p + Eigen::Vector2d(jx, jy);
      }
      cases.push_back({border, 3 + 17 * trial, c});
    }
  }
  return cases;
}

TEST(AprilTagDetector, OptionsValidate) {
  AprilTagDetectorOptions o;
  EXPECT_EQ(o.validate(), "");
  o.black_border_bits = 0;
  EXPECT_NE(o.validate(), "");
  EXPECT_THROW(AprilTagDetector{o}, InputError);
  o = {};
  o.quad_decimate = 0.5;
  EXPECT_NE(o.validate(), "");
  o = {};
  o.max_hamming = 4;
  EXPECT_NE(o.validate(), "");
}

TEST(AprilTagDetector, RejectsBadImages) {
  AprilTagDetector det;
  EXPECT_THROW(det.Detect(cv::Mat()), InputError);
  EXPECT_THROW(det.Detect(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0))), InputError);
  EXPECT_THROW(det.Detect(cv::Mat(10, 10, CV_8UC1), cv::Mat(11, 10, CV_8UC1)), InputError);
  EXPECT_THROW(RenderTag36h11(-1, 1, Eigen::Matrix3d::Identity(), {10, 10}), InputError);
  EXPECT_THROW(RenderTag36h11(587, 1, Eigen::Matrix3d::Identity(), {10, 10}), InputError);
}

// libapriltag's raw corners are OpenCV's + 0.5; after our shift they agree with the
// rendered corners (isolated tag, L-shaped corners) to 0.45 px each and 0.12 px on average
// over the 32 corners with libapriltag's own edge fit, and to 0.1 px each after our edge
// refinement. A half-pixel convention error puts every corner >= 0.51 px off.
// The bounds without edge refinement come from 480 quads drawn like these (the shape
// jitter is random): worst corner per tag median 0.10, 99th percentile 0.23, largest 0.38 px;
// mean per tag 0.067 px (sd ~0.03), so the mean over the 8 tags is ~0.067 +- 0.011 px.
// (They were 0.25 px per corner and 0.12 px mean per tag, which 2 and 18 of the 480 tags
// exceed: the 8 quads of the former std::uniform_real_distribution draws passed both with
// probability ~0.7.)
// (Corners refined at X-junctions, the AprilGrid case, are checked in
// aprilgrid_detector_test.)
TEST(AprilTagDetector, SyntheticCornersMatchRendered) {
  for (bool edge_refine : {false, true}) {
    double worst = 0, sum_err = 0;
    int corners = 0;
    for (const SyntheticCase& c : SyntheticCases()) {
      AprilTagDetectorOptions o;
      o.black_border_bits = c.border_bits;
      o.edge_refine = edge_refine;
      AprilTagDetector det(o);
      const cv::Mat img = RenderTag36h11(c.tag_id, c.border_bits,
                                         HomographyFromCorners(c.corners), {320, 240}, 8, 128);
      const auto tags = det.Detect(img);
      ASSERT_EQ(tags.size(), 1u) << "border " << c.border_bits << " id " << c.tag_id;
      EXPECT_EQ(tags[0].tag_id, c.tag_id);
      EXPECT_EQ(tags[0].hamming, 0);
      EXPECT_EQ(tags[0].edges_refined, edge_refine);
      double max_err = 0;
      for (int k = 0; k < 4; ++k) {
        const double e = (tags[0].corners_px[k] - c.corners[k]).norm();
        max_err = std::max(max_err, e);
        sum_err += e;
        ++corners;
      }
      worst = std::max(worst, max_err);
      const std::string what = "edge_refine " + std::to_string(edge_refine) + " border " +
                               std::to_string(c.border_bits) + " id " + std::to_string(c.tag_id);
      EXPECT_LT(max_err, edge_refine ? 0.1 : 0.45) << what;
    }
    ASSERT_EQ(corners, 32);
    const double mean_err = sum_err / corners;
    if (!edge_refine) EXPECT_LT(mean_err, 0.12);
    std::cout << "edge_refine " << edge_refine << ": worst corner error " << worst
              << " px, mean " << mean_err << " px\n";
  }
}

// The opposite convention (no shift, or a shift the other way) would be off by >= 0.4 px
// along both axes: check the sign directly on libapriltag's raw corners (no subpix).
TEST(AprilTagDetector, HalfPixelShiftHasTheRightSign) {
  AprilTagDetectorOptions o;
  o.subpix_refine = false;
  o.edge_refine = false;  // libapriltag's corners, only shifted
  AprilTagDetector det(o);
  Eigen::Vector2d mean_err = Eigen::Vector2d::Zero();
  int n = 0;
  for (const SyntheticCase& c : SyntheticCases()) {
    if (c.border_bits != 1) continue;
    const cv::Mat img =
        RenderTag36h11(c.tag_id, 1, HomographyFromCorners(c.corners), {320, 240}, 8, 128);
    const auto tags = det.Detect(img);
    ASSERT_EQ(tags.size(), 1u);
    for (int k = 0; k < 4; ++k, ++n) mean_err += tags[0].corners_px[k] - c.corners[k];
  }
  mean_err /= n;
  // raw libapriltag = ours + 0.5: ours - truth ~ 0, (ours + 0.5) - truth ~ +0.5.
  EXPECT_LT(mean_err.norm(), 0.05) << mean_err.transpose();
}

// AprilTag's own regression images: the expected corners in the .txt files are raw
// libapriltag output (pixel centres at +0.5), "id, (x y), (x y), (x y), (x y)" per line.
// Detection inside a region of interest (no copy) returns corners in full-image pixels:
// the same as on the whole image for a tag inside it, none for a region without the tag;
// a region reaching outside the image is clipped, one too small to hold a tag is empty.
TEST(AprilTagDetector, RoiDetectionGivesFullImageCorners) {
  AprilTagDetector det;
  for (const SyntheticCase& c : SyntheticCases()) {
    if (c.border_bits != 1) continue;
    const cv::Mat img = RenderTag36h11(c.tag_id, 1, HomographyFromCorners(c.corners), {320, 240});
    const auto whole = det.Detect(img);
    ASSERT_EQ(whole.size(), 1u);
    // The tag spans about x 69..260, y 24..213 in these cases.
    const auto inside = det.Detect(img, img, cv::Rect(40, 5, 250, 232));
    ASSERT_EQ(inside.size(), 1u) << c.tag_id;
    EXPECT_EQ(inside[0].tag_id, c.tag_id);
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT((inside[0].corners_px[k] - whole[0].corners_px[k]).norm(), 0.05) << k;
      EXPECT_LT((inside[0].corners_px[k] - c.corners[k]).norm(), 0.3) << k;
      // The homography is shifted too: tag corner (-1, 1) is corner 0.
      const Eigen::Vector3d q = inside[0].H_img_tag * Eigen::Vector3d(-1, 1, 1);
      if (k == 0) EXPECT_LT((q.head<2>() / q.z() - c.corners[0]).norm(), 1.0);
    }
    EXPECT_TRUE(det.Detect(img, img, cv::Rect(250, 0, 70, 240)).empty());
    EXPECT_EQ(det.Detect(img, img, cv::Rect(-50, -50, 500, 400)).size(), 1u);
    EXPECT_TRUE(det.Detect(img, img, cv::Rect(400, 300, 50, 50)).empty());
    EXPECT_TRUE(det.Detect(img, img, cv::Rect(10, 10, 5, 5)).empty());
  }
}

// RefinePoint: from 1.5 px off, cornerSubPix lands on the X-junction of a Kalibr tag and
// its grid square (within 0.1 px); a shift beyond max_shift_px or a window leaving the
// image is refused with the point unchanged.
TEST(AprilTagDetector, RefinePointConvergesToXJunction) {
  AprilTagDetectorOptions o;
  o.black_border_bits = 2;
  o.subpix_refine = true;
  const AprilTagDetector det(o);
  std::array<Eigen::Vector2d, 4> c = {Eigen::Vector2d(110.3, 170.6), Eigen::Vector2d(212.8, 165.1),
                                      Eigen::Vector2d(207.2, 68.4), Eigen::Vector2d(106.9, 72.2)};
  const cv::Mat img = RenderTag36h11(5, 2, HomographyFromCorners(c), {320, 240}, 8, 255, 0.3);
  const double bit_px = 100.0 / 10.0;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector2d uv = c[k] + Eigen::Vector2d(1.2, -0.9);
    ASSERT_TRUE(det.RefinePoint(img, bit_px, 3.0, &uv)) << k;
    EXPECT_LT((uv - c[k]).norm(), 0.1) << k;
    Eigen::Vector2d far = c[k] + Eigen::Vector2d(1.2, -0.9);
    EXPECT_FALSE(det.RefinePoint(img, bit_px, 0.5, &far)) << k;  // moves 1.5 px > 0.5
    EXPECT_EQ(far, c[k] + Eigen::Vector2d(1.2, -0.9));
  }
  Eigen::Vector2d edge(3.0, 120.0);
  EXPECT_FALSE(det.RefinePoint(img, bit_px, 3.0, &edge));
  EXPECT_EQ(edge, Eigen::Vector2d(3.0, 120.0));
}

TEST(AprilTagDetector, NasaFlickrPhotosMatchExpectedCorners) {
  TDVIO_SHARED_DATA_OR_RETURN(nasa_dir, "apriltag_images/apriltag_nasa_flickr");
  const fs::path dir(nasa_dir);
  AprilTagDetector det;  // defaults: 1-bit border, no decimation, libapriltag corners
  int total_expected = 0, total_matched = 0;
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".jpg") continue;
    ++files;
    const cv::Mat img = cv::imread(entry.path().string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << entry.path();
    fs::path txt = entry.path();
    txt.replace_extension(".txt");
    std::ifstream in(txt);
    ASSERT_TRUE(in) << txt;
    struct Expected { int id; std::array<Eigen::Vector2d, 4> p; };
    std::vector<Expected> expected;
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      for (char& ch : line) {
        if (ch == ',' || ch == '(' || ch == ')') ch = ' ';
      }
      std::istringstream ss(line);
      Expected e;
      ss >> e.id;
      for (auto& p : e.p) ss >> p.x() >> p.y();
      ASSERT_FALSE(ss.fail()) << txt << ": bad line '" << line << "'";
      expected.push_back(e);
    }
    const auto tags = det.Detect(img);
    // Every expected tag is found (matched by id and position), corners within 1 px.
    int matched = 0;
    double worst = 0;
    for (const Expected& e : expected) {
      double best = 1e9;
      for (const TagDetection& t : tags) {
        if (t.tag_id != e.id) continue;
        double err = 0;
        for (int k = 0; k < 4; ++k)
          err = std::max(err, (t.corners_px[k] + Eigen::Vector2d(0.5, 0.5) - e.p[k]).norm());
        best = std::min(best, err);
      }
      if (best < 1.0) ++matched;
      worst = std::max(worst, best);
    }
    // libapriltag 3.3 here vs. the version that wrote the files: allow two misses per file.
    EXPECT_GE(matched, static_cast<int>(expected.size()) - 2)
        << entry.path().filename() << ": worst corner error " << worst << " px, "
        << tags.size() << " tags detected";
    std::cout << entry.path().filename() << ": " << matched << " / " << expected.size()
              << " expected tags matched within 1 px\n";
    total_expected += static_cast<int>(expected.size());
    total_matched += matched;
  }
  EXPECT_EQ(files, 3);
  EXPECT_GE(total_matched, total_expected - 3);
}

// Duckietown images: one 0.065 m tag36h11 tag in front of a calibrated camera. The pose
// from the detected corners (IPPE) must keep the same distance, and its yaw about the
// vertical must follow the recorded rotz (file name, degrees; up to a constant offset).
TEST(AprilTagDetector, DuckietownRotationImagesGiveRecordedPoses) {
  TDVIO_SHARED_DATA_OR_RETURN(duckietown_dir, "apriltag_images/duckietown");
  const fs::path dir(duckietown_dir);
  const YAML::Node info = YAML::LoadFile((dir / "test_info.yaml").string());
  const YAML::Node rot = info["rotation_test"];
  const auto K = rot["K"].as<std::vector<double>>();
  const double s = rot["tag_size"].as<double>();
  const double dist_m = std::hypot(rot["posx"].as<double>(), rot["posy"].as<double>(),
                                   rot["posz"].as<double>());
  const cv::Matx33d Kcv(K[0], K[1], K[2], K[3], K[4], K[5], K[6], K[7], K[8]);
  // Tag corners in the tag frame (x right, y down on the printed tag, z into it),
  // in libapriltag's order.
  const float h = static_cast<float>(s / 2);
  const std::vector<cv::Point3f> obj = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  AprilTagDetector det;
  std::vector<std::pair<double, double>> angle_pairs;  // (recorded deg, measured deg)
  std::vector<double> distances;
  for (const auto& f : rot["files"]) {
    const std::string name = f.as<std::string>();
    const cv::Mat img = cv::imread((dir / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << name;
    const auto tags = det.Detect(img);
    ASSERT_EQ(tags.size(), 1u) << name;
    std::vector<cv::Point2f> px;
    for (const auto& c : tags[0].corners_px)
      px.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
    cv::Vec3d rvec, tvec;
    ASSERT_TRUE(cv::solvePnP(obj, px, Kcv, cv::noArray(), rvec, tvec, false,
                             cv::SOLVEPNP_IPPE_SQUARE));
    distances.push_back(cv::norm(tvec));
    // rotz turns the tag about the vertical (the camera's y axis): the yaw of the tag's
    // normal in the camera frame, atan2(n_x, n_z).
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    const double measured = std::atan2(R(0, 2), R(2, 2)) * 180.0 / kPi;
    const std::string stem = fs::path(name).stem().string();
    const double recorded = std::stod(stem.substr(stem.rfind('_') + 1));
    angle_pairs.emplace_back(recorded, measured);
    std::cout << name << " recorded " << recorded << " measured " << measured << "\n";
  }
  ASSERT_EQ(angle_pairs.size(), 15u);
  // The recorded position (0.30, 0, 0.05) m is in the robot frame, not the camera's: the
  // camera sits ahead of it, so the camera-tag distance is shorter; it must be the same
  // in every image (only the tag's in-plane angle changes), within 2 cm.
  const auto [dmin, dmax] = std::minmax_element(distances.begin(), distances.end());
  std::cout << "camera-tag distance " << *dmin << " .. " << *dmax << " m (recorded, robot "
            << "frame: " << dist_m << " m)\n";
  EXPECT_GT(*dmin, 0.5 * dist_m);
  EXPECT_LT(*dmax, dist_m);
  EXPECT_LT(*dmax - *dmin, 0.02);
  // Yaw = -rotz (the setup's sign), within 5 degrees for |rotz| >= 20; near-frontal views
  // (|rotz| < 20) leave the yaw of a 4-corner pose poorly determined: 10 degrees.
  for (const auto& [r, m] : angle_pairs) {
    EXPECT_NEAR(m, -r, std::abs(r) >= 20 ? 5.0 : 10.0) << "rotz " << r;
  }
}

// Multiple-tag duckietown images: every image has tags, and each tag's pose is a
// plausible one (in front of the camera, within 2 m, consistent reprojection).
TEST(AprilTagDetector, DuckietownMultipleTagImagesHavePlausiblePoses) {
  TDVIO_SHARED_DATA_OR_RETURN(duckietown_dir, "apriltag_images/duckietown");
  const fs::path dir(duckietown_dir);
  const YAML::Node info = YAML::LoadFile((dir / "test_info.yaml").string());
  const YAML::Node mt = info["multiple_tags_test"];
  const auto K = mt["K"].as<std::vector<double>>();
  const double s = mt["tag_size"].as<double>();
  const cv::Matx33d Kcv(K[0], K[1], K[2], K[3], K[4], K[5], K[6], K[7], K[8]);
  const float h = static_cast<float>(s / 2);
  const std::vector<cv::Point3f> obj = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  AprilTagDetector det;
  int total = 0;
  for (const auto& f : mt["files"]) {
    const std::string name = f.as<std::string>();
    const cv::Mat img = cv::imread((dir / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << name;
    const auto tags = det.Detect(img);
    EXPECT_GE(tags.size(), 1u) << name;
    std::ostringstream ids;
    for (const auto& t : tags) {
      ids << t.tag_id << " ";
      // The ten images show the same scene of six tags; any other id is a false detection.
      const std::set<int> scene = {22, 24, 58, 85, 144, 198};
      EXPECT_TRUE(scene.count(t.tag_id)) << name << ": unexpected tag " << t.tag_id;
      std::vector<cv::Point2f> px;
      for (const auto& c : t.corners_px)
        px.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
      cv::Vec3d rvec, tvec;
      ASSERT_TRUE(cv::solvePnP(obj, px, Kcv, cv::noArray(), rvec, tvec, false,
                               cv::SOLVEPNP_IPPE_SQUARE));
      EXPECT_GT(tvec[2], 0.05) << name << " tag " << t.tag_id;
      EXPECT_LT(cv::norm(tvec), 2.0) << name << " tag " << t.tag_id;
      std::vector<cv::Point2f> re;
      cv::projectPoints(obj, rvec, tvec, Kcv, cv::noArray(), re);
      // The images are not undistorted (no coefficients given): a few px of residual.
      for (int k = 0; k < 4; ++k) EXPECT_LT(cv::norm(re[k] - px[k]), 5.0) << name;
      ++total;
    }
    std::cout << name << ": " << tags.size() << " tags: " << ids.str() << "\n";
  }
  EXPECT_GE(total, 10);
}

}  // namespace
}  // namespace tdvio
