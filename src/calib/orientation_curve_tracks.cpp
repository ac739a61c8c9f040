#include "calib/orientation_curve_tracks.h"

#include <algorithm>
#include <unordered_map>

#include "tdvio/core/error.h"
#include "calib/two_view_rotation.h"
#include "core/option_check.h"
#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {
namespace {

using Bearings = std::unordered_map<int64_t, Eigen::Vector3d>;

Bearings UndistortedBearings(const CameraModel& camera, const CameraFrame& frame) {
  Bearings out;
  for (const FeatureObservation& o : frame.features) {
    Eigen::Vector2d xn;
    if (camera.Undistort(o.uv_px, &xn) && xn.allFinite()) out[o.feature_id] = xn.homogeneous().normalized();
  }
  return out;
}

// The pairs of bearings of the tracks two frames share.
void CommonTracks(const Bearings& first, const Bearings& second, std::vector<Eigen::Vector3d>* f1,
                  std::vector<Eigen::Vector3d>* f2) {
  f1->clear();
  f2->clear();
  for (const auto& [id, b2] : second) {
    const auto it = first.find(id);
    if (it == first.end()) continue;
    f1->push_back(it->second);
    f2->push_back(b2);
  }
}

struct Chain {
  OrientationCurve curve;
  int keyframes = 1;
  int essential = 0, rotation_only = 0, skipped = 0;
  double span_s() const {
    return curve.size() < 2 ? 0.0 : 1e-9 * static_cast<double>(curve.back().t_ns - curve.front().t_ns);
  }
};

// A frame of the chain: its bearings, orientation R_W_C and the covariance of its right
// perturbation.
struct ChainFrame {
  Bearings bearings;
  Eigen::Quaterniond q_W_C = Eigen::Quaterniond::Identity();
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
};

// The last frame measured: also whether it is the keyframe itself, and the covariance of
// its rotation against the keyframe.
struct LastFrame : ChainFrame {
  bool is_key = true;
  Eigen::Matrix3d rel_cov = Eigen::Matrix3d::Zero();
};

}  // namespace

TracksCurve BuildTracksCurve(const CameraModel& camera, const std::vector<CameraFrame>& frames,
                             const TdIcpTracksOptions& options) {
  const std::string why = CheckOptions(options, "tracks");
  if (!why.empty()) throw InputError("tracks curve options: " + why);
  TracksCurve out;
  if (frames.empty()) return out;
  const double focal_px = 0.5 * (camera.intrinsics().fu_px + camera.intrinsics().fv_px);

  std::vector<Chain> chains;
  ChainFrame key;  // R_W_K: the keyframe
  LastFrame last;
  auto start_chain = [&](const CameraFrame& f, const Bearings& b) {
    chains.emplace_back();
    key = ChainFrame();
    key.bearings = b;
    last = LastFrame();
    last.bearings = b;
    OrientationSample s;
    s.t_ns = f.t_ns;
    s.cov_rad2 = 1e-12 * Eigen::Matrix3d::Identity();
    chains.back().curve.push_back(s);
  };
  start_chain(frames.front(), UndistortedBearings(camera, frames.front()));
  std::vector<Eigen::Vector3d> f1, f2;
  int skipped = 0;
  for (size_t i = 1; i < frames.size(); ++i) {
    const Bearings now = UndistortedBearings(camera, frames[i]);
    CommonTracks(key.bearings, now, &f1, &f2);
    // The keyframe is kept while it shares enough of its tracks with the frame: the
    // chain's covariance grows by one relative rotation per keyframe, and that rotation is
    // well measured only over many tracks.
    const double needed = std::max<double>(options.keyframe_min_tracks,
                                           options.keyframe_track_fraction * static_cast<double>(key.bearings.size()));
    // A measured rotation is kept when it is plausible: within the rotation a constant
    // rate from the chain's last two frames predicts, give or take the angular
    // acceleration options.max_angular_acceleration_rad_s2 and 3 sigmas (few or wrong
    // tracks can make an essential matrix jump by degrees).
    const std::vector<OrientationSample>& curve = chains.back().curve;
    auto plausible = [&](const TwoViewRotation& r) {
      if (!r.ok) return false;
      const double dt = 1e-9 * static_cast<double>(frames[i].t_ns - curve.back().t_ns);
      Eigen::Vector3d rate = Eigen::Vector3d::Zero();
      double slack = options.max_angular_rate_rad_s * dt;  // one point: a rate bound only
      if (curve.size() >= 2) {
        const OrientationSample& a = curve[curve.size() - 2];
        const double dt_ab = 1e-9 * static_cast<double>(curve.back().t_ns - a.t_ns);
        rate = so3::LogQuat(mrp::ToQuaternion(a.rho).conjugate() * last.q_W_C) / dt_ab;
        // The rate is that of the middle of [a, last]: off by alpha (dt_ab / 2 + dt) at i.
        slack = options.max_angular_acceleration_rad_s2 * (0.5 * dt_ab + dt) * dt;
      }
      const Eigen::Quaterniond q_pred = last.q_W_C * so3::ExpQuat(rate * dt);
      const Eigen::Quaterniond q_W_C = key.q_W_C * r.q_C1_C2;
      // Both against the keyframe: the errors they do not share.
      const double sigma = std::sqrt(r.cov_rad2.trace() + (last.is_key ? 0.0 : last.rel_cov.trace()));
      return so3::LogQuat(q_pred.conjugate() * q_W_C).norm() <= slack + 3.0 * sigma;
    };
    TwoViewRotation rr;
    if (static_cast<double>(f1.size()) >= needed) rr = EstimateTwoViewRotation(f1, f2, focal_px, options);
    if (!plausible(rr) && !last.is_key) {
      // A new keyframe: the last frame measured, with its orientation and covariance.
      key = last;
      ++chains.back().keyframes;
      last.is_key = true;
      CommonTracks(key.bearings, now, &f1, &f2);
      rr = EstimateTwoViewRotation(f1, f2, focal_px, options);
    }
    if (!plausible(rr)) {
      // A frame whose rotation cannot be measured is left out; the chain breaks after
      // max_skipped_frames of them in a row.
      if (++skipped > options.max_skipped_frames) {
        start_chain(frames[i], now);
        skipped = 0;
      } else {
        ++chains.back().skipped;
      }
      continue;
    }
    skipped = 0;
    // R_W_C = R_W_K R_K_C; right perturbation: P = R_K_C^T P_K R_K_C + P_rel.
    const Eigen::Matrix3d R_K_C = rr.q_C1_C2.toRotationMatrix();
    const Eigen::Quaterniond q_W_C = (key.q_W_C * rr.q_C1_C2).normalized();
    OrientationSample s;
    s.t_ns = frames[i].t_ns;
    s.rho = mrp::FromQuaternion(q_W_C);
    s.cov_rad2 = R_K_C.transpose() * key.P * R_K_C + rr.cov_rad2 + 1e-12 * Eigen::Matrix3d::Identity();
    Chain& c = chains.back();
    c.curve.push_back(s);
    (rr.essential ? c.essential : c.rotation_only)++;
    last.bearings = now;
    last.q_W_C = q_W_C;
    last.P = s.cov_rad2;
    last.is_key = false;
    last.rel_cov = rr.cov_rad2;
  }
  out.chains = static_cast<int>(chains.size());
  const Chain* best = &chains.front();
  for (const Chain& c : chains) {
    if (c.span_s() > best->span_s()) best = &c;
  }
  out.curve = best->curve;
  out.frames_used = static_cast<int>(best->curve.size());
  out.keyframes = best->keyframes;
  out.steps_essential = best->essential;
  out.steps_rotation_only = best->rotation_only;
  out.frames_skipped = best->skipped;
  return out;
}

}  // namespace tdvio
