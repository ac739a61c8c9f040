#include "propagation/imu_buffer.h"

#include <algorithm>
#include <cassert>

#include "tdvio/core/time.h"

namespace tdvio {

ImuSample InterpolateImu(const ImuSample& a, const ImuSample& b, int64_t t_ns) {
  if (t_ns <= a.t_ns) return ImuSample{t_ns, a.w_I_rad_s, a.a_I_mps2};
  if (t_ns >= b.t_ns) return ImuSample{t_ns, b.w_I_rad_s, b.a_I_mps2};
  const double lambda = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  ImuSample s;
  s.t_ns = t_ns;
  s.w_I_rad_s = (1.0 - lambda) * a.w_I_rad_s + lambda * b.w_I_rad_s;
  s.a_I_mps2 = (1.0 - lambda) * a.a_I_mps2 + lambda * b.a_I_mps2;
  return s;
}

ImuAddResult ImuBuffer::Add(const ImuSample& sample) {
  if (!sample.w_I_rad_s.allFinite() || !sample.a_I_mps2.allFinite()) {
    return ImuAddResult::kNonFinite;
  }
  if (!samples_.empty() && sample.t_ns <= samples_.back().t_ns) return ImuAddResult::kOutOfOrder;
  samples_.push_back(sample);
  return ImuAddResult::kAccepted;
}

bool ImuBuffer::Covers(int64_t t_ns) const {
  return !samples_.empty() && samples_.front().t_ns <= t_ns && t_ns <= samples_.back().t_ns;
}

namespace {
// Index of the first sample with t_ns > t.
size_t UpperIndex(const std::deque<ImuSample>& s, int64_t t) {
  auto it = std::upper_bound(s.begin(), s.end(), t,
                             [](int64_t v, const ImuSample& x) { return v < x.t_ns; });
  return static_cast<size_t>(it - s.begin());
}
}  // namespace

ImuSample ImuBuffer::Interpolate(int64_t t_ns) const {
  assert(Covers(t_ns));
  const size_t hi = UpperIndex(samples_, t_ns);
  if (hi == samples_.size()) return ImuSample{t_ns, samples_.back().w_I_rad_s, samples_.back().a_I_mps2};
  if (hi == 0) return ImuSample{t_ns, samples_.front().w_I_rad_s, samples_.front().a_I_mps2};
  return InterpolateImu(samples_[hi - 1], samples_[hi], t_ns);
}

std::vector<ImuSample> ImuBuffer::Between(int64_t t0_ns, int64_t t1_ns) const {
  std::vector<ImuSample> out;
  if (!(t0_ns < t1_ns) || !Covers(t0_ns) || !Covers(t1_ns)) return out;
  out.push_back(Interpolate(t0_ns));
  for (size_t i = UpperIndex(samples_, t0_ns); i < samples_.size() && samples_[i].t_ns < t1_ns; ++i) {
    out.push_back(samples_[i]);
  }
  out.push_back(Interpolate(t1_ns));
  return out;
}

double ImuBuffer::MaxGapS(int64_t t0_ns, int64_t t1_ns) const {
  double gap = 0.0;
  // The steps between the last sample at or before t0 and the first at or after t1.
  size_t i = UpperIndex(samples_, t0_ns);
  if (i > 0) --i;
  for (; i + 1 < samples_.size(); ++i) {
    gap = std::max(gap, DtSeconds(samples_[i + 1].t_ns, samples_[i].t_ns));
    if (samples_[i + 1].t_ns >= t1_ns) break;
  }
  return gap;
}

void ImuBuffer::PruneBefore(int64_t t_ns) {
  while (samples_.size() >= 2 && samples_[1].t_ns <= t_ns) samples_.pop_front();
}

}  // namespace tdvio
