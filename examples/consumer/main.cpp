// How a program of your own uses tdvio: read an EuRoC-layout dataset, configure the
// estimator, feed it IMU samples and camera frames in stamp order, read td and the
// extrinsics with their sigmas. Only the installed public headers (include/tdvio/) are used.
// --streaming feeds the thread-safe StreamingEstimator instead, from two producer threads
// (one per sensor, as live drivers would), and reads its latest output (docs/API.md).
//
//   consumer --dataset DIR [--camchain FILE] [--imu FILE] [--config FILE] [--streaming]
//
// Defaults: DIR/initial-camchain-imucam.yaml and DIR/imu.yaml (the layout of
// data/euroc_imu_april); map mode on the board of DIR/landmarks.csv when there is one.
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <tdvio/core/constants.h>
#include <tdvio/core/error.h>
#include <tdvio/filter/estimator.h>
#include <tdvio/filter/estimator_options.h>
#include <tdvio/io/dataset.h>
#include <tdvio/io/kalibr.h>
#include <tdvio/pipeline/streaming_estimator.h>

namespace {

struct Args {
  std::string dataset, camchain, imu, config;
  bool streaming = false;
};

bool ParseArgs(int argc, char** argv, Args* a) {
  std::map<std::string, std::string*> flags = {{"--dataset", &a->dataset},
                                               {"--camchain", &a->camchain},
                                               {"--imu", &a->imu},
                                               {"--config", &a->config}};
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--streaming") {
      a->streaming = true;
      continue;
    }
    const auto it = flags.find(argv[i]);
    if (it == flags.end() || i + 1 >= argc) return false;
    *it->second = argv[++i];
  }
  if (a->dataset.empty()) return false;
  if (a->camchain.empty()) a->camchain = a->dataset + "/initial-camchain-imucam.yaml";
  if (a->imu.empty()) a->imu = a->dataset + "/imu.yaml";
  return true;
}

void PrintCalibration(const tdvio::EstimateSnapshot& e) {
  std::printf("td = %.4f +- %.4f ms (t_imu = t_cam + td)\n", 1e3 * e.td_s, 1e3 * e.sigma_td_s());
  std::printf("p_C_I = [%.4f %.4f %.4f] m +- [%.2f %.2f %.2f] mm\n", e.p_C_I.x(), e.p_C_I.y(),
              e.p_C_I.z(), 1e3 * e.sigma_p_C_I_m().x(), 1e3 * e.sigma_p_C_I_m().y(),
              1e3 * e.sigma_p_C_I_m().z());
  const Eigen::Vector3d sigma_rot_deg = tdvio::kRadToDeg * e.sigma_phi_C_rad();
  std::printf("rotation sigma [deg]: %.3f %.3f %.3f\n", sigma_rot_deg.x(), sigma_rot_deg.y(),
              sigma_rot_deg.z());
  // The whole covariance is there for fusion: e.g. the td-extrinsics correlation.
  const double rho = e.P(tdvio::EstimateSnapshot::kTd, tdvio::EstimateSnapshot::kPCI) /
                     std::sqrt(e.P(tdvio::EstimateSnapshot::kTd, tdvio::EstimateSnapshot::kTd) *
                               e.P(tdvio::EstimateSnapshot::kPCI, tdvio::EstimateSnapshot::kPCI));
  std::printf("correlation of td and p_C_I.x: %.3f\n", rho);
}

// The streaming form: each sensor's driver calls Add* from its own thread; the library's
// filter thread does the rest. Here two threads play the drivers, as fast as they can, so
// one may run ahead of the other by the whole recording: frame_policy block (no frame is
// dropped), no IMU lead and an IMU queue that holds the whole input, so that the filter
// sees the two streams in stamp order whatever the threads' timing (live drivers keep the
// defaults: drop_oldest, a 2 s lead, a bounded queue; tdvio/pipeline/streaming_estimator.h).
int RunStreaming(const tdvio::Dataset& data, const tdvio::EstimatorOptions& options,
                 const tdvio::CameraImuCalibration& guess, const tdvio::ImuNoise& noise) {
  tdvio::StreamingOptions so;
  so.frame_policy = tdvio::FramePolicy::kBlock;
  so.max_imu_lead_s = 0.0;
  so.imu_queue_capacity = static_cast<int>(data.imu.size()) + 1;
  tdvio::StreamingEstimator streamer(so, options, guess, noise);
  if (options.mode == tdvio::FilterMode::kMap) {
    streamer.SetMapLandmarks(data.landmarks, tdvio::LandmarkFrame::kBoard);
  }
  int updated = 0;  // written by the callback, on the filter thread only
  streamer.SetOutputCallback([&updated](const tdvio::StreamOutput& o) {
    updated += o.frame.status == tdvio::FrameStatus::kUpdated ? 1 : 0;
  });
  streamer.Start();
  std::thread imu([&] {
    for (const tdvio::ImuSample& s : data.imu) streamer.AddImu(s);
  });
  std::thread camera([&] {
    for (const tdvio::CameraFrame& f : data.frames) streamer.AddFeatures(f.t_ns, f.features);
  });
  imu.join();
  camera.join();
  streamer.Stop(tdvio::StreamingEstimator::StopMode::kDrain);  // joins the filter thread

  const tdvio::StreamingStatus st = streamer.Status();
  const std::optional<tdvio::StreamOutput> last = streamer.Latest();
  if (!last) {
    std::fprintf(stderr, "consumer: no estimate from the streaming estimator %s\n",
                 st.error.c_str());
    return 3;
  }
  std::printf("streaming: %lld IMU samples, %lld frames fed; %lld frames dropped\n",
              static_cast<long long>(st.imu_fed), static_cast<long long>(st.frames_fed),
              static_cast<long long>(st.frames_dropped_queue_full));
  std::printf("frames updated: %d of %zu\n", updated, data.frames.size());
  PrintCalibration(last->estimate);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!ParseArgs(argc, argv, &args)) {
    std::fprintf(stderr,
                 "usage: consumer --dataset DIR [--camchain FILE] [--imu FILE] [--config FILE] "
                 "[--streaming]\n");
    return 2;
  }
  try {
    const tdvio::Dataset data = tdvio::ReadDataset(args.dataset);
    const tdvio::CameraImuCalibration guess = tdvio::LoadKalibrCamchain(args.camchain);
    const tdvio::ImuNoise noise = tdvio::LoadKalibrImu(args.imu);
    tdvio::EstimatorOptions options;
    options.mode = data.landmarks.empty() ? tdvio::FilterMode::kMsckf : tdvio::FilterMode::kMap;
    if (!args.config.empty()) options = tdvio::LoadEstimatorOptions(args.config, options);

    if (args.streaming) return RunStreaming(data, options, guess, noise);

    tdvio::Estimator estimator(options, guess, noise);
    if (options.mode == tdvio::FilterMode::kMap) {
      estimator.SetMapLandmarks(data.landmarks, tdvio::LandmarkFrame::kBoard);
    }
    // Feed in stamp order. A frame is processed once the IMU covers its IMU time
    // t_cam + td; until then AddFrame returns kDeferred and the result comes later.
    size_t i = 0, f = 0;
    int updated = 0;
    auto count = [&updated](const tdvio::FrameResult& r) {
      updated += r.status == tdvio::FrameStatus::kUpdated ? 1 : 0;
    };
    while (i < data.imu.size() || f < data.frames.size()) {
      const bool imu_next = f == data.frames.size() ||
                            (i < data.imu.size() && data.imu[i].t_ns <= data.frames[f].t_ns);
      if (imu_next) {
        estimator.AddImu(data.imu[i++]);
      } else {
        count(estimator.AddFrame(data.frames[f++]));
      }
      for (const tdvio::FrameResult& r : estimator.TakeDeferredResults()) count(r);
    }
    if (!estimator.initialized() || estimator.stopped()) {
      std::fprintf(stderr, "consumer: no estimate (%s)\n",
                   estimator.stopped() ? estimator.stop_reason().c_str() : "never initialised");
      return 3;
    }
    std::printf("frames updated: %d of %zu\n", updated, data.frames.size());
    PrintCalibration(estimator.estimate());
    return 0;
  } catch (const tdvio::InputError& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
