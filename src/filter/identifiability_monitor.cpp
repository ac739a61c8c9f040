#include "filter/identifiability_monitor.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Dense>

#include "tdvio/core/time.h"
#include "math/so3.h"

namespace tdvio {

const char* IdentifiabilityName(Identifiability status) {
  switch (status) {
    case Identifiability::kIdentifiable: return "identifiable";
    case Identifiability::kWeak: return "weak";
    case Identifiability::kDegenerate: return "degenerate";
  }
  return "";
}

namespace {

// Rates below this are "no rotation" rather than "constant rotational velocity" [rad/s]
// (a MEMS gyro's bias reaches several 0.01 rad/s: EuRoC's ADIS16448 0.08 rad/s).
constexpr double kNoRotationRadS = 0.1;

struct Block {
  double t_s;
  Eigen::Vector3d w, f;
};

}  // namespace

IdentifiabilityVerdict JudgeIdentifiability(const std::vector<MotionSample>& window,
                                            const IdentifiabilityOptions& o,
                                            double gyro_noise_density, double accel_noise_density) {
  IdentifiabilityVerdict v;
  v.status = Identifiability::kDegenerate;
  if (window.size() < 2) {
    v.reason = "too little data";
    return v;
  }
  // Block means over smoothing_s: independent noise of std sigma_g / sqrt(block length).
  const int64_t t0 = window.front().t_ns;
  const int64_t block_ns = std::max<int64_t>(1, SecondsToNs(o.smoothing_s));
  std::vector<Block> blocks;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), f_sum = Eigen::Vector3d::Zero();
  double t_sum = 0;
  int n = 0;
  int64_t block_end = t0 + block_ns;
  auto flush = [&]() {
    if (n >= 2) blocks.push_back({t_sum / n, sum / n, f_sum / n});
    sum.setZero();
    f_sum.setZero();
    t_sum = 0;
    n = 0;
  };
  for (const MotionSample& s : window) {
    while (s.t_ns >= block_end) {
      flush();
      block_end += block_ns;
    }
    sum += s.w_rad_s;
    f_sum += s.f_mps2;
    t_sum += DtSeconds(s.t_ns, t0);
    ++n;
  }
  flush();
  const int J = static_cast<int>(blocks.size()) - 2;  // central differences
  if (J < 6) {
    v.reason = "too little data";
    return v;
  }
  // w_dot_j by central differences; the fit of eq. 49 over j: w_dot = k1 - [w x] k2.
  const double dt_block = o.smoothing_s;
  const double sigma_block = std::max(gyro_noise_density, 1e-5) / std::sqrt(dt_block);
  const double sigma_wdot =
      std::max(sigma_block / (std::sqrt(2.0) * dt_block), o.excitation_floor_rad_s2);
  Eigen::MatrixXd A(3 * J, 6);
  Eigen::VectorXd b(3 * J);
  Eigen::MatrixXd W(3, J);  // the rates, for the single-axis test
  Eigen::Vector3d w_mean = Eigen::Vector3d::Zero();
  double jerk_sq = 0;  // of the specific force
  for (int j = 0; j < J; ++j) {
    const Block& prev = blocks[j];
    const Block& mid = blocks[j + 1];
    const Block& next = blocks[j + 2];
    const Eigen::Vector3d wdot = (next.w - prev.w) / (next.t_s - prev.t_s);
    A.block<3, 3>(3 * j, 0).setIdentity();
    A.block<3, 3>(3 * j, 3) = -so3::Skew(mid.w);
    b.segment<3>(3 * j) = wdot;
    W.col(j) = mid.w;
    w_mean += mid.w / J;
    jerk_sq += ((next.f - prev.f) / (next.t_s - prev.t_s)).squaredNorm();
  }
  // The specific force's rate of change against its noise (or the floor below which a
  // parked platform's vibration stays): constant specific force is the practically
  // important degenerate family of eq. 56.
  const double sigma_f_block = std::max(accel_noise_density, 1e-5) / std::sqrt(dt_block);
  const double sigma_jerk =
      std::max(sigma_f_block / (std::sqrt(2.0) * dt_block), o.translation_floor_mps3);
  const double translation_snr = std::sqrt(jerk_sq / (3.0 * J)) / sigma_jerk;
  const double raw_rms = std::sqrt(b.squaredNorm() / (3.0 * J));
  const Eigen::VectorXd k = A.colPivHouseholderQr().solve(b);
  const double resid_rms = std::sqrt((b - A * k).squaredNorm() / std::max(1.0, 3.0 * J - 6.0));
  const double rotation_snr = resid_rms / sigma_wdot;
  // Independent information adds: the two excitations in quadrature.
  v.excitation_snr = std::hypot(rotation_snr, translation_snr);
  // Rotation about one axis: the rates' variation spans one direction.
  const Eigen::MatrixXd Wc = W.colwise() - w_mean;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Wc);
  const Eigen::Vector3d sv = svd.singularValues();
  const double noise_sv = sigma_block * std::sqrt(static_cast<double>(J));
  const bool varies = sv(0) > 3.0 * noise_sv;
  const bool single_axis = varies && sv(1) < o.single_axis_ratio * sv(0);

  std::ostringstream why;
  // The rotation's part of the reason.
  std::ostringstream rot;
  if (raw_rms / sigma_wdot < o.weak_snr) {
    if (w_mean.norm() < kNoRotationRadS) {
      rot << "no rotation";
    } else {
      rot << "constant rotational velocity (" << w_mean.norm() << " rad/s)";
    }
  } else if (rotation_snr < o.weak_snr) {
    rot << "the rotation follows eq. 49 (w_dot = k2 x w + k1)";
  } else {
    rot << "little rotational excitation (" << rotation_snr << " x its noise)";
  }
  const std::string tra = translation_snr < o.weak_snr
                              ? "constant specific force"
                              : "little change of the specific force";
  if (v.excitation_snr < o.weak_snr) {
    v.status = Identifiability::kDegenerate;
    why << rot.str() << ", " << tra << ": td is not identifiable";
  } else if (v.excitation_snr < o.identifiable_snr) {
    v.status = Identifiability::kWeak;
    why << rot.str() << ", " << tra;
  } else if (single_axis && rotation_snr >= translation_snr) {
    v.status = Identifiability::kWeak;
    why << "rotation about one axis: the camera-IMU rotation is not observable";
  } else {
    v.status = Identifiability::kIdentifiable;
  }
  v.reason = why.str();
  return v;
}

IdentifiabilityMonitor::IdentifiabilityMonitor(const IdentifiabilityOptions& options,
                                               double gyro_noise_density,
                                               double accel_noise_density)
    : options_(options),
      gyro_noise_density_(gyro_noise_density),
      accel_noise_density_(accel_noise_density) {
  current_.reason = "too little data yet";
}

void IdentifiabilityMonitor::AddImu(int64_t t_ns, const Eigen::Vector3d& w_rad_s,
                                    const Eigen::Vector3d& f_mps2) {
  if (!window_.empty() && t_ns <= window_.back().t_ns) return;
  window_.push_back({t_ns, w_rad_s, f_mps2});
  while (DtSeconds(t_ns, window_.front().t_ns) > options_.window_s) window_.pop_front();
}

void IdentifiabilityMonitor::AddTdSigma(int64_t t_ns, double sigma_td_s) {
  if (!std::isfinite(sigma_td_s) || (!td_sigma_.empty() && t_ns <= td_sigma_.back().first)) return;
  td_sigma_.emplace_back(t_ns, sigma_td_s);
  // Keep one entry at or before the window's start, as the reference.
  while (td_sigma_.size() > 2 &&
         DtSeconds(t_ns, td_sigma_[1].first) >= options_.window_s) {
    td_sigma_.pop_front();
  }
}

bool IdentifiabilityMonitor::Update() {
  if (window_.size() < 2) return has_verdict();
  const int64_t t_end = window_.back().t_ns;
  // At least min_window_s of data (to within a sample period).
  const double span_s = DtSeconds(t_end, window_.front().t_ns);
  const double period_s = span_s / static_cast<double>(window_.size() - 1);
  if (span_s < options_.min_window_s - 1.5 * period_s) return has_verdict();
  current_ = JudgeIdentifiability(std::vector<MotionSample>(window_.begin(), window_.end()),
                                  options_, gyro_noise_density_, accel_noise_density_);
  if (td_sigma_.size() >= 2 &&
      DtSeconds(td_sigma_.back().first, td_sigma_.front().first) >= 0.99 * options_.window_s &&
      td_sigma_.front().second > 0) {
    const double ratio = td_sigma_.back().second / td_sigma_.front().second;
    current_.td_variance_reduction = 1.0 - ratio * ratio;
  }
  if (!segments_.empty() && segments_.back().status == current_.status) {
    segments_.back().end_t_ns = t_end;
  } else {
    if (!segments_.empty()) segments_.back().end_t_ns = t_end;
    segments_.push_back({t_end, t_end, current_.status, current_.reason});
  }
  return true;
}

}  // namespace tdvio
