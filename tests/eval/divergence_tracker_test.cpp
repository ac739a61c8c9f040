#include "eval/divergence_tracker.h"

#include <cmath>

#include <gtest/gtest.h>

namespace tdvio {
namespace {

constexpr double kThreshold = 150.0, kHold = 1.0, kDt = 0.05;

// Frames at 20 Hz from t0 to t1 with one NEES value, beyond the bound above kThreshold
// (nan: a covariance that is not positive definite, beyond as well).
void Frames(DivergenceTracker* d, double t0, double t1, double nees) {
  for (double t = t0; t < t1 - 1e-9; t += kDt) d->AddFrame(t, !(nees <= kThreshold));
}

TEST(DivergenceTracker, ConsistentRunIsNeitherDivergedNorSilent) {
  DivergenceTracker d(kHold);
  Frames(&d, 0, 10, 15.0);
  d.AddFrame(10.0, true);  // one outlier frame is not a divergence
  Frames(&d, 10.05, 20, 15.0);
  d.Finish();
  EXPECT_FALSE(d.diverged());
  EXPECT_FALSE(d.silent());
  EXPECT_TRUE(std::isnan(d.onset_s()));
  EXPECT_TRUE(std::isnan(d.detection_delay_s()));
}

TEST(DivergenceTracker, DivergenceWithoutLossIsSilent) {
  DivergenceTracker d(kHold);
  Frames(&d, 0, 5, 15.0);
  Frames(&d, 5, 8, 1e5);
  d.Finish();
  EXPECT_TRUE(d.diverged());
  EXPECT_TRUE(d.silent());
  EXPECT_NEAR(d.onset_s(), 5.0, 1e-9);
}

TEST(DivergenceTracker, NonPositiveCovarianceCountsAsAbove) {
  DivergenceTracker d(kHold);
  Frames(&d, 0, 5, std::nan(""));
  d.Finish();
  EXPECT_TRUE(d.silent());
}

TEST(DivergenceTracker, ReportedLossIsConfirmedWithItsDelay) {
  DivergenceTracker d(kHold);
  Frames(&d, 0, 5, 15.0);
  Frames(&d, 5, 6.5, 1e4);
  d.AddLoss(6.5);
  Frames(&d, 7, 20, 15.0);  // re-initialised and consistent again
  d.Finish();
  EXPECT_TRUE(d.diverged());
  EXPECT_FALSE(d.silent());
  EXPECT_FALSE(d.first_loss_false_alarm());
  EXPECT_NEAR(d.detection_delay_s(), 1.5, 1e-9);
}

TEST(DivergenceTracker, LossBeforeTheHoldStillConfirms) {
  DivergenceTracker d(kHold);
  Frames(&d, 0, 5, 15.0);
  Frames(&d, 5, 5.3, 1e4);
  d.AddLoss(5.3);
  d.Finish();
  EXPECT_TRUE(d.diverged());
  EXPECT_FALSE(d.silent());
  EXPECT_FALSE(d.first_loss_false_alarm());
  EXPECT_NEAR(d.detection_delay_s(), 0.3, 1e-9);
}

TEST(DivergenceTracker, LossOfAConsistentFilterIsAFalseAlarm) {
  DivergenceTracker d(kHold);
  Frames(&d, 0, 5, 15.0);
  d.AddLoss(5.0);
  Frames(&d, 5, 10, 15.0);
  d.Finish();
  EXPECT_FALSE(d.diverged());
  EXPECT_TRUE(d.first_loss_false_alarm());
  EXPECT_TRUE(std::isnan(d.detection_delay_s()));
}

TEST(DivergenceTracker, SecondDivergenceWithoutLossIsSilent) {
  DivergenceTracker d(kHold);
  Frames(&d, 0, 2, 1e4);
  d.AddLoss(2.0);
  Frames(&d, 2, 5, 15.0);
  Frames(&d, 5, 7, 1e4);  // diverged again and nobody noticed
  Frames(&d, 7, 8, 15.0);
  d.Finish();
  EXPECT_TRUE(d.silent());
  EXPECT_NEAR(d.onset_s(), 0.0, 1e-9);
}

}  // namespace
}  // namespace tdvio
