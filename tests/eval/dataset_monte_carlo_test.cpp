// The dataset Monte Carlo (eval/dataset_monte_carlo.h): its statistics on known samples, its
// option checks, and short re-noised replays of the project's own simulator data.
#include "eval/dataset_monte_carlo.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace eval {
namespace {

const double kInf = std::numeric_limits<double>::infinity();

// 1..10 shuffled: numpy's percentile gives median 5.5, p10 1.9, p90 9.1.
const std::vector<double> kOneToTen = {5, 1, 4, 2, 3, 10, 7, 6, 9, 8};

TEST(DatasetMonteCarloStatistics, DescribeAKnownSample) {
  const Distribution d = Describe(kOneToTen);
  EXPECT_EQ(d.n, 10);
  EXPECT_DOUBLE_EQ(d.mean, 5.5);
  EXPECT_DOUBLE_EQ(d.median, 5.5);
  EXPECT_DOUBLE_EQ(d.p10, 1.9);
  EXPECT_DOUBLE_EQ(d.p90, 9.1);
  EXPECT_DOUBLE_EQ(d.min, 1.0);
  EXPECT_DOUBLE_EQ(d.max, 10.0);
  // An odd count has its median on a sample; a skewed sample's mean is not its median.
  const Distribution odd = Describe({100.0, 2.0, 1.0});
  EXPECT_DOUBLE_EQ(odd.median, 2.0);
  EXPECT_DOUBLE_EQ(odd.mean, 103.0 / 3.0);
  EXPECT_DOUBLE_EQ(odd.p10, 1.2);   // pos 0.2 between 1 and 2
  EXPECT_DOUBLE_EQ(odd.p90, 80.4);  // pos 1.8 between 2 and 100
}

TEST(DatasetMonteCarloStatistics, PercentileEndsAndEmpty) {
  EXPECT_DOUBLE_EQ(Percentile(kOneToTen, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Percentile(kOneToTen, 1.0), 10.0);
  EXPECT_DOUBLE_EQ(Percentile(kOneToTen, 0.25), 3.25);
  EXPECT_DOUBLE_EQ(Percentile({4.0}, 0.9), 4.0);
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
  const Distribution empty = Describe({});
  EXPECT_EQ(empty.n, 0);
  EXPECT_TRUE(std::isnan(empty.mean));
  EXPECT_TRUE(std::isnan(empty.median));
  EXPECT_TRUE(std::isnan(empty.min));
  EXPECT_TRUE(std::isnan(empty.max));
}

TEST(DatasetMonteCarloStatistics, FractionBelowIsStrict) {
  EXPECT_DOUBLE_EQ(FractionBelow(kOneToTen, 4.0), 0.3);  // 1, 2, 3
  EXPECT_DOUBLE_EQ(FractionBelow(kOneToTen, 4.5), 0.4);
  EXPECT_DOUBLE_EQ(FractionBelow(kOneToTen, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(FractionBelow(kOneToTen, 11.0), 1.0);
  EXPECT_TRUE(std::isnan(FractionBelow({}, 1.0)));
  EXPECT_TRUE(std::isnan(FractionBelow(kOneToTen, std::nan(""))));
  EXPECT_TRUE(std::isnan(FractionBelow(kOneToTen, kInf)));
}

DatasetMonteCarloOptions ValidOptions() {
  DatasetMonteCarloOptions o;
  o.truth.intrinsics = sim::CameraSimConfig::EurocIntrinsics();
  o.guess.intrinsics = o.truth.intrinsics;
  return o;
}

void ExpectReason(const DatasetMonteCarloOptions& o, const std::string& field) {
  const std::string why = o.validate();
  EXPECT_NE(why.find(field), std::string::npos) << "'" << why << "' should name " << field;
}

TEST(DatasetMonteCarloOptions, ValidateNamesTheField) {
  EXPECT_EQ(ValidOptions().validate(), "");
  ExpectReason(DatasetMonteCarloOptions{}, "truth.intrinsics");  // no intrinsics by default
  DatasetMonteCarloOptions o = ValidOptions();
  o.trials = 0;
  ExpectReason(o, "trials");
  o.trials = 100001;
  ExpectReason(o, "trials");
  o = ValidOptions();
  o.threads = 0;
  ExpectReason(o, "threads");
  o.threads = 65;
  ExpectReason(o, "threads");
  o = ValidOptions();
  o.pixel_sigma_px = -0.1;
  ExpectReason(o, "pixel_sigma_px");
  o.pixel_sigma_px = std::nan("");
  ExpectReason(o, "pixel_sigma_px");
  o = ValidOptions();
  o.end_s = -1.0;
  ExpectReason(o, "end_s");
  o.end_s = kInf;
  ExpectReason(o, "end_s");
  o = ValidOptions();
  o.estimator.update.pixel_sigma_px = -1.0;
  ExpectReason(o, "estimator: ");
  ExpectReason(o, "update.pixel_sigma_px");
  o = ValidOptions();
  o.truth_pixels.min_depth_m = -1.0;
  ExpectReason(o, "truth_pixels");
  // Zero pixel noise (the true pixels themselves) and zero end time (all data) are fine.
  o = ValidOptions();
  o.pixel_sigma_px = 0.0;
  o.end_s = 0.0;
  EXPECT_EQ(o.validate(), "");
}

struct SimulatedCase {
  sim::SimulatedRun run;
  DatasetMonteCarloOptions options;
};

// qs-vio (td 15 ms, landmarks in G) for 8 s, replayed for 6 s from the ground truth, with
// the true calibration as the initial guess.
SimulatedCase ShortQsVio() {
  sim::SimulationConfig c = sim::ScenarioConfig("qs-vio");
  c.duration_s = 8.0;
  SimulatedCase k{sim::Simulate(c, 3), {}};
  DatasetMonteCarloOptions& o = k.options;
  o.estimator.mode = FilterMode::kMsckf;
  o.estimator.init.mode = InitMode::kGroundTruth;
  o.estimator.update.pixel_sigma_px = k.run.truth.pixel_noise_px;
  o.guess = k.run.truth.calib;
  o.truth = k.run.truth.calib;
  o.noise = k.run.truth.noise;
  o.trials = 2;
  o.threads = 2;
  o.seed = 7;
  o.pixel_sigma_px = k.run.truth.pixel_noise_px;
  o.end_s = 6.0;
  return k;
}

int64_t CountObservations(const Dataset& ds) {
  int64_t n = 0;
  for (const CameraFrame& f : ds.frames) n += static_cast<int64_t>(f.features.size());
  return n;
}

void ExpectSameRun(const DatasetMonteCarloTrial& a, const DatasetMonteCarloTrial& b) {
  EXPECT_EQ(a.noise_seed, b.noise_seed);
  EXPECT_EQ(a.ok, b.ok);
  EXPECT_EQ(a.frames_used, b.frames_used);
  EXPECT_EQ(a.ate_none_m, b.ate_none_m);
  EXPECT_EQ(a.ate_posyaw_m, b.ate_posyaw_m);
  EXPECT_EQ(a.td_error_ms, b.td_error_ms);
  EXPECT_EQ(a.ext_trans_vec_mm, b.ext_trans_vec_mm);
  EXPECT_EQ(a.yaw_sigma_deg, b.yaw_sigma_deg);
}

TEST(RunDatasetMonteCarlo, TwoTrialsOnTheSimulatorAreDeterministicAndDiffer) {
  const SimulatedCase k = ShortQsVio();
  const Dataset& ds = k.run.dataset;
  const DatasetMonteCarloSummary s = RunDatasetMonteCarlo(ds, k.options);

  const int64_t n = CountObservations(ds);
  EXPECT_EQ(s.model_check.observations, n);
  EXPECT_EQ(s.model_check.count, n);  // every observation has a true pixel
  EXPECT_EQ(s.recorded.name, "recorded");
  EXPECT_EQ(s.recorded.index, -1);
  EXPECT_TRUE(s.recorded.ok) << s.recorded.failure;
  ASSERT_EQ(s.trials.size(), 2u);
  int ok = 0;
  for (size_t i = 0; i < s.trials.size(); ++i) {
    const DatasetMonteCarloTrial& t = s.trials[i];
    EXPECT_EQ(t.index, static_cast<int>(i));
    EXPECT_EQ(t.name, std::to_string(i));
    EXPECT_TRUE(t.ok) << t.failure;
    EXPECT_EQ(t.counts.renoised, n);
    EXPECT_EQ(t.counts.kept(), 0);
    EXPECT_GT(t.frames_used, 30);  // 6 s at 10 Hz, less the first window
    // 6 s of qs-vio from the truth: centimetres, and td to well under a millisecond.
    EXPECT_LT(t.ate_none_m, 0.2);
    EXPECT_LT(std::abs(t.td_error_ms), 1.0);
    EXPECT_GT(t.td_sigma_ms, 0.0);
    ok += t.ok ? 1 : 0;
  }
  // Other noise draws: other seeds and other estimates (to the last bit, not by tolerance).
  EXPECT_NE(s.trials[0].noise_seed, s.trials[1].noise_seed);
  EXPECT_NE(s.trials[0].ate_none_m, s.trials[1].ate_none_m);
  EXPECT_NE(s.trials[0].td_error_ms, s.trials[1].td_error_ms);
  EXPECT_NE(s.trials[0].ate_none_m, s.recorded.ate_none_m);

  // The summary counts and statistics are those of the rows.
  EXPECT_EQ(s.trials_ok, ok);
  ASSERT_EQ(s.metrics.size(), 6u);
  for (const MetricSummary& m : s.metrics) EXPECT_EQ(m.trials.n, ok) << m.json_key;
  const MetricSummary& ate = s.Metric("ate_none_m");
  const double a0 = s.trials[0].ate_none_m, a1 = s.trials[1].ate_none_m;
  EXPECT_DOUBLE_EQ(ate.trials.median, 0.5 * (a0 + a1));
  EXPECT_DOUBLE_EQ(ate.trials.min, std::min(a0, a1));
  EXPECT_DOUBLE_EQ(ate.trials.max, std::max(a0, a1));
  EXPECT_EQ(ate.recorded, s.recorded.ate_none_m);
  EXPECT_DOUBLE_EQ(ate.recorded_fraction_below, FractionBelow({a0, a1}, s.recorded.ate_none_m));
  const double e0 = s.trials[0].td_error_ms, e1 = s.trials[1].td_error_ms;
  EXPECT_DOUBLE_EQ(s.td_error_rmse_ms, std::sqrt(0.5 * (e0 * e0 + e1 * e1)));
  EXPECT_TRUE(s.mean_ext_trans_vec_mm.isApprox(
      0.5 * (s.trials[0].ext_trans_vec_mm + s.trials[1].ext_trans_vec_mm)));
  EXPECT_THROW(s.Metric("no_such_metric"), std::out_of_range);

  std::ostringstream table, json;
  PrintDatasetMonteCarlo(s, table);
  WriteDatasetMonteCarloJson(s, json);
  EXPECT_NE(table.str().find("2/2 re-noised trials ok"), std::string::npos) << table.str();
  EXPECT_NE(json.str().find("\"trials_ok\": 2"), std::string::npos) << json.str();
  EXPECT_NE(json.str().find("\"ate_none_m\": {"), std::string::npos) << json.str();

  // The same seed gives the same runs (on one thread too); another seed other draws.
  DatasetMonteCarloOptions same = k.options;
  same.threads = 1;
  const DatasetMonteCarloSummary again = RunDatasetMonteCarlo(ds, same);
  ExpectSameRun(again.recorded, s.recorded);
  ASSERT_EQ(again.trials.size(), 2u);
  for (size_t i = 0; i < 2; ++i) ExpectSameRun(again.trials[i], s.trials[i]);
  DatasetMonteCarloOptions other = k.options;
  other.seed = 8;
  other.trials = 1;
  const DatasetMonteCarloSummary o = RunDatasetMonteCarlo(ds, other);
  ASSERT_EQ(o.trials.size(), 1u);
  EXPECT_NE(o.trials[0].noise_seed, s.trials[0].noise_seed);
  EXPECT_NE(o.trials[0].ate_none_m, s.trials[0].ate_none_m);
  EXPECT_EQ(o.recorded.ate_none_m, s.recorded.ate_none_m);  // the recorded run has no draw
}

TEST(RunDatasetMonteCarlo, BadInputThrows) {
  SimulatedCase k = ShortQsVio();
  DatasetMonteCarloOptions bad = k.options;
  bad.trials = 0;
  EXPECT_THROW(RunDatasetMonteCarlo(k.run.dataset, bad), InputError);
  Dataset no_features = k.run.dataset;
  no_features.has_features = false;
  no_features.root = "/some/dataset";
  try {
    RunDatasetMonteCarlo(no_features, k.options);
    ADD_FAILURE() << "no InputError without features";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/some/dataset/mav0/cam0/features.csv"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace eval
}  // namespace tdvio
