#include "sim/camera_sim.h"

#include <algorithm>
#include <cmath>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "camera/camera_model.h"
#include "sim/landmark_layout.h"
#include "sim/random.h"
#include "sim/simulator.h"

namespace tdvio {
namespace sim {

namespace {

struct Track {
  int64_t id = 0;
  Eigen::Vector3d p_G = Eigen::Vector3d::Zero();
  int length = 0;
};

// Largest normalised radius of the image's border pixels: points beyond it are outside the
// field of view even when a folding distortion polynomial maps them into the image.
double MaxNormalisedRadius(const CameraModel& camera) {
  const CameraIntrinsics& k = camera.intrinsics();
  const double w = k.width_px - 1.0, h = k.height_px - 1.0;
  double r_max = 0.0;
  const int n = 32;
  for (int i = 0; i <= n; ++i) {
    const double s = static_cast<double>(i) / n;
    const Eigen::Vector2d border[4] = {{s * w, 0.0}, {s * w, h}, {0.0, s * h}, {w, s * h}};
    for (const Eigen::Vector2d& uv : border) {
      Eigen::Vector2d xn;
      if (camera.Undistort(uv, &xn)) r_max = std::max(r_max, xn.norm());
    }
  }
  return r_max > 0.0 ? 1.05 * r_max : 1e9;
}

class Imager {
 public:
  Imager(const SimulationConfig& config)
      : camera_(config.camera.intrinsics),
        border_px_(config.camera.border_px),
        min_depth_m_(config.camera.min_depth_m),
        r_max_(MaxNormalisedRadius(camera_)) {}

  const CameraModel& camera() const { return camera_; }

  bool See(const Eigen::Vector3d& p_C, Eigen::Vector2d* uv) const {
    if (!(p_C.z() >= min_depth_m_)) return false;
    if (p_C.head<2>().norm() > r_max_ * p_C.z()) return false;
    if (!camera_.Project(p_C, uv, nullptr, 0.5 * min_depth_m_)) return false;
    return camera_.InImage(*uv, border_px_);
  }

 private:
  CameraModel camera_;
  double border_px_;
  double min_depth_m_;
  double r_max_;
};

}  // namespace

CameraSimOutput SimulateCamera(const Trajectory& trajectory, const SimulationConfig& config,
                               uint64_t seed) {
  const CameraSimConfig& cc = config.camera;
  const LandmarkConfig& lc = config.landmarks;
  SimRng landmark_rng(seed, RngStream::kLandmarks);
  SimRng pixel_rng(seed, RngStream::kPixelNoise);
  SimRng jitter_rng(seed, RngStream::kJitter);
  SimRng td_rng(seed, RngStream::kTimeOffset);

  CameraSimOutput out;
  FixedLandmarks fixed = MakeFixedLandmarks(lc, &landmark_rng);
  out.landmark_frame = fixed.frame;
  out.T_G_B = fixed.T_G_B;
  out.landmarks = fixed.landmarks;
  std::vector<Eigen::Vector3d> fixed_G;
  fixed_G.reserve(fixed.landmarks.size());
  int64_t next_id = 0;
  for (const Landmark& lm : fixed.landmarks) {
    fixed_G.push_back(fixed.T_G_B * lm.p_m);
    next_id = std::max(next_id, lm.id + 1);
  }

  const Imager imager(config);
  const CameraIntrinsics& K = cc.intrinsics;
  Eigen::Isometry3d T_C_I = Eigen::Isometry3d::Identity();
  T_C_I.linear() = cc.q_C_I.normalized().toRotationMatrix();
  T_C_I.translation() = cc.p_C_I;
  const Eigen::Isometry3d T_I_C = T_C_I.inverse();

  const double period_s = 1.0 / cc.rate_hz;
  const double last_capture_s = config.duration_s - cc.margin_s;
  const int64_t n_frames =
      static_cast<int64_t>(std::floor((last_capture_s - cc.margin_s) / period_s + 1e-9)) + 1;
  std::vector<Track> active;
  double td_walk_s = config.time_offset.td0_s;
  double prev_capture_s = 0.0;
  for (int64_t k = 0; k < n_frames; ++k) {
    const double capture_s = cc.margin_s + static_cast<double>(k) * period_s;
    double td_s = MeanTimeOffset(config.time_offset, capture_s);
    if (config.time_offset.model == TimeOffsetConfig::Model::kRandomWalk) {
      td_walk_s += config.time_offset.random_walk_s_per_sqrt_s *
                   std::sqrt(capture_s - prev_capture_s) * td_rng.Normal();
      td_s = td_walk_s;
    }
    prev_capture_s = capture_s;
    const double jitter_s = cc.timestamp_jitter_s * jitter_rng.Normal();

    CameraFrame frame;
    frame.t_ns = config.t0_ns + SecondsToNs(capture_s - td_s + jitter_s);
    if (!out.frames.empty() && frame.t_ns <= out.frames.back().t_ns) {
      throw InputError("simulation '" + config.name + "': image stamps not increasing at frame " +
                       std::to_string(k) + "; reduce camera.timestamp_jitter_s or the td model's"
                       " rate / random walk");
    }

    const Eigen::Isometry3d T_G_C = trajectory.Evaluate(capture_s).T_G_I() * T_I_C;
    const Eigen::Isometry3d T_C_G = T_G_C.inverse();
    auto observe = [&](int64_t id, const Eigen::Vector2d& uv) {
      FeatureObservation obs;
      obs.feature_id = id;
      obs.uv_px = uv;
      if (cc.pixel_noise_px > 0.0) {
        const double nu = pixel_rng.Normal();
        const double nv = pixel_rng.Normal();
        obs.uv_px += cc.pixel_noise_px * Eigen::Vector2d(nu, nv);
      }
      frame.features.push_back(obs);
    };

    Eigen::Vector2d uv;
    for (size_t i = 0; i < fixed_G.size(); ++i) {
      if (imager.See(T_C_G * fixed_G[i], &uv)) observe(fixed.landmarks[i].id, uv);
    }
    std::vector<Track> kept;
    kept.reserve(active.size() + static_cast<size_t>(lc.features_per_frame));
    for (Track& track : active) {
      if (lc.max_track_length > 0 && track.length >= lc.max_track_length) continue;
      if (!imager.See(T_C_G * track.p_G, &uv)) continue;
      observe(track.id, uv);
      ++track.length;
      kept.push_back(track);
    }
    // Spawn new points at a uniform pixel and depth until features_per_frame are visible.
    const double lo_u = cc.border_px, hi_u = K.width_px - 1.0 - cc.border_px;
    const double lo_v = cc.border_px, hi_v = K.height_px - 1.0 - cc.border_px;
    int tries = 0;
    while (static_cast<int>(kept.size()) < lc.features_per_frame &&
           tries < 20 * lc.features_per_frame) {
      ++tries;
      const Eigen::Vector2d pix(landmark_rng.Uniform(lo_u, hi_u), landmark_rng.Uniform(lo_v, hi_v));
      const double depth_m = landmark_rng.Uniform(lc.spawn_min_depth_m, lc.spawn_max_depth_m);
      Eigen::Vector2d xn;
      if (!imager.camera().Undistort(pix, &xn)) continue;
      const Eigen::Vector3d p_C(depth_m * xn.x(), depth_m * xn.y(), depth_m);
      if (!imager.See(p_C, &uv)) continue;
      Track track;
      track.id = next_id++;
      track.p_G = T_G_C * p_C;
      track.length = 1;
      Landmark lm;
      lm.id = track.id;
      lm.p_m = track.p_G;
      out.landmarks.push_back(lm);
      observe(track.id, uv);
      kept.push_back(track);
    }
    active.swap(kept);

    out.frames.push_back(std::move(frame));
    out.frame_td_s.push_back(td_s);
    out.frame_capture_s.push_back(capture_s);
  }
  return out;
}

}  // namespace sim
}  // namespace tdvio
