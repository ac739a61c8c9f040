#include "eval/feature_renoise.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "camera/camera_model.h"
#include "math/so3.h"
#include "pipeline/replay.h"
#include "sim/random.h"

namespace tdvio {
namespace eval {

namespace {

std::string Where(const Dataset& dataset) {
  return dataset.root.empty() ? std::string("dataset") : dataset.root;
}

bool AllFinite(const Eigen::Isometry3d& T) { return T.matrix().allFinite(); }

// T_G_I at t_ns from the ground truth (sorted, strictly increasing stamps); false outside.
bool InterpolatePose(const std::vector<GroundTruthSample>& gt, int64_t t_ns,
                     GroundTruthInterpolation interpolation, Eigen::Isometry3d* T_G_I) {
  if (gt.empty() || t_ns < gt.front().t_ns || t_ns > gt.back().t_ns) return false;
  const auto it = std::lower_bound(
      gt.begin(), gt.end(), t_ns, [](const GroundTruthSample& s, int64_t t) { return s.t_ns < t; });
  const size_t b = static_cast<size_t>(it - gt.begin());  // first sample at or after t
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
  if (interpolation == GroundTruthInterpolation::kCubic && gt[b].t_ns != t_ns && b >= 2 &&
      b + 1 < gt.size()) {
    // 4-point Lagrange through samples a-1, a, b, b+1 (a = b-1), times relative to t so the
    // weights are exact: l_k(0) = prod_{m != k} (0 - t_m) / (t_k - t_m).
    const size_t a = b - 1;
    const Eigen::Quaterniond q_a = gt[a].q_G_I.normalized();
    double t_s[4];
    for (int k = 0; k < 4; ++k) t_s[k] = DtSeconds(gt[a - 1 + k].t_ns, t_ns);
    p.setZero();
    Eigen::Vector3d phi = Eigen::Vector3d::Zero();  // q(t) = q_a Exp(phi)
    for (int k = 0; k < 4; ++k) {
      double w = 1.0;
      for (int m = 0; m < 4; ++m) {
        if (m != k) w *= -t_s[m] / (t_s[k] - t_s[m]);
      }
      const GroundTruthSample& g = gt[a - 1 + k];
      p += w * g.p_G_I;
      phi += w * so3::LogQuat(q_a.conjugate() * g.q_G_I.normalized());
    }
    q = (q_a * so3::ExpQuat(phi)).normalized();
  } else {
    GroundTruthSample s;
    if (!InterpolateGroundTruth(gt, t_ns, &s)) return false;
    p = s.p_G_I;
    q = s.q_G_I.normalized();  // file quaternions are unit to ~1e-10 only
  }
  *T_G_I = Eigen::Isometry3d::Identity();
  T_G_I->linear() = q.toRotationMatrix();
  T_G_I->translation() = p;
  return true;
}

}  // namespace

std::string FeatureTruthOptions::validate() const {
  if (!AllFinite(T_G_B)) return "T_G_B must be finite";
  const Eigen::Matrix3d R = T_G_B.linear();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9) || R.determinant() <= 0) {
    return "T_G_B's rotation must be a rotation matrix";
  }
  if (!(min_depth_m > 0) || !std::isfinite(min_depth_m)) return "min_depth_m must be > 0";
  return "";
}

TruePixels ComputeTruePixels(const Dataset& dataset, const CameraImuCalibration& truth,
                             const CameraIntrinsics& intrinsics,
                             const FeatureTruthOptions& options) {
  const std::string why = options.validate();
  if (!why.empty()) throw InputError("feature truth options: " + why);
  int64_t n_obs = 0;
  for (const CameraFrame& f : dataset.frames) n_obs += static_cast<int64_t>(f.features.size());
  if (n_obs == 0) {
    throw InputError(Where(dataset) +
                     "/mav0/cam0/features.csv: no feature observations to compare or re-noise");
  }
  if (dataset.landmarks.empty()) {
    throw InputError(Where(dataset) +
                     "/landmarks.csv: no landmarks; the true pixels need the true landmark "
                     "positions (id,x,y,z)");
  }
  if (dataset.groundtruth.empty()) {
    throw InputError(Where(dataset) +
                     "/mav0/state_groundtruth_estimate0/data.csv: no ground truth; the true "
                     "pixels need the true IMU poses");
  }
  if (!truth.q_C_I.coeffs().allFinite() || !truth.p_C_I.allFinite() ||
      !std::isfinite(truth.td_s)) {
    throw InputError("true calibration: T_cam_imu and timeshift_cam_imu must be finite");
  }
  const CameraModel camera(intrinsics);  // throws InputError for bad intrinsics

  std::unordered_map<int64_t, Eigen::Vector3d> p_G_of;
  p_G_of.reserve(dataset.landmarks.size());
  for (const Landmark& l : dataset.landmarks) p_G_of[l.id] = options.T_G_B * l.p_m;

  Eigen::Isometry3d T_C_I = Eigen::Isometry3d::Identity();
  T_C_I.linear() = truth.q_C_I.normalized().toRotationMatrix();
  T_C_I.translation() = truth.p_C_I;
  const int64_t td_ns = SecondsToNs(truth.td_s);
  const Eigen::Vector2d nan2 = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());

  TruePixels out;
  out.uv_px.resize(dataset.frames.size());
  out.status.resize(dataset.frames.size());
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    const CameraFrame& frame = dataset.frames[i];
    std::vector<Eigen::Vector2d>& uv = out.uv_px[i];
    std::vector<TruePixelStatus>& st = out.status[i];
    uv.assign(frame.features.size(), nan2);
    st.assign(frame.features.size(), TruePixelStatus::kOk);
    out.observations += static_cast<int64_t>(frame.features.size());
    if (frame.features.empty()) continue;
    // The image stamped t_cam was taken at IMU time t_cam + td (Li & Mourikis eq. 1).
    Eigen::Isometry3d T_G_I;
    const bool have_pose = InterpolatePose(dataset.groundtruth, frame.t_ns + td_ns,
                                           options.interpolation, &T_G_I);
    const Eigen::Isometry3d T_C_G = have_pose ? T_C_I * T_G_I.inverse() : T_C_I;
    for (size_t j = 0; j < frame.features.size(); ++j) {
      const auto it = p_G_of.find(frame.features[j].feature_id);
      if (it == p_G_of.end()) {
        st[j] = TruePixelStatus::kNoLandmark;
        ++out.no_landmark;
        continue;
      }
      if (!have_pose) {
        st[j] = TruePixelStatus::kNoGroundTruth;
        ++out.no_groundtruth;
        continue;
      }
      Eigen::Vector2d z;
      if (!camera.Project(T_C_G * it->second, &z, nullptr, options.min_depth_m) ||
          !z.allFinite()) {
        st[j] = TruePixelStatus::kProjectionFailed;
        ++out.projection_failed;
        continue;
      }
      uv[j] = z;
      ++out.ok;
    }
  }
  return out;
}

namespace {

void CheckShapes(const Dataset& dataset, const TruePixels& truth) {
  bool same = truth.uv_px.size() == dataset.frames.size() &&
              truth.status.size() == dataset.frames.size();
  for (size_t i = 0; same && i < dataset.frames.size(); ++i) {
    same = truth.uv_px[i].size() == dataset.frames[i].features.size() &&
           truth.status[i].size() == dataset.frames[i].features.size();
  }
  if (!same) {
    throw InputError(Where(dataset) +
                     ": the true pixels were computed for another dataset (frame or feature "
                     "counts differ)");
  }
}

}  // namespace

FeatureModelCheck CheckFeatureModel(const Dataset& dataset, const TruePixels& truth) {
  CheckShapes(dataset, truth);
  FeatureModelCheck c;
  c.observations = truth.observations;
  c.no_landmark = truth.no_landmark;
  c.no_groundtruth = truth.no_groundtruth;
  c.projection_failed = truth.projection_failed;
  // Two passes (mean, then centred sums) for an accurate std.
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    for (size_t j = 0; j < dataset.frames[i].features.size(); ++j) {
      if (truth.status[i][j] != TruePixelStatus::kOk) continue;
      sum += dataset.frames[i].features[j].uv_px - truth.uv_px[i][j];
      ++c.count;
    }
  }
  if (c.count == 0) return c;
  const double n = static_cast<double>(c.count);
  c.mean_px = sum / n;
  Eigen::Vector2d sq_centred = Eigen::Vector2d::Zero();
  double sq = 0;
  for (size_t i = 0; i < dataset.frames.size(); ++i) {
    for (size_t j = 0; j < dataset.frames[i].features.size(); ++j) {
      if (truth.status[i][j] != TruePixelStatus::kOk) continue;
      const Eigen::Vector2d d = dataset.frames[i].features[j].uv_px - truth.uv_px[i][j];
      sq_centred += (d - c.mean_px).cwiseAbs2();
      sq += d.squaredNorm();
      c.max_px = std::max(c.max_px, d.norm());
    }
  }
  c.std_px = (sq_centred / n).cwiseSqrt();
  c.rms_px = std::sqrt(sq / n);
  return c;
}

FeatureModelCheck CheckFeatureModel(const Dataset& dataset, const CameraImuCalibration& truth,
                                    const CameraIntrinsics& intrinsics,
                                    const FeatureTruthOptions& options) {
  return CheckFeatureModel(dataset, ComputeTruePixels(dataset, truth, intrinsics, options));
}

std::string FeatureModelCheck::Summary() const {
  std::ostringstream os;
  os << std::setprecision(4) << "recorded - true pixel over " << count << " of " << observations
     << " observations: mean (" << mean_px.x() << ", " << mean_px.y() << ") px, std ("
     << std_px.x() << ", " << std_px.y() << ") px, RMS |d| " << rms_px << " px, max |d| "
     << max_px << " px\n";
  os << "  not compared: " << no_landmark << " without a landmark, " << no_groundtruth
     << " outside the ground truth, " << projection_failed << " not projectable";
  return os.str();
}

Dataset RenoiseFeatures(const Dataset& dataset, const TruePixels& truth, double sigma_px,
                        uint64_t seed, RenoiseCounts* counts) {
  if (!std::isfinite(sigma_px) || sigma_px < 0) {
    throw InputError("pixel sigma: expected a finite value >= 0 px, got " +
                     std::to_string(sigma_px));
  }
  CheckShapes(dataset, truth);
  RenoiseCounts n;
  Dataset out = dataset;
  sim::SimRng rng(seed, sim::RngStream::kPixelNoise);
  for (size_t i = 0; i < out.frames.size(); ++i) {
    std::vector<FeatureObservation>& features = out.frames[i].features;
    for (size_t j = 0; j < features.size(); ++j) {
      switch (truth.status[i][j]) {
        case TruePixelStatus::kOk: {
          const double nu = rng.Normal();
          const double nv = rng.Normal();
          features[j].uv_px = truth.uv_px[i][j] + sigma_px * Eigen::Vector2d(nu, nv);
          ++n.renoised;
          break;
        }
        case TruePixelStatus::kNoLandmark: ++n.no_landmark; break;
        case TruePixelStatus::kNoGroundTruth: ++n.no_groundtruth; break;
        case TruePixelStatus::kProjectionFailed: ++n.projection_failed; break;
      }
    }
  }
  if (counts) *counts = n;
  return out;
}

Dataset RenoiseFeatures(const Dataset& dataset, const CameraImuCalibration& truth,
                        const CameraIntrinsics& intrinsics, double sigma_px, uint64_t seed,
                        const FeatureTruthOptions& options, RenoiseCounts* counts) {
  return RenoiseFeatures(dataset, ComputeTruePixels(dataset, truth, intrinsics, options),
                         sigma_px, seed, counts);
}

}  // namespace eval
}  // namespace tdvio
