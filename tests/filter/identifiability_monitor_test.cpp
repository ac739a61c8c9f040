#include "filter/identifiability_monitor.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/time.h"
#include "math/so3.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

constexpr double kRateHz = 200.0;
constexpr double kNoiseDensity = 1e-3;  // rad/s/sqrt(Hz): per-sample sigma 0.014 rad/s
constexpr double kAccelNoiseDensity = 2e-3;  // m/s^2/sqrt(Hz)
const Eigen::Vector3d kBias(0.01, -0.02, 0.005);

// IMU samples over [t0, t1) of the rate w(t) plus the bias and white noise, the specific
// force f(t) (default: at rest, gravity only) plus white noise.
std::vector<MotionSample> Stream(const std::function<Eigen::Vector3d(double)>& w, double t0,
                                 double t1, uint64_t seed,
                                 const std::function<Eigen::Vector3d(double)>& f = {}) {
  sim::SimRng rng = testing::TestRng(seed);
  std::vector<MotionSample> out;
  const double sigma = kNoiseDensity * std::sqrt(kRateHz);
  const double sigma_f = kAccelNoiseDensity * std::sqrt(kRateHz);
  for (double t = t0; t < t1 - 1e-9; t += 1.0 / kRateHz) {
    const Eigen::Vector3d f_t = f ? f(t) : Eigen::Vector3d(0, 0, 9.81);
    out.push_back({SecondsToNs(t), w(t) + kBias + sigma * rng.Normal3(), f_t + sigma_f * rng.Normal3()});
  }
  return out;
}

// The statistic against the gyro noise alone (no floor): its scale is then testable.
IdentifiabilityOptions NoFloor() {
  IdentifiabilityOptions o;
  o.excitation_floor_rad_s2 = 0.0;
  o.translation_floor_mps3 = 0.0;
  return o;
}

IdentifiabilityVerdict Judge(const std::function<Eigen::Vector3d(double)>& w, uint64_t seed,
                             const IdentifiabilityOptions& o = IdentifiabilityOptions{}) {
  return JudgeIdentifiability(Stream(w, 0.0, 3.0, seed), o, kNoiseDensity, kAccelNoiseDensity);
}

// A board waved for calibration: rates up to ~1.5 rad/s, changing within a second.
Eigen::Vector3d General(double t) {
  return {1.5 * std::sin(2.3 * t), 1.2 * std::cos(1.7 * t), 1.0 * std::sin(3.1 * t + 1.0)};
}

// Gentle motion (a slow flight): identifiable against the gyro noise, weak against the floor.
Eigen::Vector3d Gentle(double t) {
  return {0.6 * std::sin(1.3 * t), 0.45 * std::cos(0.7 * t), 0.3 * std::sin(2.1 * t + 1.0)};
}

TEST(Identifiability, NoRotationIsDegenerate) {
  const IdentifiabilityVerdict v = Judge([](double) { return Eigen::Vector3d::Zero(); }, 1);
  EXPECT_EQ(v.status, Identifiability::kDegenerate);
  EXPECT_NE(v.reason.find("no rotation, constant specific force"), std::string::npos) << v.reason;
}

TEST(Identifiability, ConstantRotationalVelocityIsDegenerate) {
  const IdentifiabilityVerdict v =
      Judge([](double) { return Eigen::Vector3d(0.5, -0.3, 0.2); }, 2);
  EXPECT_EQ(v.status, Identifiability::kDegenerate);
  EXPECT_NE(v.reason.find("constant rotational velocity"), std::string::npos) << v.reason;
}

// Eq. 55 with k1 = 0: the rate vector itself turns at a constant rate, w = exp([k2 x] t) k0
// (a coning motion). Its angular acceleration is large, yet eq. 49 explains all of it.
TEST(Identifiability, ConingMotionOfEq55IsDegenerate) {
  const Eigen::Vector3d k2(0.0, 0.0, 2.0), k0(0.6, 0.0, 0.3);
  const IdentifiabilityVerdict v = Judge([&](double t) { return so3::Exp(k2 * t) * k0; }, 3);
  EXPECT_EQ(v.status, Identifiability::kDegenerate);
  EXPECT_NE(v.reason.find("eq. 49"), std::string::npos) << v.reason;
}

TEST(Identifiability, RotationAboutOneAxisIsWeak) {
  const IdentifiabilityVerdict v =
      Judge([](double t) { return Eigen::Vector3d(0.8 * std::sin(2.0 * t), 0, 0); }, 4);
  EXPECT_EQ(v.status, Identifiability::kWeak) << v.reason << " snr " << v.excitation_snr;
  EXPECT_NE(v.reason.find("one axis"), std::string::npos) << v.reason;
}

TEST(Identifiability, GeneralRotationIsIdentifiable) {
  for (uint64_t seed = 5; seed < 10; ++seed) {
    const IdentifiabilityVerdict v = Judge(General, seed);
    EXPECT_EQ(v.status, Identifiability::kIdentifiable) << v.reason << " snr " << v.excitation_snr;
    EXPECT_GT(v.excitation_snr, 4.0);
  }
}

// A consistent noise model: on pure noise around a constant rate the unexplained part is
// at the noise level (the statistic's scale is right).
// No rotation but an accelerating platform: the specific force changes, which the
// rotational constraint alone would miss (Lemma 6.2).
TEST(Identifiability, TranslationWithoutRotationIsIdentifiable) {
  const IdentifiabilityVerdict v = JudgeIdentifiability(
      Stream([](double) { return Eigen::Vector3d::Zero(); }, 0.0, 3.0, 18,
             [](double t) {
               return Eigen::Vector3d(3.0 * std::sin(3.0 * t), 2.0 * std::cos(2.3 * t), 9.81);
             }),
      IdentifiabilityOptions{}, kNoiseDensity, kAccelNoiseDensity);
  EXPECT_EQ(v.status, Identifiability::kIdentifiable) << v.reason << " " << v.excitation_snr;
}

TEST(Identifiability, GentleRotationIsWeakAgainstTheCameraFloor) {
  const IdentifiabilityVerdict with_floor = Judge(Gentle, 17);
  EXPECT_NE(with_floor.status, Identifiability::kIdentifiable) << with_floor.excitation_snr;
  std::cout << "gentle motion: excitation " << with_floor.excitation_snr << " (floor), "
            << Judge(Gentle, 17, NoFloor()).excitation_snr << " (gyro noise only)\n";
  const IdentifiabilityVerdict gyro_only = Judge(Gentle, 17, NoFloor());
  EXPECT_EQ(gyro_only.status, Identifiability::kIdentifiable) << gyro_only.excitation_snr;
}

TEST(Identifiability, ExcitationOfPureNoiseIsAboutOne) {
  for (uint64_t seed = 11; seed < 16; ++seed) {
    const IdentifiabilityVerdict v =
        Judge([](double) { return Eigen::Vector3d(0.2, 0.1, 0); }, seed, NoFloor());
    EXPECT_GT(v.excitation_snr, 0.6);
    EXPECT_LT(v.excitation_snr, 1.5);
  }
}

// The filter's own information on td over the window: the fraction of its variance removed.
TEST(IdentifiabilityMonitor, ReportsTheTdVarianceTheFilterRemovedOverTheWindow) {
  IdentifiabilityOptions o;  // 3 s window
  IdentifiabilityMonitor m(o, kNoiseDensity, kAccelNoiseDensity);
  const std::vector<MotionSample> s = Stream(General, 0, 10, 51);
  int k = 0;
  double at_5s = std::nan("");
  for (const MotionSample& g : s) {
    m.AddImu(g.t_ns, g.w_rad_s, g.f_mps2);
    if (++k % 10 != 0) continue;
    const double t = NsToSeconds(g.t_ns);
    // sigma halves every 3 s until 6 s, then stays (converged).
    const double sigma = t < 6.0 ? 0.010 * std::pow(0.5, t / 3.0) : 0.0025;
    m.AddTdSigma(g.t_ns, sigma);
    m.Update();
    if (t >= 5.0 && std::isnan(at_5s)) at_5s = m.current().td_variance_reduction;
    if (t < 2.9) {
      EXPECT_TRUE(std::isnan(m.current().td_variance_reduction));
    }
  }
  EXPECT_NEAR(at_5s, 0.75, 0.02);  // sigma halved over the 3 s window
  EXPECT_NEAR(m.current().td_variance_reduction, 0.0, 1e-9);  // converged: nothing more learned
}

TEST(IdentifiabilityMonitor, SegmentsFollowTheMotionWithinAWindow) {
  IdentifiabilityOptions o;
  IdentifiabilityMonitor m(o, kNoiseDensity, kAccelNoiseDensity);
  // 8 s at rest, then 8 s of general rotation, then 8 s at a constant rate.
  std::vector<MotionSample> s = Stream([](double) { return Eigen::Vector3d::Zero(); }, 0, 8, 21);
  const std::vector<MotionSample> moving = Stream(General, 8, 16, 22);
  const std::vector<MotionSample> constant =
      Stream([](double) { return Eigen::Vector3d(0.4, 0.2, -0.1); }, 16, 24, 23);
  s.insert(s.end(), moving.begin(), moving.end());
  s.insert(s.end(), constant.begin(), constant.end());
  int k = 0;
  for (const MotionSample& g : s) {
    m.AddImu(g.t_ns, g.w_rad_s, g.f_mps2);
    if (++k % 10 == 0) m.Update();  // 20 Hz, as the frames
  }
  const std::vector<IdentifiabilitySegment>& seg = m.segments();
  ASSERT_GE(seg.size(), 3u);
  EXPECT_EQ(seg.front().status, Identifiability::kDegenerate);
  EXPECT_EQ(seg.back().status, Identifiability::kDegenerate);
  EXPECT_NE(seg.back().reason.find("constant"), std::string::npos) << seg.back().reason;
  // The first verdict needs min_window_s of data; the change to identifiable comes within a
  // window of the motion's start, the change back within a window of its end.
  EXPECT_NEAR(NsToSeconds(seg.front().start_t_ns), o.min_window_s, 0.1);
  int64_t first_ident = -1, last_ident_end = -1;
  for (const IdentifiabilitySegment& g : seg) {
    if (g.status != Identifiability::kIdentifiable) continue;
    if (first_ident < 0) first_ident = g.start_t_ns;
    last_ident_end = g.end_t_ns;
  }
  ASSERT_GE(first_ident, 0);
  EXPECT_GT(NsToSeconds(first_ident), 8.0);
  EXPECT_LT(NsToSeconds(first_ident), 8.0 + o.window_s);
  EXPECT_GT(NsToSeconds(last_ident_end), 16.0);
  EXPECT_LT(NsToSeconds(last_ident_end), 16.0 + o.window_s);
}

// Each degenerate case spliced between general motion (0-8 s general, 8-16 s the case,
// 16-24 s general), judged at 20 Hz: flagged within a window of its start, and no flag in the
// general motion once the window holds none of the case. Prints the table of
// docs/RESULTS.md ("Identifiability monitor").
TEST(IdentifiabilityMonitor, DegenerateSegmentsAreFlaggedWithinAWindow) {
  struct Case {
    const char* name;
    std::function<Eigen::Vector3d(double)> w, f;
    Identifiability expected;
  };
  const auto rest_f = [](double) { return Eigen::Vector3d(0, 0, 9.81); };
  const auto general_f = [](double t) {
    return Eigen::Vector3d(3.0 * std::sin(3.0 * t), 2.0 * std::cos(2.3 * t), 9.81);
  };
  const Eigen::Vector3d k2(0, 0, 2.0), k0(0.6, 0, 0.3);
  const std::vector<Case> cases = {
      {"no rotation", [](double) { return Eigen::Vector3d::Zero(); }, rest_f,
       Identifiability::kDegenerate},
      {"constant rotational velocity", [](double) { return Eigen::Vector3d(0.5, -0.3, 0.2); },
       rest_f, Identifiability::kDegenerate},
      {"coning (eq. 55)", [&](double t) { return so3::Exp(k2 * t) * k0; }, rest_f,
       Identifiability::kDegenerate},
      {"pure translation, constant acceleration", [](double) { return Eigen::Vector3d::Zero(); },
       [](double) { return Eigen::Vector3d(1.0, 0.5, 9.81); }, Identifiability::kDegenerate},
      {"rotation about one axis", [](double t) { return Eigen::Vector3d(0.8 * std::sin(2.0 * t), 0, 0); },
       rest_f, Identifiability::kWeak},
  };
  const IdentifiabilityOptions o;
  std::printf("%-42s %12s %14s %16s\n", "case (8-16 s)", "flagged [s]", "delay [s]",
              "false alarms [s]");
  uint64_t seed = 40;
  for (const Case& c : cases) {
    std::vector<MotionSample> s = Stream(General, 0, 8, seed++, general_f);
    const std::vector<MotionSample> mid = Stream(c.w, 8, 16, seed++, c.f);
    const std::vector<MotionSample> end = Stream(General, 16, 24, seed++, general_f);
    s.insert(s.end(), mid.begin(), mid.end());
    s.insert(s.end(), end.begin(), end.end());
    IdentifiabilityMonitor m(o, kNoiseDensity, kAccelNoiseDensity);
    double first_flag = -1, false_alarm_s = 0, last_t = -1;
    bool expected_seen = false;
    int k = 0;
    for (const MotionSample& g : s) {
      m.AddImu(g.t_ns, g.w_rad_s, g.f_mps2);
      if (++k % 10 != 0 || !m.Update()) continue;
      const double t = NsToSeconds(g.t_ns);
      const bool flagged = m.current().status != Identifiability::kIdentifiable;
      if (t > 8.0 && t < 16.0) {
        if (flagged && first_flag < 0) first_flag = t;
        expected_seen |= m.current().status == c.expected;
      }
      const bool general_only = (t > o.window_s && t < 8.0) || t > 16.0 + o.window_s;
      if (general_only && flagged && last_t >= 0) false_alarm_s += t - last_t;
      last_t = t;
    }
    std::printf("%-42s %12s %14.2f %16.2f\n", c.name, first_flag >= 0 ? "yes" : "no",
                first_flag - 8.0, false_alarm_s);
    ASSERT_GE(first_flag, 0.0) << c.name;
    EXPECT_LT(first_flag - 8.0, o.window_s) << c.name;
    EXPECT_TRUE(expected_seen) << c.name;
    EXPECT_EQ(false_alarm_s, 0.0) << c.name;
  }
}

}  // namespace
}  // namespace tdvio
