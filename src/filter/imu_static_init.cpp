#include "filter/imu_static_init.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include <Eigen/Geometry>

#include "tdvio/core/time.h"
#include "filter/static_init.h"

namespace tdvio {

bool ComputeImuWindowStats(const ImuBuffer& imu, int64_t t0_ns, int64_t t1_ns,
                           double sub_window_s, ImuWindowStats* stats) {
  ImuWindowStats st;
  Eigen::Vector3d w_sum = Eigen::Vector3d::Zero(), f_sum = Eigen::Vector3d::Zero();
  double n_sum = 0, n_sq = 0;
  // Sub-window sums, indexed by (t - t0) / sub_window.
  const int64_t sub_ns = sub_window_s > 0 ? std::max<int64_t>(1, SecondsToNs(sub_window_s)) : 0;
  struct Sub {
    Eigen::Vector3d w = Eigen::Vector3d::Zero(), f = Eigen::Vector3d::Zero();
    int n = 0;
  };
  std::vector<Sub> subs;
  for (const ImuSample& s : imu.samples()) {
    if (s.t_ns < t0_ns) continue;
    if (s.t_ns > t1_ns) break;
    w_sum += s.w_I_rad_s;
    f_sum += s.a_I_mps2;
    const double an = s.a_I_mps2.norm();
    n_sum += an;
    n_sq += an * an;
    ++st.n;
    if (sub_ns > 0) {
      const size_t k = static_cast<size_t>((s.t_ns - t0_ns) / sub_ns);
      if (subs.size() <= k) subs.resize(k + 1);
      subs[k].w += s.w_I_rad_s;
      subs[k].f += s.a_I_mps2;
      ++subs[k].n;
    }
  }
  if (st.n < 2) {
    *stats = st;
    return false;
  }
  st.mean_w_rad_s = w_sum / st.n;
  st.mean_f_mps2 = f_sum / st.n;
  const double mean_norm = n_sum / st.n;
  st.f_norm_std_mps2 = std::sqrt(std::max(0.0, n_sq / st.n - mean_norm * mean_norm));
  for (const Sub& b : subs) {
    if (b.n < 2) continue;
    st.max_sub_dev_w_rad_s = std::max(st.max_sub_dev_w_rad_s, (b.w / b.n - st.mean_w_rad_s).norm());
    st.max_sub_dev_f_mps2 = std::max(st.max_sub_dev_f_mps2, (b.f / b.n - st.mean_f_mps2).norm());
  }
  *stats = st;
  return true;
}

namespace {

// Rest state from the mean rate and specific force of a window ending at t_ns.
bool GuessAtRest(const ImuWindowStats& st, int64_t t_ns, double gravity_mps2, InitGuess* guess,
                 std::string* why) {
  const Eigen::Vector3d f_I = st.mean_f_mps2;
  if (f_I.norm() < 1e-6) {
    *why = "static init: zero mean specific force";
    return false;
  }
  InitGuess g;
  g.t_ns = t_ns;
  // R_G_I with R_G_I f_I = up (e_z) and no rotation about e_z beyond that (yaw 0 in the
  // sense of the minimal rotation; yaw is unobservable and set by this gauge).
  Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(f_I, Eigen::Vector3d::UnitZ());
  // Remove the yaw FromTwoVectors may leave: the heading of the I x axis in G becomes 0
  // when it is not vertical.
  const Eigen::Vector3d x_G = q * Eigen::Vector3d::UnitX();
  if (std::hypot(x_G.x(), x_G.y()) > 1e-6) {
    const double yaw = std::atan2(x_G.y(), x_G.x());
    q = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()) * q;
  }
  g.x.q_G_I = q.normalized();
  g.x.p_G_I.setZero();
  g.x.v_G_I.setZero();
  g.x.bg_rad_s = st.mean_w_rad_s;
  g.x.ba_mps2 = f_I - g.x.q_G_I.conjugate() * Eigen::Vector3d(0, 0, gravity_mps2);
  *guess = g;
  return true;
}

// The rest window [t0, t1]: enough samples, specific-force norm steady, and (with the
// motion test) every sub-window mean within the motion thresholds of the window mean.
bool RestWindow(const ImuBuffer& imu, int64_t t0_ns, int64_t t1_ns, const InitOptions& io,
                bool sub_windows, ImuWindowStats* st, std::string* why) {
  ComputeImuWindowStats(imu, t0_ns, t1_ns, sub_windows ? io.motion_window_s : 0.0, st);
  const int need = std::max(2, io.min_static_samples);
  if (st->n < need) {
    *why = "static init: " + std::to_string(st->n) + " IMU samples in the window, need " +
           std::to_string(need);
    return false;
  }
  std::ostringstream os;
  if (st->f_norm_std_mps2 > io.max_static_accel_std_mps2) {
    os << "static init: not at rest (specific-force norm std " << st->f_norm_std_mps2
       << " m/s^2 > " << io.max_static_accel_std_mps2 << ")";
  } else if (sub_windows && (st->max_sub_dev_f_mps2 > io.motion_accel_threshold_mps2 ||
                             st->max_sub_dev_w_rad_s > io.motion_gyro_threshold_rad_s)) {
    os << "static init: not at rest (a " << io.motion_window_s << " s mean departs from the "
       << "window mean by " << st->max_sub_dev_f_mps2 << " m/s^2 / " << st->max_sub_dev_w_rad_s
       << " rad/s; thresholds " << io.motion_accel_threshold_mps2 << " / "
       << io.motion_gyro_threshold_rad_s << ")";
  } else {
    return true;
  }
  *why = os.str();
  return false;
}

}  // namespace

bool ImuStaticInit(const ImuBuffer& imu, int64_t t_ns, const InitOptions& io, double gravity_mps2,
                   InitGuess* guess, std::string* why) {
  // Without the motion test: the window [t - W, t] itself is the rest.
  const int64_t motion_ns = io.wait_for_motion ? SecondsToNs(io.motion_window_s) : 0;
  const int64_t rest1_ns =
      io.wait_for_motion ? t_ns - motion_ns - SecondsToNs(io.motion_margin_s) : t_ns;
  const int64_t rest0_ns = rest1_ns - SecondsToNs(io.static_window_s);
  if (imu.empty() || imu.oldest_t_ns() > rest0_ns || imu.newest_t_ns() < t_ns) {
    *why = "static init: the IMU does not cover the static window yet";
    return false;
  }
  ImuWindowStats rest;
  if (!RestWindow(imu, rest0_ns, rest1_ns, io, io.wait_for_motion, &rest, why)) return false;
  if (io.wait_for_motion) {
    ImuWindowStats recent;
    if (!ComputeImuWindowStats(imu, t_ns - motion_ns, t_ns, 0.0, &recent)) {
      *why = "static init: fewer than 2 IMU samples in the last init.motion_window_s";
      return false;
    }
    const double dw = (recent.mean_w_rad_s - rest.mean_w_rad_s).norm();
    const double df = (recent.mean_f_mps2 - rest.mean_f_mps2).norm();
    if (dw <= io.motion_gyro_threshold_rad_s && df <= io.motion_accel_threshold_mps2) {
      std::ostringstream os;
      os << "static init: waiting for motion (last " << io.motion_window_s << " s departs from "
         << "the rest by " << df << " m/s^2 / " << dw << " rad/s)";
      *why = os.str();
      return false;
    }
  }
  return GuessAtRest(rest, rest1_ns, gravity_mps2, guess, why);
}

}  // namespace tdvio
