#include "calib/cross_correlation.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "math/mrp.h"
#include "math/so3.h"

namespace tdvio {
namespace {

struct RateSeries {
  std::vector<double> t_s, rate;  // at the midpoints of consecutive points
};

RateSeries RateNorms(const OrientationCurve& c, int64_t epoch_ns) {
  RateSeries out;
  for (size_t i = 0; i + 1 < c.size(); ++i) {
    const double dt = 1e-9 * static_cast<double>(c[i + 1].t_ns - c[i].t_ns);
    if (!(dt > 0)) continue;
    const double angle =
        so3::LogQuat(mrp::ToQuaternion(c[i].rho).conjugate() * mrp::ToQuaternion(c[i + 1].rho))
            .norm();
    out.t_s.push_back(1e-9 * static_cast<double>(c[i].t_ns - epoch_ns) + 0.5 * dt);
    out.rate.push_back(angle / dt);
  }
  return out;
}

// Linear interpolation; false outside the series.
bool At(const RateSeries& s, double t, double* v) {
  if (s.t_s.size() < 2 || t < s.t_s.front() || t > s.t_s.back()) return false;
  const size_t k = static_cast<size_t>(std::upper_bound(s.t_s.begin(), s.t_s.end(), t) - s.t_s.begin());
  if (k >= s.t_s.size()) {
    *v = s.rate.back();
    return true;
  }
  const double a = (t - s.t_s[k - 1]) / (s.t_s[k] - s.t_s[k - 1]);
  *v = (1 - a) * s.rate[k - 1] + a * s.rate[k];
  return true;
}

}  // namespace

CrossCorrelationResult CrossCorrelateRateNorms(const OrientationCurve& source,
                                               const OrientationCurve& target,
                                               double max_delay_s, double grid_step_s) {
  CrossCorrelationResult out;
  if (source.size() < 4 || target.size() < 4 || !(max_delay_s > 0)) return out;
  const int64_t epoch_ns = source.front().t_ns;
  const RateSeries s = RateNorms(source, epoch_ns);
  const RateSeries d = RateNorms(target, epoch_ns);
  if (s.t_s.size() < 3 || d.t_s.size() < 3) return out;
  double h = grid_step_s;
  if (!(h > 0)) {
    std::vector<double> periods;
    for (size_t i = 0; i + 1 < target.size(); ++i) {
      periods.push_back(1e-9 * static_cast<double>(target[i + 1].t_ns - target[i].t_ns));
    }
    std::nth_element(periods.begin(), periods.begin() + periods.size() / 2, periods.end());
    h = periods[periods.size() / 2];
  }
  out.grid_step_s = h;
  // Source samples on the grid over the source's span.
  std::vector<double> tg, sg;
  for (double t = s.t_s.front(); t <= s.t_s.back(); t += h) {
    double v;
    if (At(s, t, &v)) {
      tg.push_back(t);
      sg.push_back(v);
    }
  }
  const int K = static_cast<int>(std::ceil(max_delay_s / h));
  std::vector<double> corr(2 * K + 1, -2.0);
  for (int k = -K; k <= K; ++k) {
    // Source at t matches target at t - tau: correlate s(t) with d(t - k h).
    double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
    int n = 0;
    for (size_t g = 0; g < tg.size(); ++g) {
      double v;
      if (!At(d, tg[g] - k * h, &v)) continue;
      sa += sg[g];
      sb += v;
      saa += sg[g] * sg[g];
      sbb += v * v;
      sab += sg[g] * v;
      ++n;
    }
    if (n < 10) continue;
    const double va = saa - sa * sa / n, vb = sbb - sb * sb / n;
    if (!(va > 0) || !(vb > 0)) continue;
    corr[k + K] = (sab - sa * sb / n) / std::sqrt(va * vb);
  }
  const int best = static_cast<int>(std::max_element(corr.begin(), corr.end()) - corr.begin());
  if (corr[best] < -1.5) return out;
  double frac = 0;
  if (best > 0 && best < 2 * K && corr[best - 1] > -1.5 && corr[best + 1] > -1.5) {
    const double a = corr[best - 1], b = corr[best], c = corr[best + 1];
    const double den = a - 2 * b + c;
    if (den < 0) frac = std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
  }
  out.ok = true;
  out.peak = corr[best];
  out.tau_s = (best - K + frac) * h;
  return out;
}

}  // namespace tdvio
