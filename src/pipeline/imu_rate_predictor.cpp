#include "pipeline/imu_rate_predictor.h"

#include <algorithm>

#include "tdvio/core/time.h"

namespace tdvio {

ImuRatePredictor::ImuRatePredictor(const PropagatorOptions& options, const ImuNoise& noise,
                                   double horizon_s)
    : propagator_(options, noise), horizon_ns_(SecondsToNs(horizon_s)) {}

bool ImuRatePredictor::AddImu(const ImuSample& sample, ImuRateState* state) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (buffer_.Add(sample) != ImuAddResult::kAccepted) return false;
  // Keep what a base can still need: the samples since the current base (at most the
  // horizon), or the last horizon before any base.
  const int64_t keep_from = have_base_ ? base_t_ns_ : sample.t_ns - horizon_ns_;
  buffer_.PruneBefore(std::max(keep_from, sample.t_ns - horizon_ns_));
  const bool valid = Advance();
  if (valid && state) *state = latest_;
  return valid;
}

void ImuRatePredictor::SetBase(const EstimateSnapshot& e) {
  std::lock_guard<std::mutex> lock(mutex_);
  have_base_ = true;
  base_t_ns_ = e.t_ns;
  x_.q_G_I = e.q_G_I;
  x_.p_G_I = e.p_G_I;
  x_.v_G_I = e.v_G_I;
  x_.bg_rad_s = e.bg_rad_s;
  x_.ba_mps2 = e.ba_mps2;
  t_x_ns_ = e.t_ns;
  Advance();
}

bool ImuRatePredictor::Advance() {
  latest_.valid = false;
  if (!have_base_ || buffer_.empty()) return false;
  const int64_t t1 = buffer_.newest_t_ns();
  if (t1 < t_x_ns_ || t1 - base_t_ns_ > horizon_ns_) return false;
  ImuStateValue x1 = x_;
  const PropagationResult r = propagator_.PredictValue(buffer_, x_, t_x_ns_, t1, &x1);
  if (!r.ok) {
    have_base_ = false;  // the samples the base needs are gone: wait for the next base
    return false;
  }
  x_ = x1;
  t_x_ns_ = t1;
  latest_.valid = true;
  latest_.t_ns = t1;
  latest_.base_t_ns = base_t_ns_;
  latest_.q_G_I = x1.q_G_I;
  latest_.p_G_I = x1.p_G_I;
  latest_.v_G_I = x1.v_G_I;
  latest_.bg_rad_s = x1.bg_rad_s;
  latest_.ba_mps2 = x1.ba_mps2;
  latest_.w_I_rad_s = r.w_I_rad_s;
  return true;
}

ImuRateState ImuRatePredictor::Latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

void ImuRatePredictor::Clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  buffer_ = ImuBuffer();
  have_base_ = false;
  latest_ = ImuRateState();
}

}  // namespace tdvio
