// Front-end benchmarks on real data: KLT tracking over the 95 EuRoC V1_01 micro frames
// (frames/s = items_per_second), AprilGrid detection per EuRoC board photo and per rendered
// ks-board3 frame (single images, and in order through AprilGridDetector::Track), PNG decode of the
// rendered frames. Images are loaded / rendered before timing. Data: ../shared/data (skipped with a message when absent).
#include <algorithm>
#include <filesystem>
#include <iterator>
#include <map>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "frontend/aprilgrid_detector.h"
#include "frontend/klt_tracker.h"
#include "sim/landmark_layout.h"
#include "sim/render_scene.h"
#include "sim/scenarios.h"
#include "sim/sim_config.h"
#include "sim/simulator.h"
#include "instruction_count.h"

namespace {

namespace fs = std::filesystem;

fs::path DataDir() {
  // The shared data sits next to the source tree (TDVIO_SHARED_DATA_DIR, set by CMake).
  return fs::path(TDVIO_SHARED_DATA_DIR);
}

std::vector<cv::Mat> LoadMicroFrames() {
  std::vector<cv::Mat> frames;
  const fs::path dir = DataDir() / "euroc_v1_01_micro" / "mav0" / "cam0";
  std::ifstream in(dir / "data.csv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::string name = line.substr(line.find(',') + 1);
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
    frames.push_back(cv::imread((dir / "data" / name).string(), cv::IMREAD_GRAYSCALE));
  }
  return frames;
}

void BM_KltTrackEurocMicro(benchmark::State& state) {
  const std::vector<cv::Mat> frames = LoadMicroFrames();
  if (frames.empty()) {
    state.SkipWithError("euroc_v1_01_micro absent");
    return;
  }
  int64_t n = 0;
  for (auto _ : state) {
    tdvio::KltTracker tracker(tdvio::sim::CameraSimConfig::EurocIntrinsics());
    int64_t t_ns = 0;
    for (const cv::Mat& f : frames) {
      auto obs = tracker.Track(f, t_ns += 50000000);
      benchmark::DoNotOptimize(obs);
      ++n;
    }
  }
  state.SetItemsProcessed(n);  // frames
}
BENCHMARK(BM_KltTrackEurocMicro)->Unit(benchmark::kMillisecond);

void BM_AprilGridDetectEuroc(benchmark::State& state) {
  const fs::path dir = DataDir() / "apriltag_images" / "euroc_aprilgrid";
  std::vector<cv::Mat> imgs;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".png")
        imgs.push_back(cv::imread(e.path().string(), cv::IMREAD_GRAYSCALE));
  if (imgs.empty()) {
    state.SkipWithError("apriltag_images/euroc_aprilgrid absent");
    return;
  }
  tdvio::AprilGridTarget grid;
  grid.tag_rows = grid.tag_cols = 6;
  grid.tag_size_m = 0.088;
  grid.tag_spacing_ratio = 0.3;
  tdvio::AprilGridDetector det(grid);
  int64_t n = 0, tags = 0;
  const tdvio_bench::InstructionSection instructions("AprilGridDetectEuroc");
  for (auto _ : state) {
    for (const cv::Mat& im : imgs) {
      const auto out = det.Detect(im);
      tags += static_cast<int64_t>(out.tags.size());
      ++n;
    }
  }
  state.SetItemsProcessed(n);  // images
  state.counters["tags_per_image"] = static_cast<double>(tags) / static_cast<double>(n);
}
BENCHMARK(BM_AprilGridDetectEuroc)->Unit(benchmark::kMillisecond);

// Every `step`-th frame of ks-board3 (seed 3), rendered before timing, and its board.
struct RenderedBoard {
  tdvio::AprilGridTarget grid;
  std::vector<cv::Mat> images;
  /// Per image: the true projections of the visible corners (id = 4 * tag + k), when known.
  std::vector<std::map<int64_t, Eigen::Vector2d>> truth;
};
RenderedBoard RenderKsBoard3(size_t step) {
  const tdvio::sim::SimulationConfig config = tdvio::sim::ScenarioConfig("ks-board3");
  constexpr uint64_t kSeed = 3;
  const tdvio::sim::SimulatedRun run = tdvio::sim::Simulate(config, kSeed);
  const tdvio::sim::ImageRenderer renderer = tdvio::sim::MakeScenarioRenderer(config, kSeed);
  const tdvio::sim::Trajectory trajectory(config.trajectory);
  RenderedBoard out;
  out.grid = tdvio::sim::BoardTarget(config.landmarks);
  for (size_t k = 0; k < run.dataset.frames.size(); k += step)
    out.images.push_back(tdvio::sim::RenderFrame(renderer, trajectory, config, kSeed, k));
  return out;
}

// AprilGrid detection on rendered ks-board3 frames (seed 3; every 2nd of the 118 frames,
// rendered before timing): the board seen from many angles, partly outside the image.
void BM_AprilGridDetectRenderedBoard(benchmark::State& state) {
  const RenderedBoard board = RenderKsBoard3(2);
  const std::vector<cv::Mat>& imgs = board.images;
  const tdvio::AprilGridDetector det(board.grid);
  int64_t n = 0, corners = 0, passes = 0;
  for (auto _ : state) {
    for (const cv::Mat& im : imgs) {
      const auto out = det.Detect(im);
      corners += static_cast<int64_t>(out.corners.size());
      passes += out.passes;
      ++n;
    }
  }
  state.SetItemsProcessed(n);  // images
  state.counters["corners_per_image"] = static_cast<double>(corners) / static_cast<double>(n);
  state.counters["passes_per_image"] = static_cast<double>(passes) / static_cast<double>(n);
}
BENCHMARK(BM_AprilGridDetectRenderedBoard)->Unit(benchmark::kMillisecond);

// The same board replayed in order (all 118 frames at 20 Hz) through the stateful path the
// replay takes (AprilGridDetector::Track on one AprilGridTrack, as ImageFrontend does): the
// first pass cropped to the region of interest predicted from the previous frames.
void BM_AprilGridTrackRenderedBoard(benchmark::State& state) {
  const RenderedBoard board = RenderKsBoard3(1);
  const std::vector<cv::Mat>& imgs = board.images;
  const tdvio::AprilGridDetector det(board.grid);
  int64_t n = 0, corners = 0, passes = 0, fell_back = 0;
  const tdvio_bench::InstructionSection instructions("AprilGridTrackRenderedBoard");
  for (auto _ : state) {
    tdvio::AprilGridTrack track;
    for (const cv::Mat& im : imgs) {
      const tdvio::AprilGridDetection out = det.Track(im, &track);
      corners += static_cast<int64_t>(out.corners.size());
      passes += out.passes;
      fell_back += out.hint_fell_back;
      ++n;
    }
  }
  state.SetItemsProcessed(n);  // images
  state.counters["corners_per_image"] = static_cast<double>(corners) / static_cast<double>(n);
  state.counters["passes_per_image"] = static_cast<double>(passes) / static_cast<double>(n);
  state.counters["fell_back_per_image"] =
      static_cast<double>(fell_back) / static_cast<double>(n);
}
BENCHMARK(BM_AprilGridTrackRenderedBoard)->Unit(benchmark::kMillisecond);

// The same detection in order (Track, as the replay) on boards rendered unlike the
// project's defaults (issue #15: an independent renderer's boards took 20-22 ms per frame):
// other noise, optical and motion blur, lighting (contrast, background) and board sizes.
// Arg: the variant's index in kBoardVariants. Every frame of ks-board3 (seed 3, 118 frames).
struct BoardVariant {
  const char* name;
  double noise_sigma_gray, blur_sigma_px, exposure_s;
  double black_gray, white_gray, background_gray;
  int tag_rows, tag_cols;
  double tag_size_m;
  double backdrop_m;  ///< textured wall this far behind the board (0: uniform background)
};
constexpr BoardVariant kBoardVariants[] = {
    {"defaults", 2.0, 0.0, 0.0, 20, 235, 100, 6, 6, 0.088, 0},
    {"noise6", 6.0, 0.0, 0.0, 20, 235, 100, 6, 6, 0.088, 0},
    {"blur1.2", 2.0, 1.2, 0.0, 20, 235, 100, 6, 6, 0.088, 0},
    {"noise4_blur0.8", 4.0, 0.8, 0.0, 20, 235, 100, 6, 6, 0.088, 0},
    {"motion10ms", 2.0, 0.0, 0.010, 20, 235, 100, 6, 6, 0.088, 0},
    {"dim_low_contrast", 3.0, 0.5, 0.0, 60, 150, 70, 6, 6, 0.088, 0},
    {"bright_background", 3.0, 0.5, 0.0, 40, 250, 220, 6, 6, 0.088, 0},
    {"grid7x9_small_tags", 3.0, 0.5, 0.0, 20, 235, 100, 9, 7, 0.05, 0},
    {"grid4x5_big_tags", 3.0, 0.5, 0.0, 20, 235, 100, 4, 5, 0.12, 0},
    {"cluttered_backdrop", 3.0, 0.5, 0.0, 20, 235, 100, 6, 6, 0.088, 0.6},
    {"cluttered_noise6_blur1", 6.0, 1.0, 0.0, 20, 235, 100, 6, 6, 0.088, 0.6},
    {"cluttered_dim", 3.0, 0.5, 0.0, 60, 150, 70, 6, 6, 0.088, 0.6},
};

RenderedBoard RenderVariant(const BoardVariant& v) {
  tdvio::sim::SimulationConfig config = tdvio::sim::ScenarioConfig("ks-board3");
  config.landmarks.tag_rows = v.tag_rows;
  config.landmarks.tag_cols = v.tag_cols;
  config.landmarks.tag_size_m = v.tag_size_m;
  tdvio::sim::SceneRenderOptions ro;
  ro.image.noise_sigma_gray = v.noise_sigma_gray;
  ro.image.blur_sigma_px = v.blur_sigma_px;
  ro.image.background_gray = v.background_gray;
  ro.board_texture.black_gray = v.black_gray;
  ro.board_texture.white_gray = v.white_gray;
  ro.exposure_s = v.exposure_s;
  ro.board_backdrop_m = v.backdrop_m;
  constexpr uint64_t kSeed = 3;
  const tdvio::sim::SimulatedRun run = tdvio::sim::Simulate(config, kSeed);
  const tdvio::sim::ImageRenderer renderer = tdvio::sim::MakeScenarioRenderer(config, kSeed, ro);
  const tdvio::sim::Trajectory trajectory(config.trajectory);
  // The corners' true projections: the same run without pixel noise on the features.
  const tdvio::sim::SimulatedRun exact = tdvio::sim::Simulate(tdvio::sim::Noiseless(config), kSeed);
  RenderedBoard out;
  out.grid = tdvio::sim::BoardTarget(config.landmarks);
  for (size_t k = 0; k < run.dataset.frames.size(); ++k) {
    out.images.push_back(tdvio::sim::RenderFrame(renderer, trajectory, config, kSeed, k, ro));
    std::map<int64_t, Eigen::Vector2d> truth;
    for (const tdvio::FeatureObservation& f : exact.dataset.frames[k].features)
      truth[f.feature_id] = f.uv_px;
    out.truth.push_back(std::move(truth));
  }
  return out;
}

// Corner errors against the truth of a tracked pass over the board (untimed): median and
// 99th percentile [px] and the corners more than 1 px off.
void CornerErrorCounters(const tdvio::AprilGridDetector& det, const RenderedBoard& board,
                         benchmark::State& state) {
  std::vector<double> err;
  int64_t off = 0;
  tdvio::AprilGridTrack track;
  for (size_t k = 0; k < board.images.size(); ++k) {
    const tdvio::AprilGridDetection out = det.Track(board.images[k], &track);
    for (const tdvio::FeatureObservation& c : out.corners) {
      const auto it = board.truth[k].find(c.feature_id);
      const double e = it == board.truth[k].end() ? 1e9 : (c.uv_px - it->second).norm();
      off += e > 1.0;
      err.push_back(e);
    }
  }
  if (err.empty()) return;
  std::sort(err.begin(), err.end());
  state.counters["err_median_px"] = err[err.size() / 2];
  state.counters["err_p99_px"] = err[err.size() * 99 / 100];
  state.counters["corners_off_1px"] = static_cast<double>(off);
}

void BM_AprilGridTrackBoardVariants(benchmark::State& state) {
  const BoardVariant& v = kBoardVariants[state.range(0)];
  state.SetLabel(v.name);
  const RenderedBoard board = RenderVariant(v);
  const tdvio::AprilGridDetector det(board.grid);
  const int num_tags = board.grid.tag_rows * board.grid.tag_cols;
  int64_t n = 0, corners = 0, passes = 0, fell_back = 0, tags = 0, dropped = 0, cropped = 0;
  double crop_area = 0;
  {
    const tdvio_bench::InstructionSection instructions(
        std::string("AprilGridTrackBoardVariants/") + v.name);
    for (auto _ : state) {
      tdvio::AprilGridTrack track;
      for (const cv::Mat& im : board.images) {
        const tdvio::AprilGridDetection out = det.Track(im, &track);
        corners += static_cast<int64_t>(out.corners.size());
        tags += static_cast<int64_t>(out.tags.size());
        dropped += out.corners_dropped;
        passes += out.passes;
        fell_back += out.hint_fell_back;
        cropped += out.hint_used;
        crop_area += static_cast<double>(out.first_pass_roi.area()) /
                     static_cast<double>(im.total());
        ++n;
      }
    }
  }
  CornerErrorCounters(det, board, state);
  state.SetItemsProcessed(n);  // images
  const double per = 1.0 / static_cast<double>(n);
  state.counters["corners_per_image"] = static_cast<double>(corners) * per;
  state.counters["corner_fraction"] = static_cast<double>(corners) * per / (4.0 * num_tags);
  state.counters["tags_per_image"] = static_cast<double>(tags) * per;
  state.counters["dropped_per_image"] = static_cast<double>(dropped) * per;
  state.counters["passes_per_image"] = static_cast<double>(passes) * per;
  state.counters["fell_back_per_image"] = static_cast<double>(fell_back) * per;
  // Frames whose first pass was cropped, and the crop's mean area [of the image] on those.
  state.counters["cropped_per_image"] = static_cast<double>(cropped) * per;
  state.counters["crop_area_fraction"] =
      cropped > 0 ? crop_area / static_cast<double>(cropped) : 0.0;
}
BENCHMARK(BM_AprilGridTrackBoardVariants)
    ->DenseRange(0, static_cast<int>(std::size(kBoardVariants)) - 1)
    ->Unit(benchmark::kMillisecond);

// PNG decode of the rendered frames (cv::imread, IMREAD_GRAYSCALE as ImageFrontend does,
// and IMREAD_UNCHANGED for comparison), files written to a scratch directory first.
void BM_PngDecodeRenderedBoard(benchmark::State& state) {
  const RenderedBoard board = RenderKsBoard3(6);
  const fs::path dir = fs::temp_directory_path() / "tdvio_bench_png_decode";
  fs::create_directories(dir);
  std::vector<std::string> files;
  for (size_t i = 0; i < board.images.size(); ++i) {
    files.push_back((dir / (std::to_string(6 * i) + ".png")).string());
    cv::imwrite(files.back(), board.images[i]);
  }
  const int flags = state.range(0) == 0 ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED;
  int64_t n = 0;
  for (auto _ : state) {
    for (const std::string& f : files) {
      cv::Mat im = cv::imread(f, flags);
      benchmark::DoNotOptimize(im.data);
      ++n;
    }
  }
  state.SetItemsProcessed(n);  // images
  fs::remove_all(dir);
}
BENCHMARK(BM_PngDecodeRenderedBoard)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

// One core, as the target is stated per core.
int main(int argc, char** argv) {
  cv::setNumThreads(1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
