// MSCKF benchmarks (Li & Mourikis 2014 sec. 5.2; docs/math/msckf.md) on a deterministic
// scene (seed 7): an 11-clone window (20 Hz frames, td 10 ms) on a smooth sim::Trajectory
// (~1 m/s forward, gentle sway and attitude oscillation), 100 landmarks 4-12 m ahead, each
// seen in all 11 clones with 1 px Gaussian pixel noise. Estimates equal the truth.
//
// - BM_MsckfUpdate_11clones_100features: one MsckfUpdater::Update over the 100 tracks
//   (triangulate, linearise, null-space project, gate, stack, QR-compress, EkfUpdate).
//   The State is not copyable, so each iteration REBUILDS it from the scene (same values and
//   covariance every time) inside PauseTiming()/ResumeTiming(); only Update is timed.
// - BM_MsckfLinearizeTrack: MsckfUpdater::Linearize of one 11-observation track
//   (triangulation + Jacobians) followed by NullspaceProjectInPlace (22 -> 19 rows).
// - BM_AugmentAndMarginalize: StateHelper::AugmentClone then Marginalize of the oldest clone,
//   in steady state at 11 clones (state dim 88 -> 94 -> 88); no pausing.
//
// Prints only Google Benchmark output.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <exception>
#include <memory>
#include <random>
#include <vector>

#include "tdvio/core/time.h"
#include "camera/camera_model.h"
#include "math/so3.h"
#include "sim/sim_config.h"
#include "sim/trajectory.h"
#include "state/state.h"
#include "state/state_helper.h"
#include "update/msckf_updater.h"
#include "update/nullspace.h"
#include "window_scene.h"

namespace {

using namespace tdvio;

constexpr int kClones = 11;
constexpr int kFeatures = 100;
using bench::MakeScene;
using bench::MakeState;
using bench::Scene;
using bench::kFramePeriodNs;

void BM_MsckfUpdate_11clones_100features(benchmark::State& bs) {
  const Scene scene = MakeScene(kClones, kFeatures);
  MsckfUpdater updater(MsckfOptions(), sim::CameraSimConfig::EurocIntrinsics());
  MsckfUpdateResult last;
  for (auto _ : bs) {
    bs.PauseTiming();
    std::unique_ptr<State> st = MakeState(scene);  // fresh state each iteration (untimed)
    bs.ResumeTiming();
    try {
      last = updater.Update(st.get(), scene.tracks);
    } catch (const std::exception& e) {
      bs.SkipWithError(e.what());
      break;
    }
    benchmark::DoNotOptimize(st->covariance().data());
  }
  bs.counters["tracks_used"] = static_cast<double>(last.counts.tracks_used);
  bs.counters["rows_projected"] = static_cast<double>(last.counts.rows_before_compression);
  bs.counters["rows_compressed"] = static_cast<double>(last.rows);
}
BENCHMARK(BM_MsckfUpdate_11clones_100features)->Unit(benchmark::kMicrosecond);

void BM_MsckfLinearizeTrack(benchmark::State& bs) {
  const Scene scene = MakeScene(kClones, kFeatures);
  const std::unique_ptr<State> st = MakeState(scene);
  const MsckfUpdater updater(MsckfOptions(), sim::CameraSimConfig::EurocIntrinsics());
  const MsckfTrack& track = scene.tracks.front();
  MsckfFeatureSystem sys;
  if (updater.Linearize(*st, track, &sys) != MsckfTrackStatus::kUsed) {
    bs.SkipWithError("track 0 does not linearise");
    return;
  }
  for (auto _ : bs) {
    updater.Linearize(*st, track, &sys);
    NullspaceProjectInPlace(&sys.H_f, &sys.H_x, &sys.r);
    benchmark::DoNotOptimize(sys.r.data());
    benchmark::DoNotOptimize(sys.H_x.data());
  }
  bs.counters["rows"] = static_cast<double>(sys.r.size());
  bs.counters["cols"] = static_cast<double>(sys.H_x.cols());
}
BENCHMARK(BM_MsckfLinearizeTrack)->Unit(benchmark::kMicrosecond);

void BM_AugmentAndMarginalize(benchmark::State& bs) {
  const Scene scene = MakeScene(kClones, kFeatures);
  const std::unique_ptr<State> st = MakeState(scene);
  const Eigen::Vector3d w_I = scene.poses.back().w_I;
  int64_t key = scene.keys.back();
  for (auto _ : bs) {
    key += kFramePeriodNs;
    StateHelper::AugmentClone(st.get(), key, w_I);
    StateHelper::Marginalize(st.get(), st->clones().begin()->second.get());
    benchmark::DoNotOptimize(st->covariance().data());
  }
  bs.counters["clones"] = static_cast<double>(st->clones().size());
  bs.counters["dim"] = static_cast<double>(st->dim());
}
BENCHMARK(BM_AugmentAndMarginalize)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
