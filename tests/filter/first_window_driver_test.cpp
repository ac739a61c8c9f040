// The first-window driver's policy (filter/first_window_driver.h) against a scripted host:
// when a pass or the coarse td search runs, at which td, which run it keeps, and that a
// failed run leaves the filter it replaced. The estimator-level behaviour on simulated runs
// is in first_window_test.cpp.
#include "filter/first_window_driver.h"

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "filter/estimator_mode.h"
#include "propagation/imu_buffer.h"
#include "state/state.h"
#include "state/state_helper.h"

namespace tdvio {
namespace {

// A mode that only reports what the script says about its updates.
class ScriptedMode : public EstimatorMode {
 public:
  ScriptedMode(int updates, bool attempted) : updates_(updates), attempted_(attempted) {}
  bool StaticGuess(const CameraFrame&, int64_t, const ImuBuffer&, const CameraImuCalibration&,
                   InitGuess*, std::string*, const Eigen::Matrix3d*) override {
    return false;
  }
  bool UpdatesInitialFrame() const override { return true; }
  bool NeedsDistinctTimes() const override { return true; }
  int FirstWindowFrames() const override { return 20; }
  ModeUpdate Update(State*, const CameraFrame&, const FrameContext&) override { return {}; }
  int updates_done() const override { return updates_; }
  bool first_update_attempted() const override { return attempted_ || updates_ > 0; }
  std::unique_ptr<EstimatorMode> Fresh() const override {
    return std::make_unique<ScriptedMode>(0, false);
  }

 private:
  int updates_;
  bool attempted_;
};

// What a run at a td gives: "" or a failure, its first update, tracks used, and td after.
struct ScriptedRun {
  std::string why;
  int updates = 1;
  int64_t tracks_used = 10;
  double td_after_s = 0.0;  // the run's td estimate at its end
};

std::unique_ptr<State> StateWithTd(double td_s, double td_sigma_s) {
  auto s = std::make_unique<State>(ImuStateValue(), Eigen::Quaterniond::Identity(),
                                   Eigen::Vector3d::Zero(), td_s, 0);
  StateHelper::AddToCovariance(s.get(), &s->td(),
                               Eigen::MatrixXd::Identity(1, 1) * td_sigma_s * td_sigma_s);
  return s;
}

class ScriptedHost : public FirstWindowHost {
 public:
  ScriptedHost() {
    for (int k = 0; k <= 400; ++k) {
      ImuSample s;
      s.t_ns = k * 5'000'000;  // 200 Hz over 2 s
      imu_.Add(s);
    }
  }
  const State& filter_state() const override { return *filter_.state; }
  const EstimatorMode& filter_mode() const override { return *filter_.mode; }
  const ImuBuffer& imu_data() const override { return imu_; }
  FilterParts TakeFilter() override { return std::move(filter_); }
  void PutFilter(FilterParts parts) override { filter_ = std::move(parts); }
  std::string RunWindow(const InitGuess& guess, const std::vector<CameraFrame>& frames,
                        const EstimatorMode&, double td_s, FirstWindowRun* run) override {
    runs_td_ms.push_back(td_s * 1e3);
    guess_vx.push_back(guess.x.v_G_I.x());
    frames_seen = frames.size();
    const auto it = script.find(static_cast<int>(std::lround(td_s * 1e3)));
    const ScriptedRun r = it == script.end() ? ScriptedRun() : it->second;
    if (!r.why.empty()) return r.why;
    filter_.state = StateWithTd(r.td_after_s, 0.001);
    filter_.mode = std::make_unique<ScriptedMode>(r.updates, true);
    run->tracks_used = r.tracks_used;
    run->attempted = true;
    run->attempt_failed = r.updates == 0;
    return "";
  }
  void AdoptMonitor(FirstWindowRun*) override { ++adopted; }

  void SetFilter(double td_s, int updates, bool attempted) {
    filter_.state = StateWithTd(td_s, 0.02);
    filter_.mode = std::make_unique<ScriptedMode>(updates, attempted);
  }
  const State* state_ptr() const { return filter_.state.get(); }

  std::map<int, ScriptedRun> script;  // by td in ms
  std::vector<double> runs_td_ms;
  std::vector<double> guess_vx;
  size_t frames_seen = 0;
  int adopted = 0;

 private:
  ImuBuffer imu_;
  FilterParts filter_;
};

EstimatorOptions Options() {
  EstimatorOptions o;
  o.estimate_td = true;
  o.prior.td_sigma_s = 0.050;
  o.msckf.relinearize_min_td_change_s = 0.001;
  o.msckf.relinearize_passes = 2;
  o.msckf.td_search_sigmas = 2.0;
  o.msckf.td_search_step_sigma = 1.0;
  return o;
}

CameraFrame FrameAt(int64_t t_ns) {
  CameraFrame f;
  f.t_ns = t_ns;
  return f;
}

// Records frames 0, 50, ..., (n-1) * 50 ms started at td 0; the filter's first update
// comes with the last one and moves td to td_after_s.
void Record(FirstWindowDriver* d, ScriptedHost* host, int n, double td_after_s) {
  host->SetFilter(0.0, 0, false);
  d->Start(InitGuess(), 0.0, FrameAt(0));
  for (int k = 1; k < n; ++k) {
    if (k == n - 1) host->SetFilter(td_after_s, 1, true);
    d->OnFrame(FrameAt(k * 50'000'000LL), host->filter_mode(), host->filter_state().td().td_s());
  }
}

TEST(FirstWindowDriver, RunsPassesAtTheUpdatedTdUntilItSettles) {
  ScriptedHost host;
  FirstWindowDriver d(Options(), 20);
  host.script[30].td_after_s = 0.0312;  // the pass at 30 ms moves it on by 1.2 ms
  host.script[31].td_after_s = 0.0313;  // ... the second by 0.1 ms: settled
  Record(&d, &host, 5, 0.030);          // the first update moved td 0 -> 30 ms
  EXPECT_TRUE(d.holds_window());
  d.RunDue(&host, false);
  ASSERT_EQ(host.runs_td_ms.size(), 2u);  // relinearize_passes = 2
  EXPECT_DOUBLE_EQ(host.runs_td_ms[0], 30.0);
  EXPECT_DOUBLE_EQ(host.runs_td_ms[1], 31.2);
  EXPECT_EQ(host.frames_seen, 5u);
  EXPECT_EQ(host.adopted, 2);
  EXPECT_DOUBLE_EQ(host.filter_state().td().td_s(), 0.0313);
  const std::string m = d.TakeMessage();
  EXPECT_NE(m.find("first window re-linearised at td 30.000 ms (pass 1"), std::string::npos) << m;
  EXPECT_NE(m.find("(pass 2"), std::string::npos) << m;
  EXPECT_TRUE(d.TakeMessage().empty());
  EXPECT_FALSE(d.holds_window());
}

TEST(FirstWindowDriver, WaitsForTheImuToCoverTheWindowAtTheNewTd) {
  ScriptedHost host;  // IMU to 2 s
  FirstWindowDriver d(Options(), 50);
  Record(&d, &host, 41, 0.030);  // last frame at 2.0 s: + 30 ms is beyond the IMU
  d.RunDue(&host, false);
  EXPECT_TRUE(host.runs_td_ms.empty());
  EXPECT_TRUE(d.holds_window());
  d.RunDue(&host, true);  // the input has ended: ... still not covered, still waiting
  EXPECT_TRUE(host.runs_td_ms.empty());
}

TEST(FirstWindowDriver, AFailedPassKeepsTheFilterItWouldHaveReplaced) {
  ScriptedHost host;
  FirstWindowDriver d(Options(), 20);
  host.script[30].why = "td moved back beyond the window";
  Record(&d, &host, 5, 0.030);
  const State* before = host.state_ptr();
  d.RunDue(&host, false);
  EXPECT_EQ(host.state_ptr(), before);
  EXPECT_EQ(host.adopted, 0);
  EXPECT_EQ(d.TakeMessage(), "first window not re-linearised: td moved back beyond the window");
  EXPECT_FALSE(d.holds_window());
}

TEST(FirstWindowDriver, CoarseSearchKeepsTheRunThatUsedTheMostTracks) {
  ScriptedHost host;
  FirstWindowDriver d(Options(), 30);
  host.SetFilter(0.0, /*updates=*/0, /*attempted=*/false);
  d.Start(InitGuess(), 0.0, FrameAt(0));
  // The first update is tried at frame 3 without a usable track; the search is due
  // ceil(2 sigma / 50 ms) = 2 frames later.
  for (int k = 1; k <= 6 && !d.search_due(); ++k) {
    if (k == 3) host.SetFilter(0.0, 0, true);
    d.OnFrame(FrameAt(k * 50'000'000LL), host.filter_mode(), 0.0);
  }
  ASSERT_TRUE(d.search_due());
  host.script[0].updates = 0;             // the prior mean: no usable track
  host.script[50].tracks_used = 12;
  host.script[50].td_after_s = 0.0498;    // moved by 0.2 ms: no pass after
  host.script[-50].tracks_used = 30;
  host.script[-50].td_after_s = -0.0503;  // the most tracks: kept
  host.script[100].why = "no state";
  host.script[-100].tracks_used = 5;
  d.RunDue(&host, false);
  EXPECT_FALSE(d.search_due());
  ASSERT_EQ(host.runs_td_ms.size(), 5u);  // 0, +50, -50, +100, -100: nearest first
  EXPECT_DOUBLE_EQ(host.runs_td_ms[0], 0.0);
  EXPECT_DOUBLE_EQ(host.runs_td_ms[1], 50.0);
  EXPECT_DOUBLE_EQ(host.runs_td_ms[2], -50.0);
  EXPECT_DOUBLE_EQ(host.filter_state().td().td_s(), -0.0503);
  EXPECT_EQ(host.adopted, 1);
  const std::string m = d.TakeMessage();
  EXPECT_NE(m.find("coarse td search: first window run at td -50.000 ms (of 5 td values; its "
                   "first update used 30 tracks)"),
            std::string::npos)
      << m;
}

TEST(FirstWindowDriver, CoarseSearchWithoutAnUpdatingRunKeepsTheFilter) {
  ScriptedHost host;
  FirstWindowDriver d(Options(), 30);
  host.SetFilter(0.0, 0, true);
  d.Start(InitGuess(), 0.0, FrameAt(0));
  for (int k = 1; k <= 6 && !d.search_due(); ++k) {
    d.OnFrame(FrameAt(k * 50'000'000LL), host.filter_mode(), 0.0);
  }
  ASSERT_TRUE(d.search_due());
  for (int td_ms : {0, 50, -50, 100, -100}) host.script[td_ms].updates = 0;
  const State* before = host.state_ptr();
  d.RunDue(&host, false);
  EXPECT_EQ(host.state_ptr(), before);
  EXPECT_EQ(host.adopted, 0);
  EXPECT_EQ(d.TakeMessage(),
            "coarse td search: no run of the first window determined td (5 td values)");
}

TEST(FirstWindowDriver, DisabledAfterALossRecordsNothing) {
  ScriptedHost host;
  FirstWindowDriver d(Options(), 20);
  d.Disable();
  Record(&d, &host, 5, 0.030);
  d.RunDue(&host, false);
  EXPECT_TRUE(host.runs_td_ms.empty());
  EXPECT_FALSE(d.holds_window());
}

}  // namespace
}  // namespace tdvio
