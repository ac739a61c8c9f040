#include "lcm/messages.h"

#include <cmath>
#include <cstring>
#include <exception>

#include "tdvio/core/error.h"
#include "tdvio/filter/frame_result.h"

namespace tdvio {

namespace {

constexpr int kHashBytes = 8;

// A big-endian int32 at `offset` of `data` (LCM's wire order); the caller checked the size.
int32_t ReadInt32(const void* data, int offset) {
  const uint8_t* p = static_cast<const uint8_t*>(data) + offset;
  const uint32_t v = (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) |
                     uint32_t{p[3]};
  int32_t out;
  std::memcpy(&out, &v, sizeof out);
  return out;
}

// The 8-byte fingerprint at the start of every message.
template <class Msg>
DecodeError CheckHash(const void* data, int size) {
  if (data == nullptr || size < kHashBytes) return DecodeError::kTruncated;
  int64_t hash = 0;
  if (__int64_t_decode_array(data, 0, size, &hash, 1) != kHashBytes ||
      hash != Msg::getHash()) {
    return DecodeError::kWrongType;
  }
  return DecodeError::kNone;
}

// The fingerprint check, then the generated decoder, whose length must be the message's.
// `expected_size` < 0: not known in advance (no pre-check of the total size).
template <class Msg>
DecodeError DecodeChecked(const void* data, int size, int64_t expected_size, Msg* msg) {
  const DecodeError hash = CheckHash<Msg>(data, size);
  if (hash != DecodeError::kNone) return hash;
  if (expected_size >= 0 && size < expected_size) return DecodeError::kTruncated;
  if (expected_size >= 0 && size > expected_size) return DecodeError::kWrongSize;
  int used = -1;
  try {
    used = msg->decode(data, 0, size);
  } catch (const std::exception&) {  // a length field that no allocation can satisfy
    return DecodeError::kWrongSize;
  }
  if (used < 0) return DecodeError::kTruncated;
  if (used != size) return DecodeError::kWrongSize;
  return DecodeError::kNone;
}

bool Finite(const double* v, int n) {
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) return false;
  }
  return true;
}

void PutQuaternion(const Eigen::Quaterniond& q, double* wxyz) {
  wxyz[0] = q.w();
  wxyz[1] = q.x();
  wxyz[2] = q.y();
  wxyz[3] = q.z();
}

void PutVector(const Eigen::Vector3d& v, double* out) {
  for (int i = 0; i < 3; ++i) out[i] = v[i];
}

}  // namespace

const char* DecodeErrorName(DecodeError e) {
  switch (e) {
    case DecodeError::kNone: return "ok";
    case DecodeError::kTruncated: return "truncated";
    case DecodeError::kWrongType: return "wrong_type";
    case DecodeError::kWrongSize: return "wrong_size";
    case DecodeError::kNonFinite: return "non_finite";
    case DecodeError::kBadEncoding: return "bad_encoding";
  }
  return "?";
}

void DecodeCounters::Count(DecodeError e) {
  switch (e) {
    case DecodeError::kNone: break;
    case DecodeError::kTruncated: ++truncated; break;
    case DecodeError::kWrongType: ++wrong_type; break;
    case DecodeError::kWrongSize: ++wrong_size; break;
    case DecodeError::kNonFinite: ++non_finite; break;
    case DecodeError::kBadEncoding: ++bad_encoding; break;
  }
}

DecodeError DecodeImu(const void* data, int size, ImuSample* sample) {
  imu_sample_t msg;
  const DecodeError e = DecodeChecked(data, size, msg.getEncodedSize(), &msg);
  if (e != DecodeError::kNone) return e;
  if (!Finite(msg.w_I_rad_s, 3) || !Finite(msg.a_I_mps2, 3)) return DecodeError::kNonFinite;
  sample->t_ns = msg.t_ns;
  sample->w_I_rad_s = Eigen::Vector3d(msg.w_I_rad_s[0], msg.w_I_rad_s[1], msg.w_I_rad_s[2]);
  sample->a_I_mps2 = Eigen::Vector3d(msg.a_I_mps2[0], msg.a_I_mps2[1], msg.a_I_mps2[2]);
  return DecodeError::kNone;
}

DecodeError DecodeFeatures(const void* data, int size, int64_t* t_ns,
                           std::vector<FeatureObservation>* observations) {
  // hash, t_ns (8), num_features (4), then 8 + 8 + 8 bytes per feature.
  constexpr int kCountOffset = kHashBytes + 8;
  const DecodeError hash = CheckHash<features_t>(data, size);
  if (hash != DecodeError::kNone) return hash;
  if (size < kCountOffset + 4) return DecodeError::kTruncated;
  const int32_t n = ReadInt32(data, kCountOffset);
  if (n < 0) return DecodeError::kWrongSize;
  features_t msg;
  const DecodeError e = DecodeChecked(data, size, kCountOffset + 4 + 24 * int64_t{n}, &msg);
  if (e != DecodeError::kNone) return e;
  observations->clear();
  observations->reserve(static_cast<size_t>(n));
  for (int32_t i = 0; i < n; ++i) {
    if (!std::isfinite(msg.u_px[i]) || !std::isfinite(msg.v_px[i])) {
      observations->clear();
      return DecodeError::kNonFinite;
    }
    FeatureObservation o;
    o.feature_id = msg.feature_id[i];
    o.uv_px = Eigen::Vector2d(msg.u_px[i], msg.v_px[i]);
    observations->push_back(o);
  }
  *t_ns = msg.t_ns;
  return DecodeError::kNone;
}

DecodeError DecodeImage(const void* data, int size, int64_t* t_ns, cv::Mat* gray) {
  // hash, t_ns (8), width, height, row_stride (4 each), encoding (int32 length with its
  // NUL, bytes), data_size (4), data.
  constexpr int kEncodingOffset = kHashBytes + 8 + 12;
  const DecodeError hash = CheckHash<image_t>(data, size);
  if (hash != DecodeError::kNone) return hash;
  if (size < kEncodingOffset + 4) return DecodeError::kTruncated;
  const int32_t encoding_len = ReadInt32(data, kEncodingOffset);
  if (encoding_len < 1) return DecodeError::kWrongSize;
  const int64_t size_offset = kEncodingOffset + 4 + int64_t{encoding_len};
  if (size < size_offset + 4) return DecodeError::kTruncated;
  const int32_t data_size = ReadInt32(data, static_cast<int>(size_offset));
  if (data_size < 0) return DecodeError::kWrongSize;
  image_t msg;
  const DecodeError e = DecodeChecked(data, size, size_offset + 4 + data_size, &msg);
  if (e != DecodeError::kNone) return e;
  if (msg.encoding != "mono8") return DecodeError::kBadEncoding;
  if (msg.width <= 0 || msg.height <= 0 || msg.row_stride < msg.width ||
      int64_t{msg.row_stride} * msg.height != int64_t{msg.data_size}) {
    return DecodeError::kWrongSize;
  }
  // The rows of the message (stride kept), copied into a continuous image.
  const cv::Mat view(msg.height, msg.width, CV_8UC1, msg.data.data(),
                     static_cast<size_t>(msg.row_stride));
  *gray = view.clone();
  *t_ns = msg.t_ns;
  return DecodeError::kNone;
}

DecodeError DecodeEstimate(const void* data, int size, estimate_t* msg) {
  return DecodeChecked(data, size, -1, msg);
}
DecodeError DecodeImuRate(const void* data, int size, imu_rate_t* msg) {
  return DecodeChecked(data, size, -1, msg);
}
DecodeError DecodeStatus(const void* data, int size, status_t* msg) {
  return DecodeChecked(data, size, -1, msg);
}

imu_sample_t ImuMessage(const ImuSample& sample) {
  imu_sample_t m;
  m.t_ns = sample.t_ns;
  PutVector(sample.w_I_rad_s, m.w_I_rad_s);
  PutVector(sample.a_I_mps2, m.a_I_mps2);
  return m;
}

features_t FeaturesMessage(int64_t t_ns, const std::vector<FeatureObservation>& observations) {
  features_t m;
  m.t_ns = t_ns;
  m.num_features = static_cast<int32_t>(observations.size());
  for (const FeatureObservation& o : observations) {
    m.feature_id.push_back(o.feature_id);
    m.u_px.push_back(o.uv_px.x());
    m.v_px.push_back(o.uv_px.y());
  }
  return m;
}

image_t ImageMessage(int64_t t_ns, const cv::Mat& gray) {
  if (gray.type() != CV_8UC1 || gray.empty()) {
    throw InputError("ImageMessage: expected a non-empty 8-bit single-channel image");
  }
  image_t m;
  m.t_ns = t_ns;
  m.width = gray.cols;
  m.height = gray.rows;
  m.row_stride = static_cast<int32_t>(gray.step[0]);
  m.encoding = "mono8";
  m.data_size = m.row_stride * m.height;
  m.data.assign(gray.data, gray.data + m.data_size);
  return m;
}

estimate_t EstimateMessage(const StreamOutput& output) {
  estimate_t m{};
  const EstimateSnapshot& s = output.estimate;
  m.t_cam_ns = output.frame.t_cam_ns;
  m.frame_status = FrameStatusName(output.frame.status);
  m.frame_message = output.frame.message;
  m.has_estimate = output.has_estimate;
  m.lost = output.health.lost;
  m.identifiability = IdentifiabilityName(output.identifiability.status);
  m.q_G_I[0] = 1.0;
  m.q_C_I[0] = 1.0;
  m.cov_dim = 0;
  if (!output.has_estimate) return m;
  m.t_ns = s.t_ns;
  PutQuaternion(s.q_G_I, m.q_G_I);
  PutVector(s.p_G_I, m.p_G_I);
  PutVector(s.v_G_I, m.v_G_I);
  PutVector(s.bg_rad_s, m.bg_rad_s);
  PutVector(s.ba_mps2, m.ba_mps2);
  m.td_s = s.td_s;
  m.td_sigma_s = s.sigma_td_s();
  PutQuaternion(s.q_C_I, m.q_C_I);
  PutVector(s.p_C_I, m.p_C_I);
  PutVector(s.sigma_phi_C_rad(), m.T_cam_imu_sigma_rot_rad);
  PutVector(s.sigma_p_C_I_m(), m.T_cam_imu_sigma_trans_m);
  constexpr int n = EstimateSnapshot::kSnapshotDim;
  m.cov_dim = n;
  m.covariance.assign(n, std::vector<double>(n));
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) m.covariance[r][c] = s.P(r, c);
  }
  return m;
}

imu_rate_t ImuRateMessage(const ImuRateState& state) {
  imu_rate_t m{};
  m.t_ns = state.t_ns;
  m.base_t_ns = state.base_t_ns;
  m.valid = state.valid;
  PutQuaternion(state.q_G_I, m.q_G_I);
  PutVector(state.p_G_I, m.p_G_I);
  PutVector(state.v_G_I, m.v_G_I);
  PutVector(state.bg_rad_s, m.bg_rad_s);
  PutVector(state.ba_mps2, m.ba_mps2);
  PutVector(state.w_I_rad_s, m.w_I_rad_s);
  return m;
}

}  // namespace tdvio
