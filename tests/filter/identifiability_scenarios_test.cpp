// The identifiability monitor on the simulator's named scenarios (general motion: nothing
// may be flagged once the first window is full, except where the scenario's motion itself is
// degenerate) and on a simulated run with degenerate segments spliced in. Prints the table
// of docs/RESULTS.md ("Identifiability monitor").
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/time.h"
#include "filter/identifiability_monitor.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

struct Flagged {
  double judged_s = 0, weak_s = 0, degenerate_s = 0;
  std::string first_reason;
};

// Runs the monitor over the IMU stream, judged at 20 Hz, and sums the time of each verdict
// from t_from_s (after the start) on.
Flagged RunMonitor(const std::vector<ImuSample>& imu, const ImuNoise& noise, double t_from_s) {
  IdentifiabilityMonitor m(IdentifiabilityOptions{}, noise.gyro_noise_density,
                           noise.accel_noise_density);
  Flagged f;
  const int64_t t0 = imu.front().t_ns;
  int64_t next = t0;
  int64_t last_t = -1;
  Identifiability last = Identifiability::kIdentifiable;
  for (const ImuSample& s : imu) {
    m.AddImu(s.t_ns, s.w_I_rad_s, s.a_I_mps2);
    if (s.t_ns < next) continue;
    next += 50'000'000;
    if (!m.Update()) continue;
    const double t_s = NsToSeconds(s.t_ns - t0);
    if (last_t >= 0 && t_s >= t_from_s) {
      const double dt = NsToSeconds(s.t_ns - last_t);
      f.judged_s += dt;
      if (last == Identifiability::kWeak) f.weak_s += dt;
      if (last == Identifiability::kDegenerate) f.degenerate_s += dt;
      if (last != Identifiability::kIdentifiable && f.first_reason.empty()) {
        f.first_reason = m.current().reason;
      }
    }
    last_t = s.t_ns;
    last = m.current().status;
  }
  return f;
}

TEST(IdentifiabilityScenarios, GeneralMotionIsNotFlaggedAfterTheFirstWindow) {
  const IdentifiabilityOptions o;
  std::printf("%-10s %10s %10s %14s  %s\n", "scenario", "judged [s]", "weak [s]", "degenerate [s]",
              "first reason");
  for (const std::string& name : sim::ScenarioNames()) {
    sim::SimulationConfig cfg = sim::ScenarioConfig(name);
    cfg.duration_s = std::min(cfg.duration_s, 40.0);
    const sim::SimulatedRun run = sim::Simulate(cfg, 7);
    const Flagged f =
        RunMonitor(run.dataset.imu, run.truth.noise, o.window_s);
    std::printf("%-10s %10.1f %10.1f %14.1f  %s\n", name.c_str(), f.judged_s, f.weak_s,
                f.degenerate_s, f.first_reason.c_str());
    EXPECT_GT(f.judged_s, cfg.duration_s - o.window_s - 1.0) << name;
    EXPECT_EQ(f.degenerate_s, 0.0) << name << ": " << f.first_reason;
    if (cfg.encoder.kind == sim::EncoderSimConfig::Kind::kWheel) {
      // ks-wheel*: the platform only yaws, by design (wheel odometry); flagged all along.
      EXPECT_GT(f.weak_s, 0.95 * f.judged_s) << name;
      EXPECT_NE(f.first_reason.find("one axis"), std::string::npos) << name << ": " << f.first_reason;
      continue;
    }
    EXPECT_LT(f.weak_s, 0.05 * f.judged_s) << name << ": " << f.first_reason;
  }
}

}  // namespace
}  // namespace tdvio
