// The LCM messages (lcm/*.lcm) and their checked decoding (src/lcm/messages.h): every type
// round-trips exactly, and every kind of damage is caught with its cause, never a crash or a
// huge allocation.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "lcm/messages.h"

namespace tdvio {
namespace {

ImuSample Imu() {
  ImuSample s;
  s.t_ns = 1403715273262142976;
  s.w_I_rad_s = Eigen::Vector3d(0.1, -0.2, 0.3);
  s.a_I_mps2 = Eigen::Vector3d(9.7, 0.01, -0.5);
  return s;
}

std::vector<FeatureObservation> Features(int n) {
  std::vector<FeatureObservation> f;
  for (int i = 0; i < n; ++i) {
    FeatureObservation o;
    o.feature_id = 4 * i + 1;
    o.uv_px = Eigen::Vector2d(10.25 + i, 400.5 - 0.125 * i);
    f.push_back(o);
  }
  return f;
}

// A 7x5 image inside a wider buffer (row stride 12 > width).
cv::Mat StridedImage() {
  cv::Mat buffer(5, 12, CV_8UC1);
  for (int r = 0; r < 5; ++r) {
    for (int c = 0; c < 12; ++c) buffer.at<uint8_t>(r, c) = static_cast<uint8_t>(17 * r + c);
  }
  return buffer(cv::Rect(2, 0, 7, 5));
}

// Overwrites the big-endian int32 at `offset`.
void PutInt32(std::vector<uint8_t>* b, size_t offset, int32_t v) {
  const uint32_t u = static_cast<uint32_t>(v);
  for (int i = 0; i < 4; ++i) (*b)[offset + i] = static_cast<uint8_t>(u >> (24 - 8 * i));
}

TEST(LcmMessages, ImuRoundTripIsExact) {
  const std::vector<uint8_t> bytes = Encode(ImuMessage(Imu()));
  ImuSample back;
  ASSERT_EQ(DecodeImu(bytes.data(), static_cast<int>(bytes.size()), &back), DecodeError::kNone);
  EXPECT_EQ(back.t_ns, Imu().t_ns);
  EXPECT_EQ(back.w_I_rad_s, Imu().w_I_rad_s);
  EXPECT_EQ(back.a_I_mps2, Imu().a_I_mps2);
}

TEST(LcmMessages, FeaturesRoundTripIsExactIncludingAnEmptyFrame) {
  for (int n : {0, 1, 140}) {
    const std::vector<uint8_t> bytes = Encode(FeaturesMessage(42, Features(n)));
    int64_t t = 0;
    std::vector<FeatureObservation> back;
    ASSERT_EQ(DecodeFeatures(bytes.data(), static_cast<int>(bytes.size()), &t, &back),
              DecodeError::kNone) << n;
    EXPECT_EQ(t, 42);
    ASSERT_EQ(back.size(), static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      EXPECT_EQ(back[i].feature_id, Features(n)[i].feature_id);
      EXPECT_EQ(back[i].uv_px, Features(n)[i].uv_px);
    }
  }
}

TEST(LcmMessages, ImageRoundTripKeepsPixelsAcrossTheStride) {
  const cv::Mat img = StridedImage();
  const image_t msg = ImageMessage(7, img);
  EXPECT_EQ(msg.row_stride, 12);
  EXPECT_EQ(msg.width, 7);
  const std::vector<uint8_t> bytes = Encode(msg);
  int64_t t = 0;
  cv::Mat back;
  ASSERT_EQ(DecodeImage(bytes.data(), static_cast<int>(bytes.size()), &t, &back),
            DecodeError::kNone);
  EXPECT_EQ(t, 7);
  ASSERT_EQ(back.type(), CV_8UC1);
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(cv::countNonZero(back != img), 0);
  EXPECT_THROW(ImageMessage(7, cv::Mat(3, 3, CV_8UC3)), InputError);
}

TEST(LcmMessages, EstimateCarriesStateCalibrationSigmasAndCovariance) {
  StreamOutput o;
  o.has_estimate = true;
  o.frame.t_cam_ns = 1000;
  o.frame.status = FrameStatus::kUpdated;
  o.estimate.t_ns = 1500;
  o.estimate.td_s = 0.012;
  o.estimate.p_C_I = Eigen::Vector3d(0.1, 0.2, 0.3);
  o.estimate.q_C_I = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()));
  o.estimate.P.setIdentity();
  o.estimate.P(EstimateSnapshot::kTd, EstimateSnapshot::kTd) = 4e-6;
  o.estimate.P(EstimateSnapshot::kPCI + 1, EstimateSnapshot::kPCI + 1) = 9e-6;
  o.estimate.P(2, 5) = 0.25;
  const std::vector<uint8_t> bytes = Encode(EstimateMessage(o));
  estimate_t m;
  ASSERT_EQ(DecodeEstimate(bytes.data(), static_cast<int>(bytes.size()), &m), DecodeError::kNone);
  EXPECT_TRUE(m.has_estimate);
  EXPECT_EQ(m.t_ns, 1500);
  EXPECT_EQ(m.t_cam_ns, 1000);
  EXPECT_EQ(m.frame_status, "updated");
  EXPECT_EQ(m.td_s, 0.012);
  EXPECT_DOUBLE_EQ(m.td_sigma_s, 0.002);
  EXPECT_DOUBLE_EQ(m.T_cam_imu_sigma_trans_m[1], 0.003);
  EXPECT_DOUBLE_EQ(m.q_C_I[0], o.estimate.q_C_I.w());
  EXPECT_DOUBLE_EQ(m.q_C_I[3], o.estimate.q_C_I.z());
  EXPECT_EQ(m.cov_dim, EstimateSnapshot::kSnapshotDim);
  EXPECT_EQ(m.covariance[2][5], 0.25);
  EXPECT_EQ(m.covariance[5][2], 0.0);  // row-major, not symmetrised
  // A frame without an estimate: the status only.
  StreamOutput none;
  none.frame.status = FrameStatus::kNotInitialized;
  none.frame.message = "static init: collecting";
  const estimate_t n = EstimateMessage(none);
  EXPECT_FALSE(n.has_estimate);
  EXPECT_EQ(n.cov_dim, 0);
  EXPECT_EQ(n.frame_message, "static init: collecting");
}

TEST(LcmMessages, EveryDamagedImuMessageIsCaughtWithItsCause) {
  const std::vector<uint8_t> good = Encode(ImuMessage(Imu()));
  ImuSample s;
  for (size_t n = 0; n < good.size(); ++n) {  // every truncation
    const DecodeError e = DecodeImu(good.data(), static_cast<int>(n), &s);
    EXPECT_EQ(e, DecodeError::kTruncated) << n;
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_EQ(DecodeImu(longer.data(), static_cast<int>(longer.size()), &s), DecodeError::kWrongSize);
  std::vector<uint8_t> hash = good;
  hash[3] ^= 0x10;
  EXPECT_EQ(DecodeImu(hash.data(), static_cast<int>(hash.size()), &s), DecodeError::kWrongType);
  // Another type's message on the IMU channel.
  const std::vector<uint8_t> other = Encode(FeaturesMessage(1, Features(2)));
  EXPECT_EQ(DecodeImu(other.data(), static_cast<int>(other.size()), &s), DecodeError::kWrongType);
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    imu_sample_t m = ImuMessage(Imu());
    m.a_I_mps2[2] = bad;
    const std::vector<uint8_t> b = Encode(m);
    EXPECT_EQ(DecodeImu(b.data(), static_cast<int>(b.size()), &s), DecodeError::kNonFinite);
  }
  EXPECT_EQ(DecodeImu(nullptr, 0, &s), DecodeError::kTruncated);
}

TEST(LcmMessages, DamagedFeaturesAreCaughtBeforeAnyAllocation) {
  const std::vector<uint8_t> good = Encode(FeaturesMessage(5, Features(3)));
  int64_t t = 0;
  std::vector<FeatureObservation> f;
  for (size_t n = 0; n < good.size(); ++n) {
    EXPECT_EQ(DecodeFeatures(good.data(), static_cast<int>(n), &t, &f), DecodeError::kTruncated) << n;
  }
  std::vector<uint8_t> b = good;
  PutInt32(&b, 16, -1);  // negative count
  EXPECT_EQ(DecodeFeatures(b.data(), static_cast<int>(b.size()), &t, &f), DecodeError::kWrongSize);
  PutInt32(&b, 16, std::numeric_limits<int32_t>::max());  // a count no message holds
  EXPECT_EQ(DecodeFeatures(b.data(), static_cast<int>(b.size()), &t, &f), DecodeError::kTruncated);
  PutInt32(&b, 16, 2);  // fewer than the bytes hold
  EXPECT_EQ(DecodeFeatures(b.data(), static_cast<int>(b.size()), &t, &f), DecodeError::kWrongSize);
  features_t m = FeaturesMessage(5, Features(3));
  m.v_px[2] = std::nan("");
  b = Encode(m);
  EXPECT_EQ(DecodeFeatures(b.data(), static_cast<int>(b.size()), &t, &f), DecodeError::kNonFinite);
  EXPECT_TRUE(f.empty());
  b = good;
  b[0] ^= 0xFF;
  EXPECT_EQ(DecodeFeatures(b.data(), static_cast<int>(b.size()), &t, &f), DecodeError::kWrongType);
}

TEST(LcmMessages, DamagedImagesAreCaughtWithTheirCause) {
  const image_t good_msg = ImageMessage(9, StridedImage());
  const std::vector<uint8_t> good = Encode(good_msg);
  int64_t t = 0;
  cv::Mat img;
  auto decode = [&](const std::vector<uint8_t>& b) {
    return DecodeImage(b.data(), static_cast<int>(b.size()), &t, &img);
  };
  for (size_t n = 0; n < good.size(); ++n) {
    EXPECT_EQ(DecodeImage(good.data(), static_cast<int>(n), &t, &img), DecodeError::kTruncated) << n;
  }
  // The encoding's length (at byte 28): 0, negative, or beyond the message.
  for (int32_t len : {0, -5}) {
    std::vector<uint8_t> b = good;
    PutInt32(&b, 28, len);
    EXPECT_EQ(decode(b), DecodeError::kWrongSize) << len;
  }
  std::vector<uint8_t> b = good;
  PutInt32(&b, 28, 1 << 30);
  EXPECT_EQ(decode(b), DecodeError::kTruncated);
  // data_size (after "mono8\0": 28 + 4 + 6) negative or huge.
  b = good;
  PutInt32(&b, 38, -1);
  EXPECT_EQ(decode(b), DecodeError::kWrongSize);
  PutInt32(&b, 38, std::numeric_limits<int32_t>::max());
  EXPECT_EQ(decode(b), DecodeError::kTruncated);
  // Sizes that disagree: stride below width, data not stride x height, empty image.
  image_t m = good_msg;
  m.row_stride = 6;
  EXPECT_EQ(decode(Encode(m)), DecodeError::kWrongSize);
  m = good_msg;
  m.height = 4;
  EXPECT_EQ(decode(Encode(m)), DecodeError::kWrongSize);
  m = good_msg;
  m.width = 0;
  EXPECT_EQ(decode(Encode(m)), DecodeError::kWrongSize);
  m = good_msg;
  m.encoding = "rgb8";
  EXPECT_EQ(decode(Encode(m)), DecodeError::kBadEncoding);
  b = good;
  b.push_back(1);
  EXPECT_EQ(decode(b), DecodeError::kWrongSize);
  EXPECT_EQ(decode(Encode(ImuMessage(Imu()))), DecodeError::kWrongType);
}

TEST(LcmMessages, CountersCountEachCause) {
  DecodeCounters c;
  for (DecodeError e : {DecodeError::kNone, DecodeError::kTruncated, DecodeError::kTruncated,
                        DecodeError::kWrongType, DecodeError::kWrongSize, DecodeError::kNonFinite,
                        DecodeError::kBadEncoding}) {
    c.Count(e);
  }
  EXPECT_EQ(c.truncated, 2);
  EXPECT_EQ(c.wrong_type, 1);
  EXPECT_EQ(c.wrong_size, 1);
  EXPECT_EQ(c.non_finite, 1);
  EXPECT_EQ(c.bad_encoding, 1);
  EXPECT_EQ(c.total(), 6);
  EXPECT_STREQ(DecodeErrorName(DecodeError::kWrongType), "wrong_type");
}

}  // namespace
}  // namespace tdvio
