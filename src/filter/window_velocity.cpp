#include "filter/window_velocity.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "tdvio/core/time.h"
#include "camera/camera_model.h"
#include "math/so3.h"
#include "state/state.h"

namespace tdvio {

namespace {

// Parallax test of a track's point block M = sum_i R_i^T (I - b b^T) R_i: its smallest
// eigenvalue per bearing is about sin^2 of the parallax; 1e-4 is ~0.6 degrees.
constexpr double kMinParallaxEigenvalue = 1e-4;
// Re-weighting passes: a residual [b]x p_C is depth x angle; weighting by 1/(depth sigma)^2
// makes it an angle over its sigma (the depths from the previous pass's points; the first
// pass unweighted and without the prior, only for the depths).
constexpr int kPasses = 4;

}  // namespace

WindowVelocityResult SolveWindowVelocityError(
    const std::vector<WindowClone>& clones, const Eigen::Matrix3d& R_C_I,
    const Eigen::Vector3d& p_C_I, const std::map<int64_t, std::vector<WindowBearing>>& tracks,
    double bearing_sigma_rad, double prior_sigma_v_mps, int min_tracks) {
  WindowVelocityResult out;
  std::map<int64_t, std::vector<double>> weight;  // per bearing, 1/depth^2 (1 at first)
  for (const auto& [id, obs] : tracks) weight[id].assign(obs.size(), 1.0);
  for (int pass = 0; pass < kPasses; ++pass) {
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    struct Block {
      Eigen::Matrix3d M, N;
      Eigen::Vector3d r;
    };
    std::map<int64_t, Block> blocks;
    for (const auto& [id, obs] : tracks) {
      if (obs.size() < 3) continue;
      // Normal equations of A_i f - dt_i A_i dv = c_i, A_i = [b_i]x R_C_I R_G_Ii^T,
      // c_i = A_i p_hat_G_Ii - [b_i]x p_C_I, in (f, dv).
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero(), N = Eigen::Matrix3d::Zero(),
                      L = Eigen::Matrix3d::Zero();
      Eigen::Vector3d r = Eigen::Vector3d::Zero(), s = Eigen::Vector3d::Zero();
      const std::vector<double>& w = weight[id];
      bool valid = true;
      for (size_t k = 0; k < obs.size(); ++k) {
        const WindowBearing& o = obs[k];
        if (o.clone < 0 || o.clone >= static_cast<int>(clones.size())) {
          valid = false;
          break;
        }
        const WindowClone& c = clones[static_cast<size_t>(o.clone)];
        const Eigen::Matrix3d bx = so3::Skew(o.b_C.normalized());
        const Eigen::Matrix3d A = bx * R_C_I * c.R_G_I.transpose();
        const Eigen::Vector3d ci = A * c.p_G_I - bx * p_C_I;
        const Eigen::Matrix3d W = w[k] * A.transpose() * A;
        M += W;
        N -= c.dt_s * W;
        L += c.dt_s * c.dt_s * W;
        r += w[k] * A.transpose() * ci;
        s -= c.dt_s * w[k] * A.transpose() * ci;
      }
      if (!valid) continue;
      // Parallax, on the unweighted geometry: M's eigenvalues scale with the weights.
      const double wsum = [&] {
        double a = 0.0;
        for (double x : w) a += x;
        return a;
      }();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
      if (!(es.eigenvalues()(0) > kMinParallaxEigenvalue * wsum)) continue;
      const Eigen::Matrix3d Minv = M.inverse();
      S += L - N.transpose() * Minv * N;
      t += s - N.transpose() * Minv * r;
      blocks[id] = {M, N, r};
    }
    out.tracks_used = static_cast<int>(blocks.size());
    if (out.tracks_used < min_tracks) {
      out.ok = false;
      out.why = "too few tracks with parallax (" + std::to_string(out.tracks_used) + ")";
      return out;
    }
    // The weakest direction of S is the monocular scale of the window's translation (the
    // error along the motion), which only the window's accelerations reveal, weakly over 1 s;
    // there the algebraic error is biased towards a shorter baseline by the pixel noise
    // (errors in variables). It is left at the prior's mean (0): a scale error moves the points
    // along their rays, not behind the cameras. The other two are solved, with the prior
    // N(0, prior_sigma_v^2) on each.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
    const double lmax = es.eigenvalues()(2);
    out.condition = lmax > 0.0 ? es.eigenvalues()(1) / lmax : 0.0;
    if (!(out.condition > 1e-6)) {
      out.ok = false;
      out.why = "the velocity is not determined by the window (condition " +
                std::to_string(out.condition) + ")";
      return out;
    }
    out.scale_direction_G = es.eigenvectors().col(0);
    const double prior_information = pass > 0 ? 1.0 / (prior_sigma_v_mps * prior_sigma_v_mps) : 0.0;
    out.dv_G.setZero();
    for (int k = 1; k < 3; ++k) {
      const Eigen::Vector3d u = es.eigenvectors().col(k);
      out.dv_G += u * (u.dot(t) / (es.eigenvalues()(k) + prior_information));
    }
    out.ok = out.dv_G.allFinite();
    if (!out.ok) {
      out.why = "not finite";
      return out;
    }
    // Depths of the points at this solution, for the next pass's weights.
    for (const auto& [id, b] : blocks) {
      const Eigen::Vector3d f = b.M.ldlt().solve(b.r - b.N * out.dv_G);
      const std::vector<WindowBearing>& obs = tracks.at(id);
      std::vector<double>& w = weight[id];
      for (size_t k = 0; k < obs.size(); ++k) {
        const WindowClone& c = clones[static_cast<size_t>(obs[k].clone)];
        const Eigen::Vector3d p_C =
            R_C_I * c.R_G_I.transpose() * (f - c.p_G_I - c.dt_s * out.dv_G) + p_C_I;
        const double d2 = p_C.squaredNorm();
        w[k] = 1.0 / (std::max(d2, 1e-4) * bearing_sigma_rad * bearing_sigma_rad);
      }
    }
  }
  return out;
}

WindowVelocityResult WindowVelocityErrorOf(const State& state, const std::vector<CameraFrame>& frames,
                                           int64_t t_guess_ns, double td_s,
                                           const CameraModel& camera, double bearing_sigma_rad,
                                           double prior_sigma_v_mps) {
  std::vector<WindowClone> clones;
  std::map<int64_t, std::vector<WindowBearing>> tracks;
  for (const CameraFrame& f : frames) {
    const auto it = state.clones().find(f.t_ns);
    if (it == state.clones().end()) continue;
    WindowClone c;
    c.R_G_I = it->second->R_G_I();
    c.p_G_I = it->second->p_G_I();
    c.dt_s = DtSeconds(f.t_ns + SecondsToNs(td_s), t_guess_ns);
    const int index = static_cast<int>(clones.size());
    clones.push_back(c);
    for (const FeatureObservation& o : f.features) {
      Eigen::Vector2d xn;
      if (!o.uv_px.allFinite() || !camera.Undistort(o.uv_px, &xn)) continue;
      tracks[o.feature_id].push_back({index, Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized()});
    }
  }
  return SolveWindowVelocityError(clones, state.extrinsics().R_C_I(), state.extrinsics().p_C_I(),
                                  tracks, bearing_sigma_rad, prior_sigma_v_mps);
}

}  // namespace tdvio
