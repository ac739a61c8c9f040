#include "calib/batch_residual_stats.h"

#include <algorithm>
#include <cmath>

namespace tdvio {
namespace calib {

BatchResidualStats NormStats(std::vector<double> norms) {
  BatchResidualStats s;
  s.count = static_cast<int64_t>(norms.size());
  if (norms.empty()) return s;
  double sum = 0, sum2 = 0;
  for (double v : norms) {
    sum += v;
    sum2 += v * v;
  }
  std::sort(norms.begin(), norms.end());
  const double n = static_cast<double>(norms.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sum2 / n);
  s.median = norms[norms.size() / 2];
  s.p95 = norms[std::min(norms.size() - 1, static_cast<size_t>(0.95 * n))];
  s.max = norms.back();
  return s;
}

BatchResidualStats CornerStats(const ceres::Problem& problem,
                               const std::vector<std::pair<ceres::ResidualBlockId, size_t>>& ids,
                               double sigma_px, double outlier_sigmas) {
  std::vector<double> norms;
  norms.reserve(ids.size());
  Eigen::Vector2d sum = Eigen::Vector2d::Zero(), sum2 = Eigen::Vector2d::Zero();
  int64_t outliers = 0;
  for (const auto& id : ids) {
    double cost = 0;
    Eigen::Vector2d r;
    if (!problem.EvaluateResidualBlock(id.first, false, &cost, r.data(), nullptr)) continue;
    r *= sigma_px;
    norms.push_back(r.norm());
    sum += r;
    sum2 += r.cwiseProduct(r);
    if (r.norm() > outlier_sigmas * sigma_px) ++outliers;
  }
  BatchResidualStats s = NormStats(norms);
  if (s.count > 0) {
    const double n = static_cast<double>(s.count);
    s.mean_uv = sum / n;
    s.std_uv = (sum2 / n - s.mean_uv.cwiseProduct(s.mean_uv)).cwiseMax(0.0).cwiseSqrt();
  }
  s.outliers = outliers;
  return s;
}

BatchResidualStats WhitenedStats(const ceres::Problem& problem,
                                 const std::vector<ceres::ResidualBlockId>& ids) {
  std::vector<double> norms;
  norms.reserve(ids.size());
  for (ceres::ResidualBlockId id : ids) {
    const int n = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    std::vector<double> r(static_cast<size_t>(n));
    double cost = 0;
    if (!problem.EvaluateResidualBlock(id, false, &cost, r.data(), nullptr)) continue;
    norms.push_back(std::sqrt(2.0 * cost));
  }
  return NormStats(norms);
}

}  // namespace calib
}  // namespace tdvio
