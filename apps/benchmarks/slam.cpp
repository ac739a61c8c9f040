// EKF-SLAM benchmarks (Li & Mourikis 2014 sec. 5.1; docs/math/slam.md): the per-frame update
// cost of the SLAM + MSCKF hybrid with 50 SLAM landmarks in the state and 100 MSCKF tracks,
// beside the MSCKF-only update of the same 100 tracks, on the deterministic window scene
// (window_scene.h, seed 7): 15 clones (the default window) at 20 Hz, 150 points 4-12 m ahead
// seen in every clone with 1 px noise.
//
// - BM_HybridUpdate_50landmarks_100tracks: with 50 landmarks initialised (untimed) from the
//   first 50 tracks, one frame's updates: SlamUpdater::Update with the 50 landmarks'
//   observations in the newest frame (linearise with the OC constraint, gate, one EkfUpdate
//   over the 15 + 6 + 1 + 150 + 90-dim state), then MsckfUpdater::Update with the other 100
//   tracks (the plain, non-iterated update the hybrid does in steady state).
// - BM_MsckfOnlyUpdate_100tracks: the same MsckfUpdater::Update without landmarks (state
//   dim 112): the MSCKF mode's cost on the same tracks.
// - BM_HybridFrame_50landmarks_100tracks / BM_MsckfOnlyFrame_100tracks: a steady-state frame
//   instead: 100 tracks live over the 15-clone window end at a rate of 100 / 15 per frame, so
//   a frame's MSCKF update has 7 full-window tracks (with, in the hybrid, the 50 landmarks'
//   observations before it).
// - BM_LandmarkInitialize_10tracks: the delayed initialisation of 10 landmarks (QR split,
//   augmentation, the null-space rows' update) with 40 landmarks in the state.
// The State is not copyable: each iteration rebuilds it (PauseTiming); only the updates are
// timed. Prints only Google Benchmark output.
#include <benchmark/benchmark.h>

#include <exception>
#include <memory>
#include <vector>

#include "sim/sim_config.h"
#include "state/state.h"
#include "update/msckf_updater.h"
#include "update/slam_updater.h"
#include "window_scene.h"

namespace {

using namespace tdvio;

constexpr int kClones = 15;
constexpr int kLandmarks = 50;
constexpr int kTracks = 100;

MsckfOptions Options() {
  MsckfOptions o;
  o.jacobians = MsckfJacobians::kOc;
  return o;
}

// The scene's state with the first n_landmarks tracks initialised as landmarks.
std::unique_ptr<State> StateWithLandmarks(const bench::Scene& scene, const SlamUpdater& slam,
                                          int n_landmarks) {
  std::unique_ptr<State> st = bench::MakeState(scene);
  const std::vector<MsckfTrack> first(scene.tracks.begin(), scene.tracks.begin() + n_landmarks);
  slam.Initialize(st.get(), first, nullptr);
  return st;
}

// The newest frame's observations of the landmarks (the last observation of their tracks).
std::vector<SlamObservation> NewestObservations(const bench::Scene& scene, int n) {
  std::vector<SlamObservation> obs;
  for (int i = 0; i < n; ++i) {
    obs.push_back({scene.tracks[i].feature_id, scene.tracks[i].observations.back().uv_px});
  }
  return obs;
}

// Times body(state) on a fresh state from make() per iteration (the rebuild untimed).
template <class Make, class Body>
void TimedOnFreshState(benchmark::State& bs, const Make& make, const Body& body) {
  for (auto _ : bs) {
    bs.PauseTiming();
    std::unique_ptr<State> st = make();
    bs.ResumeTiming();
    try {
      body(st.get());
    } catch (const std::exception& e) {
      bs.SkipWithError(e.what());
      break;
    }
    benchmark::DoNotOptimize(st->covariance().data());
  }
}

void BM_HybridUpdate_50landmarks_100tracks(benchmark::State& bs) {
  const bench::Scene scene = bench::MakeScene(kClones, kLandmarks + kTracks);
  const SlamUpdater slam(Options(), sim::CameraSimConfig::EurocIntrinsics());
  MsckfUpdater msckf(Options(), sim::CameraSimConfig::EurocIntrinsics());
  const std::vector<SlamObservation> obs = NewestObservations(scene, kLandmarks);
  const std::vector<MsckfTrack> tracks(scene.tracks.begin() + kLandmarks, scene.tracks.end());
  const Eigen::Vector3d w_I = scene.poses.back().w_I;
  SlamUpdateResult s;
  MsckfUpdateResult m;
  int dim = 0, landmarks = 0;
  TimedOnFreshState(
      bs,
      [&] {
        std::unique_ptr<State> st = StateWithLandmarks(scene, slam, kLandmarks);
        dim = st->dim();
        landmarks = static_cast<int>(st->landmarks().size());
        return st;
      },
      [&](State* st) {
        s = slam.Update(st, obs, w_I);
        m = msckf.Update(st, tracks);
      });
  bs.counters["landmarks"] = landmarks;
  bs.counters["dim"] = dim;
  bs.counters["slam_used"] = static_cast<double>(s.observations.used);
  bs.counters["tracks_used"] = static_cast<double>(m.counts.tracks_used);
}
BENCHMARK(BM_HybridUpdate_50landmarks_100tracks)->Unit(benchmark::kMicrosecond);

void BM_MsckfOnlyUpdate_100tracks(benchmark::State& bs) {
  const bench::Scene scene = bench::MakeScene(kClones, kLandmarks + kTracks);
  MsckfUpdater msckf(Options(), sim::CameraSimConfig::EurocIntrinsics());
  const std::vector<MsckfTrack> tracks(scene.tracks.begin() + kLandmarks, scene.tracks.end());
  MsckfUpdateResult m;
  int dim = 0;
  TimedOnFreshState(
      bs,
      [&] {
        std::unique_ptr<State> st = bench::MakeState(scene);
        dim = st->dim();
        return st;
      },
      [&](State* st) { m = msckf.Update(st, tracks); });
  bs.counters["dim"] = dim;
  bs.counters["tracks_used"] = static_cast<double>(m.counts.tracks_used);
}
BENCHMARK(BM_MsckfOnlyUpdate_100tracks)->Unit(benchmark::kMicrosecond);

constexpr int kEndedPerFrame = 7;  // 100 live tracks / 15 frames

void BM_HybridFrame_50landmarks_100tracks(benchmark::State& bs) {
  const bench::Scene scene = bench::MakeScene(kClones, kLandmarks + kTracks);
  const SlamUpdater slam(Options(), sim::CameraSimConfig::EurocIntrinsics());
  MsckfUpdater msckf(Options(), sim::CameraSimConfig::EurocIntrinsics());
  const std::vector<SlamObservation> obs = NewestObservations(scene, kLandmarks);
  const std::vector<MsckfTrack> ended(scene.tracks.begin() + kLandmarks,
                                      scene.tracks.begin() + kLandmarks + kEndedPerFrame);
  const Eigen::Vector3d w_I = scene.poses.back().w_I;
  TimedOnFreshState(
      bs, [&] { return StateWithLandmarks(scene, slam, kLandmarks); },
      [&](State* st) {
        slam.Update(st, obs, w_I);
        msckf.Update(st, ended);
      });
}
BENCHMARK(BM_HybridFrame_50landmarks_100tracks)->Unit(benchmark::kMicrosecond);

void BM_MsckfOnlyFrame_100tracks(benchmark::State& bs) {
  const bench::Scene scene = bench::MakeScene(kClones, kLandmarks + kTracks);
  MsckfUpdater msckf(Options(), sim::CameraSimConfig::EurocIntrinsics());
  const std::vector<MsckfTrack> ended(scene.tracks.begin() + kLandmarks,
                                      scene.tracks.begin() + kLandmarks + kEndedPerFrame);
  TimedOnFreshState(
      bs, [&] { return bench::MakeState(scene); },
      [&](State* st) { msckf.Update(st, ended); });
}
BENCHMARK(BM_MsckfOnlyFrame_100tracks)->Unit(benchmark::kMicrosecond);

void BM_LandmarkInitialize_10tracks(benchmark::State& bs) {
  const bench::Scene scene = bench::MakeScene(kClones, 50);
  const SlamUpdater slam(Options(), sim::CameraSimConfig::EurocIntrinsics());
  const std::vector<MsckfTrack> last10(scene.tracks.begin() + 40, scene.tracks.end());
  int initialised = 0;
  TimedOnFreshState(
      bs, [&] { return StateWithLandmarks(scene, slam, 40); },
      [&](State* st) {
        MsckfCounters c;
        slam.Initialize(st, last10, &c);
        initialised = static_cast<int>(c.tracks_used);
      });
  bs.counters["initialised"] = initialised;
}
BENCHMARK(BM_LandmarkInitialize_10tracks)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
