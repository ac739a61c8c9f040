// Tests of the dataset reader/writer: every real dataset, data/euroc_imu_april and the
// shared ones (counts checked against the line counts of the files), bit-exact write/read
// round trips, and bad input written to a temporary folder.
#include "tdvio/io/dataset.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "tdvio/core/error.h"
#include "io/csv.h"
#include "io/temp_dir.h"
#include "test_support/shared_data.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

using testing::TempDir;

/// data/euroc_imu_april ships with the repository (never skipped); the others are shared data.
bool InRepository(const std::string& name) { return name == "euroc_imu_april"; }

int64_t FramesWithoutFeatures(const Dataset& d) {
  int64_t n = 0;
  for (const CameraFrame& f : d.frames) n += f.features.empty() ? 1 : 0;
  return n;
}

bool BitEqual(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

template <typename Derived>
bool BitEqual(const Eigen::MatrixBase<Derived>& a, const Eigen::MatrixBase<Derived>& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (!BitEqual(a.derived().data()[i], b.derived().data()[i])) return false;
  }
  return true;
}

/// Asserts that two datasets hold the same numbers, bit for bit.
void ExpectSameData(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (size_t i = 0; i < a.imu.size(); ++i) {
    ASSERT_EQ(a.imu[i].t_ns, b.imu[i].t_ns) << "imu " << i;
    ASSERT_TRUE(BitEqual(a.imu[i].w_I_rad_s, b.imu[i].w_I_rad_s)) << "imu " << i;
    ASSERT_TRUE(BitEqual(a.imu[i].a_I_mps2, b.imu[i].a_I_mps2)) << "imu " << i;
  }
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) {
    ASSERT_EQ(a.frames[i].t_ns, b.frames[i].t_ns) << "frame " << i;
    ASSERT_EQ(a.frames[i].features.size(), b.frames[i].features.size()) << "frame " << i;
    for (size_t j = 0; j < a.frames[i].features.size(); ++j) {
      ASSERT_EQ(a.frames[i].features[j].feature_id, b.frames[i].features[j].feature_id);
      ASSERT_TRUE(BitEqual(a.frames[i].features[j].uv_px, b.frames[i].features[j].uv_px))
          << "frame " << i << " feature " << j;
    }
  }
  ASSERT_EQ(a.landmarks.size(), b.landmarks.size());
  for (size_t i = 0; i < a.landmarks.size(); ++i) {
    ASSERT_EQ(a.landmarks[i].id, b.landmarks[i].id);
    ASSERT_TRUE(BitEqual(a.landmarks[i].p_m, b.landmarks[i].p_m)) << "landmark " << i;
  }
  ASSERT_EQ(a.groundtruth.size(), b.groundtruth.size());
  for (size_t i = 0; i < a.groundtruth.size(); ++i) {
    const GroundTruthSample& x = a.groundtruth[i];
    const GroundTruthSample& y = b.groundtruth[i];
    ASSERT_EQ(x.t_ns, y.t_ns);
    ASSERT_TRUE(BitEqual(x.p_G_I, y.p_G_I)) << "gt " << i;
    ASSERT_TRUE(BitEqual(x.q_G_I.coeffs(), y.q_G_I.coeffs())) << "gt " << i;
    ASSERT_EQ(x.has_velocity, y.has_velocity);
    ASSERT_EQ(x.has_biases, y.has_biases);
    ASSERT_TRUE(BitEqual(x.v_G_I, y.v_G_I)) << "gt " << i;
    ASSERT_TRUE(BitEqual(x.bg_rad_s, y.bg_rad_s)) << "gt " << i;
    ASSERT_TRUE(BitEqual(x.ba_mps2, y.ba_mps2)) << "gt " << i;
  }
}

bool AnyMessageContains(const DatasetReadReport& r, const std::string& needle) {
  for (const std::string& m : r.messages) {
    if (m.find(needle) != std::string::npos) return true;
  }
  return false;
}

std::string AllMessages(const DatasetReadReport& r) {
  std::string s;
  for (const std::string& m : r.messages) s += m + "\n";
  return s;
}

// ---- the real datasets (expected counts: `grep -vc '^#'` of each file) ----------

TEST(ReadDataset, EurocImuApril) {
  const std::string dir = testing::RepoDataPath("euroc_imu_april");
  const auto t0 = std::chrono::steady_clock::now();
  const Dataset d = ReadDataset(dir);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(d.imu.size(), 14374u);
  EXPECT_EQ(d.frames.size(), 1439u);
  EXPECT_EQ(FramesWithoutFeatures(d), 23);
  EXPECT_EQ(d.report.features_read, 179524);
  EXPECT_EQ(d.landmarks.size(), 144u);
  EXPECT_TRUE(d.groundtruth.empty());
  EXPECT_TRUE(d.has_features);
  EXPECT_FALSE(d.has_images);
  EXPECT_EQ(d.report.total_skipped(), 0) << AllMessages(d.report);
  // First lines of the files.
  EXPECT_EQ(d.imu.front().t_ns, 1404733405747800064);
  EXPECT_EQ(d.imu.front().w_I_rad_s, Eigen::Vector3d(0.014661, -0.028623, 0.125664));
  EXPECT_EQ(d.imu.front().a_I_mps2, Eigen::Vector3d(9.365351, -0.335061, -3.277056));
  EXPECT_EQ(d.frames.front().t_ns, 1404733405732800000);
  ASSERT_FALSE(d.frames.front().features.empty());
  EXPECT_EQ(d.frames.front().features[0].feature_id, 0);
  EXPECT_EQ(d.frames.front().features[0].uv_px, Eigen::Vector2d(175.986694, 336.825226));
  EXPECT_EQ(d.landmarks[1].p_m, Eigen::Vector3d(0.088, 0, 0));
  // Whole dataset (180k feature lines) well under a second even on a loaded machine;
  // the target of < 0.3 s is measured in the report, not asserted.
  EXPECT_LT(seconds, 2.0);
  std::printf("euroc_imu_april read in %.3f s\n", seconds);
}

TEST(ReadDataset, EurocV101MicroWithImages) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "euroc_v1_01_micro");
  const Dataset d = ReadDataset(dir);
  EXPECT_EQ(d.imu.size(), 29120u);
  EXPECT_EQ(d.frames.size(), 95u);
  EXPECT_TRUE(d.has_images);
  EXPECT_FALSE(d.has_features);
  for (const CameraFrame& f : d.frames) {
    ASSERT_FALSE(f.image_path.empty());
    EXPECT_TRUE(csv::IsRegularFile(f.image_path)) << f.image_path;
    EXPECT_NE(f.image_path.find(std::to_string(f.t_ns) + ".png"), std::string::npos);
  }
  EXPECT_EQ(d.frames.front().t_ns, 1403715273262142976);
  EXPECT_EQ(d.report.total_skipped(), 0) << AllMessages(d.report);
}

TEST(ReadDataset, EurocV101TracksPoseOnlyGroundTruth) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "euroc_v1_01_tracks");
  const Dataset d = ReadDataset(dir);
  EXPECT_EQ(d.imu.size(), 6001u);
  EXPECT_EQ(d.frames.size(), 601u);
  EXPECT_EQ(d.report.features_read, 13316);
  EXPECT_EQ(FramesWithoutFeatures(d), 0);
  ASSERT_EQ(d.groundtruth.size(), 6193u);
  EXPECT_FALSE(d.groundtruth.front().has_velocity);
  EXPECT_FALSE(d.groundtruth.front().has_biases);
  EXPECT_EQ(d.groundtruth.front().t_ns, 1403715274302140000);
  EXPECT_EQ(d.groundtruth.front().p_G_I, Eigen::Vector3d(0.878612, 2.142470, 0.947262));
  EXPECT_EQ(d.groundtruth.front().q_G_I.w(), 0.060514);
  EXPECT_EQ(d.groundtruth.front().q_G_I.x(), -0.828459);
  EXPECT_EQ(d.groundtruth.front().q_G_I.z(), -0.553641);
  EXPECT_TRUE(d.landmarks.empty());
  EXPECT_EQ(d.report.total_skipped(), 0) << AllMessages(d.report);
}

TEST(ReadDataset, OpenVinsSimFullGroundTruth) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "openvins_sim_corridor_td25");
  const Dataset d = ReadDataset(dir);
  EXPECT_EQ(d.imu.size(), 116881u);
  EXPECT_EQ(d.frames.size(), 2922u);
  EXPECT_EQ(d.report.features_read, 292174);
  EXPECT_EQ(d.landmarks.size(), 2767u);
  ASSERT_EQ(d.groundtruth.size(), 29221u);
  const GroundTruthSample& g = d.groundtruth[1];
  EXPECT_TRUE(g.has_velocity);
  EXPECT_TRUE(g.has_biases);
  EXPECT_EQ(g.v_G_I, Eigen::Vector3d(0.09545644768, 0.08324074833, -0.08911683347));
  EXPECT_EQ(g.bg_rad_s, Eigen::Vector3d(-4.03787442e-07, 1.987082886e-06, 2.273806581e-07));
  EXPECT_EQ(g.ba_mps2, Eigen::Vector3d(0.0001144235407, -0.0004388895628, -0.0002310381544));
  EXPECT_EQ(d.report.total_skipped(), 0) << AllMessages(d.report);
}

TEST(ReadDataset, OptionsTurnOffOptionalFiles) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "openvins_sim_corridor_td25");
  DatasetReadOptions o;
  o.read_features = false;
  o.read_groundtruth = false;
  o.read_landmarks = false;
  const Dataset d = ReadDataset(dir, o);
  EXPECT_EQ(d.frames.size(), 2922u);
  EXPECT_EQ(d.report.features_read, 0);
  EXPECT_TRUE(d.groundtruth.empty());
  EXPECT_TRUE(d.landmarks.empty());
}

TEST(ReadDataset, AcceptsTheMav0FolderItself) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "euroc_v1_01_tracks");
  const Dataset d = ReadDataset(dir + "/mav0");
  EXPECT_EQ(d.imu.size(), 6001u);
  EXPECT_EQ(d.frames.size(), 601u);
}

// ---- round trips ------------------------------------------------------------------

class RoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(RoundTrip, SharedDatasetReadsBackBitExactly) {
  const std::string name = GetParam();
  std::string dir = testing::RepoDataPath(name);
  if (!InRepository(name)) {
    dir = testing::SharedDataPath(name);
    if (dir.empty()) return;  // skipped, or failed under TDVIO_REQUIRE_DATA (shared_data.h)
  }
  const Dataset original = ReadDataset(dir);
  TempDir tmp;
  ASSERT_FALSE(tmp.path().empty());
  WriteDataset(tmp.path(), original);
  const Dataset back = ReadDataset(tmp.path());
  EXPECT_EQ(back.report.total_skipped(), 0) << AllMessages(back.report);
  ExpectSameData(original, back);
}

INSTANTIATE_TEST_SUITE_P(Shared, RoundTrip,
                         ::testing::Values("euroc_imu_april", "euroc_v1_01_tracks",
                                           "openvins_sim_corridor_td25"));

TEST(RoundTripSynthetic, HardDoublesReadBackBitExactly) {
  sim::SimRng rng = testing::TestRng(42);
  auto mantissa = [&]() { return rng.Uniform(-1.0, 1.0); };
  auto value = [&]() {
    const double m = mantissa();
    const int exponent = static_cast<int>(testing::UniformInt(&rng, -300, 300));
    return std::ldexp(m, exponent / 10 * 3);
  };
  // Three values, drawn in order (the order of constructor arguments is unspecified).
  auto value3 = [&]() {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v(k) = value();
    return v;
  };
  Dataset d;
  int64_t t = -5000;  // negative stamps are legal int64s
  for (int i = 0; i < 500; ++i) {
    ImuSample s;
    s.t_ns = (t += 1 + testing::UniformInt(&rng, 0, 999));
    s.w_I_rad_s = value3();
    s.a_I_mps2 = Eigen::Vector3d(value(), std::numeric_limits<double>::denorm_min(),
                                 -std::numeric_limits<double>::max());
    d.imu.push_back(s);
  }
  for (int i = 0; i < 50; ++i) {
    CameraFrame f;
    f.t_ns = 1000000000LL * i + 7;
    for (int j = 0; j < i % 4; ++j) {  // some frames without features
      FeatureObservation o;
      o.feature_id = (j * 7919 + i) % 100;
      o.uv_px = Eigen::Vector2d(value(), 0.1 + j);
      f.features.push_back(o);
    }
    d.frames.push_back(f);
  }
  for (int i = 0; i < 20; ++i) {
    GroundTruthSample g;
    g.t_ns = 100 * i;
    g.p_G_I = value3();
    Eigen::Vector4d q;
    for (int k = 0; k < 4; ++k) q(k) = mantissa();
    g.q_G_I = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
    g.has_velocity = g.has_biases = true;
    g.v_G_I = value3();
    g.bg_rad_s = value3();
    g.ba_mps2 = value3();
    d.groundtruth.push_back(g);
  }
  for (int i = 0; i < 10; ++i) {
    Landmark lm;
    lm.id = 1000 - 3 * i;  // not sorted: file order is kept
    lm.p_m = value3();
    d.landmarks.push_back(lm);
  }
  TempDir tmp;
  WriteDataset(tmp.path(), d);
  const Dataset back = ReadDataset(tmp.path());
  EXPECT_EQ(back.report.total_skipped(), 0) << AllMessages(back.report);
  ExpectSameData(d, back);
  EXPECT_TRUE(back.has_features);
}

TEST(RoundTripSynthetic, MixedGroundTruthKeepsTheCommonColumns) {
  Dataset d;
  d.imu.resize(2);
  d.imu[1].t_ns = 1;
  d.frames.resize(1);
  d.groundtruth.resize(2);
  d.groundtruth[1].t_ns = 5;
  d.groundtruth[0].has_velocity = true;
  d.groundtruth[0].v_G_I = Eigen::Vector3d(1, 2, 3);
  TempDir tmp;
  WriteDataset(tmp.path(), d);
  const Dataset back = ReadDataset(tmp.path());
  ASSERT_EQ(back.groundtruth.size(), 2u);
  EXPECT_FALSE(back.groundtruth[0].has_velocity);
  EXPECT_FALSE(back.frames.empty());
  EXPECT_FALSE(back.has_features);  // no features written, so no features.csv
  EXPECT_FALSE(csv::IsRegularFile(tmp.File("mav0/cam0/features.csv")));
}

// ---- bad input --------------------------------------------------------------------

const char* kImuHeader =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";

TEST(ReadDatasetBadInput, ImuLinesAreSkippedAndCountedWithFileAndLine) {
  TempDir tmp;
  const std::string imu = tmp.Write("mav0/imu0/data.csv",
                                    std::string(kImuHeader) +
                                        "100,0,0,0,0,0,9.81\n"          // 2 ok
                                        "200,0,0,0,0,9.81\n"            // 3 too few fields
                                        "300,0,0,abc,0,0,9.81\n"        // 4 not a number
                                        "400,0,0,nan,0,0,9.81\n"        // 5 NaN
                                        "500,0,0,0,inf,0,9.81\n"        // 6 inf
                                        "\n"                            // 7 blank: passed over
                                        "600,0,0,0,0,0,9.81\r\n"        // 8 ok (CRLF)
                                        "600,1,0,0,0,0,9.81\n"          // 9 duplicate stamp
                                        "550,1,0,0,0,0,9.81\n"          // 10 backwards
                                        "7x0,1,0,0,0,0,9.81\n"          // 11 bad stamp
                                        "800,0,0,0,0,0,9.81,1\n"        // 12 too many fields
                                        "# comment in the middle\n"     // 13
                                        "900, 0.5 ,0,0,0,0,9.81\n");    // 14 ok (blanks)
  tmp.Write("mav0/cam0/data.csv", "#timestamp [ns],filename\n100,100.png\n");
  const Dataset d = ReadDataset(tmp.path());
  ASSERT_EQ(d.imu.size(), 3u) << AllMessages(d.report);
  EXPECT_EQ(d.imu[1].t_ns, 600);
  EXPECT_EQ(d.imu[2].w_I_rad_s.x(), 0.5);
  EXPECT_EQ(d.report.imu_read, 3);
  EXPECT_EQ(d.report.imu_skipped, 8);
  EXPECT_EQ(d.report.total_skipped(), 8);
  const std::string msgs = AllMessages(d.report);
  for (int line : {3, 4, 5, 6, 9, 10, 11, 12}) {
    EXPECT_TRUE(AnyMessageContains(d.report, imu + ":" + std::to_string(line) + ": "))
        << "line " << line << " in\n" << msgs;
  }
  EXPECT_TRUE(AnyMessageContains(d.report, ":5: field 4: expected a finite number, got 'nan'"))
      << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, ":9: duplicate timestamp 600")) << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, ":10: timestamp 550 goes backwards")) << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, ":3: expected 7 comma-separated fields, got 6"))
      << msgs;
}

TEST(ReadDatasetBadInput, MessagesAreCappedButCountsAreNot) {
  TempDir tmp;
  std::string text = kImuHeader;
  for (int i = 0; i < 50; ++i) text += "bad line\n";
  tmp.Write("mav0/imu0/data.csv", text);
  tmp.Write("mav0/cam0/data.csv", "1,1.png\n");
  DatasetReadOptions o;
  o.max_messages = 10;
  const Dataset d = ReadDataset(tmp.path(), o);
  EXPECT_EQ(d.report.imu_skipped, 50);
  EXPECT_EQ(d.report.messages.size(), 10u);
  EXPECT_EQ(d.report.messages_dropped, 40);
}

TEST(ReadDatasetBadInput, FeaturesOfUnknownFramesAreCountedWhenCam0CsvExists) {
  TempDir tmp;
  tmp.Write("mav0/imu0/data.csv", "1,0,0,0,0,0,9.81\n");
  tmp.Write("mav0/cam0/data.csv",
            "#timestamp [ns],filename\n"
            "100,100.png\n"
            "200,200.png\n"
            "200,200b.png\n"  // 4 duplicate
            "150,150.png\n"   // 5 backwards
            "300,300.png\n"
            "400\n");         // 7 malformed
  const std::string feats = tmp.Write("mav0/cam0/features.csv",
                                      "#t,id,u,v\n"
                                      "100,1,10.5,20.5\n"   // 2
                                      "100,2,11.5,21.5\n"   // 3
                                      "100,2,12.5,22.5\n"   // 4 id repeated in frame
                                      "150,3,1,2\n"         // 5 no such frame
                                      "250,3,1,2\n"         // 6 no such frame
                                      "300,1,nan,2\n"       // 7 NaN
                                      "300,1,5,6\n"         // 8
                                      "200,9,1,1\n"         // 9 backwards
                                      "300,2,5\n");         // 10 malformed
  const Dataset d = ReadDataset(tmp.path());
  ASSERT_EQ(d.frames.size(), 3u);
  EXPECT_EQ(d.report.frames_skipped, 3);
  EXPECT_EQ(d.frames[0].features.size(), 2u);
  EXPECT_TRUE(d.frames[1].features.empty());
  ASSERT_EQ(d.frames[2].features.size(), 1u);
  EXPECT_EQ(d.frames[2].features[0].uv_px, Eigen::Vector2d(5, 6));
  EXPECT_EQ(d.report.features_read, 3);
  EXPECT_EQ(d.report.features_unmatched, 2);
  EXPECT_EQ(d.report.features_skipped, 6);
  const std::string msgs = AllMessages(d.report);
  EXPECT_TRUE(AnyMessageContains(d.report, feats + ":5: timestamp 150 is not a frame"))
      << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, feats + ":4: feature id 2 repeated")) << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, feats + ":9: timestamp 200 goes backwards"))
      << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, "cam0/data.csv:4: duplicate timestamp 200"))
      << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, "cam0/data.csv:7: expected 2")) << msgs;
  EXPECT_FALSE(d.has_images);
  EXPECT_TRUE(d.frames[0].image_path.empty());
}

TEST(ReadDatasetBadInput, FramesAreMadeFromFeaturesWhenCam0CsvIsAbsent) {
  TempDir tmp;
  tmp.Write("mav0/imu0/data.csv", "1,0,0,0,0,0,9.81\n");
  tmp.Write("mav0/cam0/features.csv",
            "100,1,10,20\n"
            "100,2,11,21\n"
            "250,3,1,2\n"
            "250,4,1,2\n"
            "300,1,5,6\n");
  const Dataset d = ReadDataset(tmp.path());
  ASSERT_EQ(d.frames.size(), 3u);
  EXPECT_EQ(d.frames[1].t_ns, 250);
  EXPECT_EQ(d.frames[1].features.size(), 2u);
  EXPECT_EQ(d.report.frames_read, 3);
  EXPECT_EQ(d.report.features_read, 5);
  EXPECT_EQ(d.report.total_skipped(), 0);
}

TEST(ReadDatasetBadInput, GroundTruthAndLandmarkLines) {
  TempDir tmp;
  tmp.Write("mav0/imu0/data.csv", "1,0,0,0,0,0,9.81\n");
  tmp.Write("mav0/cam0/data.csv", "1,1.png\n");
  const std::string gt = tmp.Write("mav0/state_groundtruth_estimate0/data.csv",
                                   "#t,p,q\n"
                                   "10,1,2,3,1,0,0,0\n"                      // 2 ok
                                   "20,1,2,3,1,0,0,0,1,2,3,0,0,0,0,0,0\n"    // 3 other width
                                   "30,1,2,3,0.5,0,0,0\n"                    // 4 |q| = 0.5
                                   "40,1,2,3,0,0,0,1\n"                      // 5 ok
                                   "40,1,2,3,0,0,0,1\n"                      // 6 duplicate
                                   "50,1,2,3,0,1,0\n");                      // 7 too few
  const std::string lm = tmp.Write("landmarks.csv",
                                   "#id,x,y,z\n"
                                   "5,1,2,3\n"
                                   "5,4,5,6\n"       // 3 repeated id
                                   "6,1,inf,3\n"     // 4 inf
                                   "2,1,2,3\n");
  const Dataset d = ReadDataset(tmp.path());
  ASSERT_EQ(d.groundtruth.size(), 2u);
  EXPECT_EQ(d.report.groundtruth_skipped, 4);
  ASSERT_EQ(d.landmarks.size(), 2u);
  EXPECT_EQ(d.landmarks[1].id, 2);
  EXPECT_EQ(d.report.landmarks_skipped, 2);
  const std::string msgs = AllMessages(d.report);
  EXPECT_TRUE(AnyMessageContains(d.report, gt + ":3: expected 8 comma-separated fields"))
      << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, gt + ":4: quaternion")) << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, gt + ":6: duplicate timestamp 40")) << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, gt + ":7: expected 8")) << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, lm + ":3: landmark id 5 repeated")) << msgs;
  EXPECT_TRUE(AnyMessageContains(d.report, lm + ":4: field 3: expected a finite number"))
      << msgs;
}

/// Runs f, expects an InputError whose message contains every needle.
template <typename F>
void ExpectInputError(F f, std::initializer_list<std::string> needles) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    for (const std::string& n : needles) {
      EXPECT_NE(std::string(e.what()).find(n), std::string::npos)
          << "'" << n << "' not in: " << e.what();
    }
  }
}

TEST(ReadDatasetBadInput, MissingFilesThrowInputErrorNamingThem) {
  TempDir tmp;
  ExpectInputError([&] { ReadDataset(tmp.File("nope")); }, {tmp.File("nope"), "does not exist"});
  tmp.Write("mav0/cam0/data.csv", "1,1.png\n");
  ExpectInputError([&] { ReadDataset(tmp.path()); }, {"mav0/imu0/data.csv", "missing"});
  tmp.Write("mav0/imu0/data.csv", "1,0,0,0,0,0,9.81\n");
  std::filesystem::remove(tmp.File("mav0/cam0/data.csv"));
  ExpectInputError([&] { ReadDataset(tmp.path()); },
                   {"mav0/cam0", "neither data.csv nor features.csv"});
  DatasetReadOptions o;
  o.imu = "imu1";
  ExpectInputError([&] { ReadDataset(tmp.path(), o); }, {"imu1/data.csv"});
}

TEST(ReadDatasetBadInput, InvalidOptionsAreRefused) {
  TempDir tmp;
  tmp.Write("mav0/imu0/data.csv", "1,0,0,0,0,0,9.81\n");
  tmp.Write("mav0/cam0/data.csv", "1,1.png\n");
  DatasetReadOptions o;
  EXPECT_EQ(o.validate(), "");
  o.max_messages = -1;
  EXPECT_NE(o.validate(), "");
  ExpectInputError([&] { ReadDataset(tmp.path(), o); }, {"DatasetReadOptions", "max_messages"});
  o = DatasetReadOptions();
  o.camera = "";
  ExpectInputError([&] { ReadDataset(tmp.path(), o); }, {"DatasetReadOptions", "camera"});
  const Dataset d = ReadDataset(tmp.path());
  EXPECT_EQ(d.report.summary(),
            "imu 1 read, 0 skipped; frames 1 read, 0 skipped; features 0 read, 0 skipped; "
            "landmarks 0 read, 0 skipped; groundtruth 0 read, 0 skipped");
}

TEST(WriteDatasetBadInput, DataThatWouldNotReadBackIsRefused) {
  TempDir tmp;
  Dataset good;
  good.imu.resize(2);
  good.imu[1].t_ns = 10;
  good.frames.resize(1);
  good.frames[0].features.resize(2);
  good.frames[0].features[1].feature_id = 1;
  good.landmarks.resize(1);
  good.groundtruth.resize(1);
  WriteDataset(tmp.File("good"), good);
  EXPECT_EQ(ReadDataset(tmp.File("good")).report.total_skipped(), 0);

  Dataset d = good;
  d.imu[1].t_ns = 0;
  ExpectInputError([&] { WriteDataset(tmp.File("a"), d); }, {"imu[1]", "not increasing"});
  EXPECT_FALSE(csv::IsDirectory(tmp.File("a")));  // nothing written
  d = good;
  d.imu[0].a_I_mps2.x() = std::numeric_limits<double>::quiet_NaN();
  ExpectInputError([&] { WriteDataset(tmp.File("b"), d); }, {"imu[0]", "non-finite"});
  d = good;
  d.frames[0].features[1].feature_id = 0;
  ExpectInputError([&] { WriteDataset(tmp.File("c"), d); }, {"frames[0]", "feature id 0 repeated"});
  d = good;
  d.landmarks.push_back(d.landmarks[0]);
  ExpectInputError([&] { WriteDataset(tmp.File("d"), d); }, {"landmarks[1]", "repeated"});
  d = good;
  d.groundtruth[0].q_G_I.coeffs() *= 2.0;
  ExpectInputError([&] { WriteDataset(tmp.File("e"), d); }, {"groundtruth[0]", "quaternion"});
}

TEST(WriteDatasetBadInput, UnwritableFolderThrowsInputError) {
  TempDir tmp;
  tmp.Write("file", "x");
  Dataset d;
  ExpectInputError([&] { WriteDataset(tmp.File("file/sub"), d); }, {"file"});
}

}  // namespace
}  // namespace tdvio
