#include "tdvio/filter/static_init.h"

#include <cmath>
#include <sstream>

#include <Eigen/Geometry>

#include "tdvio/core/time.h"

namespace tdvio {

bool ImuStaticInit(const ImuBuffer& imu, int64_t t_ns, const InitOptions& io, double gravity_mps2,
                   InitGuess* guess, std::string* why) {
  const int64_t t0_ns = t_ns - SecondsToNs(io.static_window_s);
  if (imu.empty() || imu.oldest_t_ns() > t0_ns || imu.newest_t_ns() < t_ns) {
    *why = "static init: the IMU does not cover the static window yet";
    return false;
  }
  Eigen::Vector3d w_sum = Eigen::Vector3d::Zero(), a_sum = Eigen::Vector3d::Zero();
  double n_sum = 0, n_sq = 0;
  int n = 0;
  for (const ImuSample& s : imu.samples()) {
    if (s.t_ns < t0_ns || s.t_ns > t_ns) continue;
    w_sum += s.w_I_rad_s;
    a_sum += s.a_I_mps2;
    const double an = s.a_I_mps2.norm();
    n_sum += an;
    n_sq += an * an;
    ++n;
  }
  if (n < std::max(2, io.min_static_samples)) {
    *why = "static init: " + std::to_string(n) + " IMU samples in the window, need " +
           std::to_string(std::max(2, io.min_static_samples));
    return false;
  }
  const double mean_norm = n_sum / n;
  const double std_norm = std::sqrt(std::max(0.0, n_sq / n - mean_norm * mean_norm));
  if (std_norm > io.max_static_accel_std_mps2) {
    std::ostringstream os;
    os << "static init: not at rest (specific-force norm std " << std_norm << " m/s^2 > "
       << io.max_static_accel_std_mps2 << ")";
    *why = os.str();
    return false;
  }
  const Eigen::Vector3d f_I = a_sum / n;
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
  g.x.bg_rad_s = w_sum / n;
  g.x.ba_mps2 = f_I - g.x.q_G_I.conjugate() * Eigen::Vector3d(0, 0, gravity_mps2);
  *guess = g;
  return true;
}

}  // namespace tdvio
