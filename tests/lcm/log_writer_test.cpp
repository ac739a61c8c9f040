// The dataset -> LCM log writer (src/lcm/log_writer.h): the log holds the dataset message for
// message in stamp order, read back through LCM's own log API; the damage options corrupt,
// burst and cut exactly what they say.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "tdvio/core/error.h"
#include "io/temp_dir.h"
#include "lcm/log_writer.h"
#include "lcm/messages.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

Dataset SimDataset() {
  sim::SimulationConfig cfg = sim::ScenarioConfig("lm-map");
  cfg.duration_s = 3.0;
  cfg.imu.rate_hz = 200.0;
  cfg.camera.rate_hz = 10.0;
  Dataset d = sim::Simulate(cfg, 3).dataset;
  d.has_features = true;
  return d;
}

struct Event {
  int64_t t_us;
  std::string channel;
  std::vector<uint8_t> data;
};

std::vector<Event> ReadLog(const std::string& path) {
  lcm::LogFile log(path, "r");
  EXPECT_TRUE(log.good());
  std::vector<Event> out;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    const uint8_t* p = static_cast<const uint8_t*>(ev->data);
    out.push_back({ev->timestamp, ev->channel, std::vector<uint8_t>(p, p + ev->datalen)});
  }
  return out;
}

TEST(LcmLogWriter, TheLogIsTheDatasetInStampOrder) {
  const Dataset d = SimDataset();
  testing::TempDir tmp;
  const LcmLogOptions o;
  const LcmLogStats s = WriteDatasetLcmLog(d, tmp.File("a.lcmlog"), o);
  EXPECT_EQ(s.imu_events, static_cast<int64_t>(d.imu.size()));
  EXPECT_EQ(s.frame_events, static_cast<int64_t>(d.frames.size()));
  EXPECT_EQ(s.events_read_back, s.imu_events + s.frame_events);
  const std::vector<Event> ev = ReadLog(tmp.File("a.lcmlog"));
  ASSERT_EQ(static_cast<int64_t>(ev.size()), s.events_read_back);
  size_t imu = 0, frames = 0;
  int64_t last_us = 0;
  for (const Event& e : ev) {
    EXPECT_GE(e.t_us, last_us);
    last_us = e.t_us;
    if (e.channel == o.channels.imu) {
      ImuSample x;
      ASSERT_EQ(DecodeImu(e.data.data(), static_cast<int>(e.data.size()), &x), DecodeError::kNone);
      EXPECT_EQ(x.t_ns, d.imu[imu].t_ns);
      EXPECT_EQ(x.a_I_mps2, d.imu[imu].a_I_mps2);
      EXPECT_EQ(e.t_us, x.t_ns / 1000);
      ++imu;
    } else {
      ASSERT_EQ(e.channel, o.channels.features);
      int64_t t = 0;
      std::vector<FeatureObservation> f;
      ASSERT_EQ(DecodeFeatures(e.data.data(), static_cast<int>(e.data.size()), &t, &f),
                DecodeError::kNone);
      EXPECT_EQ(t, d.frames[frames].t_ns);
      EXPECT_EQ(f.size(), d.frames[frames].features.size());
      ++frames;
    }
  }
  EXPECT_EQ(imu, d.imu.size());
  EXPECT_EQ(frames, d.frames.size());
}

TEST(LcmLogWriter, DamageIsWhatTheOptionsSay) {
  const Dataset d = SimDataset();
  testing::TempDir tmp;
  LcmLogOptions o;
  o.damage.corrupt_fraction = 0.05;
  o.damage.seed = 9;
  o.damage.burst_period_s = 1.0;
  o.damage.burst_samples = 10;
  o.damage.gap_period_s = 1.0;
  o.damage.gap_s = 0.1;
  const LcmLogStats s = WriteDatasetLcmLog(d, tmp.File("d.lcmlog"), o);
  EXPECT_GT(s.corrupted, 10);
  EXPECT_NEAR(s.imu_cut, 2 * 20, 2);  // 2 gaps of 0.1 s at 200 Hz in 3 s
  EXPECT_EQ(s.imu_events, static_cast<int64_t>(d.imu.size()) - s.imu_cut);
  DecodeCounters found;
  std::map<int64_t, int> imu_per_time;
  for (const Event& e : ReadLog(tmp.File("d.lcmlog"))) {
    DecodeError err;
    if (e.channel == o.channels.imu) {
      ImuSample x;
      err = DecodeImu(e.data.data(), static_cast<int>(e.data.size()), &x);
      ++imu_per_time[e.t_us];
    } else {
      int64_t t = 0;
      std::vector<FeatureObservation> f;
      err = DecodeFeatures(e.data.data(), static_cast<int>(e.data.size()), &t, &f);
    }
    found.Count(err);
  }
  // Every corrupted message fails to decode, each cause in turn.
  EXPECT_EQ(found.total(), s.corrupted);
  EXPECT_GT(found.truncated, 0);
  EXPECT_GT(found.wrong_type, 0);
  EXPECT_GT(found.wrong_size, 0);
  EXPECT_GT(found.non_finite, 0);
  // Bursts: 10 IMU samples delivered at one time, twice.
  int bursts = 0;
  for (const auto& kv : imu_per_time) bursts += kv.second == 10 ? 1 : 0;
  EXPECT_EQ(bursts, 2);
}

TEST(LcmLogWriter, BadOptionsAndMissingFramesAreErrors) {
  Dataset d = SimDataset();
  testing::TempDir tmp;
  LcmLogOptions o;
  o.damage.corrupt_fraction = 1.5;
  EXPECT_THROW(WriteDatasetLcmLog(d, tmp.File("x.lcmlog"), o), InputError);
  o.damage = LcmLogDamage();
  o.frames = LcmLogOptions::Frames::kImages;  // the simulation has no PNGs
  EXPECT_THROW(WriteDatasetLcmLog(d, tmp.File("x.lcmlog"), o), InputError);
  o.frames = LcmLogOptions::Frames::kFeatures;
  o.channels.image = o.channels.imu;
  EXPECT_THROW(WriteDatasetLcmLog(d, tmp.File("x.lcmlog"), o), InputError);
  EXPECT_THROW(WriteDatasetLcmLog(d, tmp.File("no/such/dir/x.lcmlog"), LcmLogOptions()), InputError);
}

}  // namespace
}  // namespace tdvio
