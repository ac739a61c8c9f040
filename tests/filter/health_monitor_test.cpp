#include "filter/health_monitor.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/time.h"

namespace tdvio {
namespace {

constexpr int64_t kFrameNs = 50'000'000;  // 20 Hz

// A map-mode frame with `used` observations updated, `gated` failing the gate.
FrameResult MapFrame(int used, int gated) {
  FrameResult r;
  r.observations.used = used;
  r.observations.gated = gated;
  r.status = used > 0 ? FrameStatus::kUpdated : FrameStatus::kNoUpdate;
  return r;
}

// Feeds n frames from frame index k0 and returns the first reason given ("" if none).
std::string Feed(HealthMonitor* m, int k0, int n, const FrameResult& r, double td_s = 0.01,
                 double v_sigma = 0.1, bool finite = true) {
  for (int k = k0; k < k0 + n; ++k) {
    const std::string why = m->AddFrame(k * kFrameNs, r, td_s, v_sigma, finite);
    if (!why.empty()) return why;
  }
  return "";
}

TEST(HealthMonitor, ConsistentGateRateIsHealthy) {
  HealthMonitor m{HealthOptions{}};
  // 1 in 30 gated: a consistent filter's rate at p = 0.97.
  EXPECT_EQ(Feed(&m, 0, 400, MapFrame(29, 1)), "");
}

TEST(HealthMonitor, MostlyGatedWindowIsDiverging) {
  HealthMonitor m{HealthOptions{}};
  EXPECT_EQ(Feed(&m, 0, 100, MapFrame(29, 1)), "");
  const std::string why = Feed(&m, 100, 100, MapFrame(10, 20));
  EXPECT_NE(why.find("diverging"), std::string::npos) << why;
  EXPECT_NE(why.find("chi-square gate"), std::string::npos) << why;
  // Declared once: silent until Reset.
  EXPECT_EQ(Feed(&m, 200, 10, MapFrame(0, 30)), "");
  m.Reset();
  EXPECT_EQ(Feed(&m, 210, 10, MapFrame(29, 1)), "");
}

TEST(HealthMonitor, FewGatedItemsAreNotEnoughToJudge) {
  HealthOptions o;
  o.window_s = 0.5;  // 11 frames at 20 Hz
  o.min_gated_items = 20;
  HealthMonitor m{o};
  // All gated, but 1 item per frame: at most 11 in a window, too few to judge the rate.
  EXPECT_EQ(Feed(&m, 0, 20, MapFrame(0, 1)), "");
  EXPECT_NE(Feed(&m, 20, 1, MapFrame(0, 20)), "");
}

TEST(HealthMonitor, GateRateIsJudgedOverAWholeWindowOnly) {
  HealthMonitor m{HealthOptions{}};  // 2 s window
  // Converging from the prior: most items gated over the first second, then consistent.
  EXPECT_EQ(Feed(&m, 0, 20, MapFrame(10, 20)), "");
  EXPECT_EQ(Feed(&m, 20, 200, MapFrame(29, 1)), "");
}

TEST(HealthMonitor, RefusedObservationsWithoutUpdateAreALockout) {
  HealthOptions o;
  o.max_gated_fraction = 1.0;  // only the lock-out can fire
  HealthMonitor m{o};
  EXPECT_EQ(Feed(&m, 0, 40, MapFrame(30, 0)), "");
  FrameResult behind;
  behind.status = FrameStatus::kNoUpdate;
  behind.observations.behind_camera = 30;
  // 2 s at 20 Hz after the last update.
  const std::string why = Feed(&m, 40, 60, behind);
  EXPECT_NE(why.find("locked out"), std::string::npos) << why;
}

TEST(HealthMonitor, MsckfAtRestWithoutParallaxIsNoLockout) {
  HealthMonitor m{HealthOptions{}};
  FrameResult rest;
  rest.status = FrameStatus::kNoUpdate;
  rest.msckf.tracks = 20;
  rest.msckf.too_short = 15;
  rest.msckf.triangulation_failed = 5;
  EXPECT_EQ(Feed(&m, 0, 200, rest), "") << "10 s at rest: nothing refused by the estimate";
  FrameResult gated = rest;
  gated.msckf.triangulation_failed = 0;
  gated.msckf.gated = 5;
  const std::string why = Feed(&m, 200, 60, gated);
  EXPECT_NE(why.find("tracks"), std::string::npos) << why;
}

TEST(HealthMonitor, PureSlamWhoseTracksEndTooShortIsStarved) {
  HealthMonitor m{HealthOptions{}};  // starved after 5 s, 20 items
  // Pure EKF-SLAM after its first window: landmarks updated, then every track ends before
  // it spans the initialisation's frames (2 per frame) and no landmark is left to update.
  FrameResult used;
  used.status = FrameStatus::kUpdated;
  used.observations.used = 30;
  EXPECT_EQ(Feed(&m, 0, 40, used), "");
  FrameResult starved;
  starved.status = FrameStatus::kNoUpdate;
  starved.msckf.ended_before_init = 2;
  // Declared once 5 s have passed since the last update (frame 39), not before.
  EXPECT_EQ(Feed(&m, 40, 99, starved), "") << "under 5 s without an update";
  const std::string why = Feed(&m, 139, 1, starved);
  EXPECT_NE(why.find("starved"), std::string::npos) << why;
  EXPECT_NE(why.find("slam.init_observations"), std::string::npos) << why;
  // An update in between starts the count again; too few such tracks are not enough.
  HealthMonitor m2{HealthOptions{}};
  EXPECT_EQ(Feed(&m2, 0, 40, used), "");
  FrameResult few = starved;
  few.msckf.ended_before_init = 0;
  EXPECT_EQ(Feed(&m2, 40, 200, few), "") << "10 s without update, no track ended short";
  EXPECT_EQ(Feed(&m2, 240, 1, used), "");
  EXPECT_EQ(Feed(&m2, 241, 100, few), "");
  EXPECT_EQ(Feed(&m2, 341, 9, starved), "") << "5 s since the update, but 18 tracks: under 20";
  EXPECT_NE(Feed(&m2, 350, 1, starved), "") << "20 tracks";
}

TEST(HealthMonitor, StateSanity) {
  {
    HealthMonitor m{HealthOptions{}};
    const std::string why = Feed(&m, 0, 1, MapFrame(30, 0), 1.5);
    EXPECT_NE(why.find("td 1500"), std::string::npos) << why;
  }
  {
    HealthMonitor m{HealthOptions{}};
    const std::string why = Feed(&m, 0, 1, MapFrame(30, 0), 0.0, 25.0);
    EXPECT_NE(why.find("velocity sigma"), std::string::npos) << why;
  }
  {
    HealthMonitor m{HealthOptions{}};
    const std::string why = Feed(&m, 0, 1, MapFrame(30, 0), 0.0, 0.1, false);
    EXPECT_NE(why.find("not finite"), std::string::npos) << why;
  }
  {
    HealthMonitor m{HealthOptions{}};
    const std::string why = Feed(&m, 0, 1, MapFrame(30, 0), std::nan(""));
    EXPECT_NE(why.find("diverged"), std::string::npos) << why;
  }
}

}  // namespace
}  // namespace tdvio
