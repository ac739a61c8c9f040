// The streaming estimator (tdvio/pipeline/streaming_estimator.h): the control of the filter
// thread, its loop over the inbox, and the publication of the outputs. The queues and their
// checks are in stream_inbox.h, the front-end thread of AddImage in frontend_stage.h, the
// IMU-rate state in imu_rate_predictor.h, the latency percentiles in latency_stats.h.
#include "tdvio/pipeline/streaming_estimator.h"

#include <algorithm>
#include <atomic>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "pipeline/frontend_stage.h"
#include "pipeline/image_frontend.h"
#include "pipeline/imu_rate_predictor.h"
#include "pipeline/latency_stats.h"
#include "pipeline/stream_inbox.h"

namespace tdvio {

namespace {

StreamingOptions Checked(const StreamingOptions& o) {
  const std::string why = o.validate();
  if (!why.empty()) throw InputError("streaming options: " + why);
  return o;
}

int64_t NsBetween(StreamClock::time_point from, StreamClock::time_point to) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(to - from).count();
}

}  // namespace

struct StreamingEstimator::Impl {
  Impl(const StreamingOptions& o, const EstimatorOptions& eo, const CameraImuCalibration& c,
       const ImuNoise& n)
      : options(Checked(o)),
        estimator_options(eo),
        calib(c),
        noise(n),
        estimator(std::make_unique<Estimator>(eo, c, n)),
        inbox(static_cast<std::size_t>(o.imu_queue_capacity),
              static_cast<std::size_t>(o.frame_queue_capacity), o.frame_policy,
              SecondsToNs(eo.propagation.max_imu_gap_s), SecondsToNs(o.max_imu_lead_s)),
        predictor(eo.propagation, n, o.imu_rate_horizon_s),
        camera_latency(static_cast<std::size_t>(o.latency_window)),
        frame_age(static_cast<std::size_t>(o.latency_window)),
        imu_latency(static_cast<std::size_t>(o.latency_window)) {}

  // Construction arguments and configuration (kept for Reset()).
  const StreamingOptions options;
  const EstimatorOptions estimator_options;
  const CameraImuCalibration calib;
  const ImuNoise noise;
  bool has_landmarks = false;
  std::vector<Landmark> landmarks;
  LandmarkFrame landmark_frame = LandmarkFrame::kWorld;
  bool has_gt_init = false;
  GroundTruthSample gt_init;
  Eigen::Matrix3d gt_R_G_B = Eigen::Matrix3d::Identity();
  OutputCallback callback;
  ImuRateCallback imu_callback;
  bool has_frontend = false;
  ImageFrontendKind frontend_kind = ImageFrontendKind::kKlt;
  AprilGridTarget frontend_target;

  // Touched by the filter thread only while it runs, by the control calls otherwise.
  std::unique_ptr<Estimator> estimator;
  std::deque<std::pair<int64_t, StreamClock::time_point>> frame_arrivals;  // frames in the Estimator

  StreamInbox inbox;
  std::unique_ptr<FrontendStage> stage;  // with SetImageFrontend
  ImuRatePredictor predictor;
  LatencyStats camera_latency, frame_age, imu_latency;

  std::mutex control_mutex;  // Start, Stop, Reset
  std::atomic<bool> running{false};
  std::atomic<bool> drain_at_end{true};
  std::atomic<std::thread::id> filter_id{std::thread::id()};
  std::thread filter;

  // Outputs and the filter thread's counters.
  mutable std::mutex out_mutex;
  std::deque<StreamOutput> unread;
  std::optional<StreamOutput> latest;
  int64_t outputs = 0, outputs_overwritten = 0;
  std::atomic<int64_t> imu_fed{0}, frames_fed{0};  // written by the filter thread alone
  EstimatorCounters estimator_counters;
  std::vector<IdentifiabilitySegment> identifiability_segments;
  std::vector<LandmarkEstimate> slam_landmarks;  // Estimator::landmarks(), as of then
  int pending_frames = 0;
  std::string error;

  void ApplyConfiguration() {
    if (has_landmarks) estimator->SetMapLandmarks(landmarks, landmark_frame);
    if (has_gt_init) estimator->SetGroundTruthInit(gt_init, gt_R_G_B);
  }

  void RequireNotFilterThread(const char* call) const {
    if (std::this_thread::get_id() == filter_id.load()) {
      throw InputError(std::string("StreamingEstimator::") + call +
                       " called from the output callback (the filter thread)");
    }
  }
  void RequireStopped(const char* call) const {
    if (running.load()) {
      throw InputError(std::string("StreamingEstimator::") + call + ": only before Start()");
    }
  }

  std::unique_ptr<ImageFrontend> MakeFrontend() const {
    if (frontend_kind == ImageFrontendKind::kKlt) {
      return std::make_unique<ImageFrontend>(calib.intrinsics, KltTrackerOptions{});
    }
    return std::make_unique<ImageFrontend>(calib.intrinsics, frontend_target);
  }

  void StopLocked(StopMode mode) {
    if (!running.load()) return;
    drain_at_end = (mode == StopMode::kDrain);
    if (mode == StopMode::kDrain) {
      // The IMU has ended, so every frame is ready; the front end finishes its images into
      // the still open frame queue; then the end of the input.
      inbox.EndImu();
      if (stage) stage->Stop(/*discard=*/false);
      inbox.Close(/*discard=*/false);
    } else {
      inbox.Close(/*discard=*/true);  // first: a front end blocked on the frame queue returns
      if (stage) stage->Stop(/*discard=*/true);
    }
    filter.join();
    filter_id = std::thread::id();
    running = false;
  }

  void RecordError(const std::string& what) {
    std::lock_guard<std::mutex> lock(out_mutex);
    if (error.empty()) error = what;
  }

  // The filter thread.
  void Run() {
    filter_id = std::this_thread::get_id();
    try {
      for (;;) {
        StreamInbox::Batch b = inbox.Take();
        if (b.end) break;
        // The inbox hands the IMU samples stamped at or before the frame first.
        for (const TimedImu& s : b.imu) FeedImu(s);
        if (b.frame) FeedFrame(*b.frame);
        PublishCounters();
      }
      if (drain_at_end.load()) {
        estimator->Flush();
        PublishResults(estimator->TakeDeferredResults(), StreamClock::now());
        PublishCounters();
      }
    } catch (const std::exception& e) {
      RecordError(std::string("filter thread: ") + e.what());
      inbox.Close(/*discard=*/true);  // producers are not left waiting for room
      PublishCounters();
    }
  }

  void FeedImu(const TimedImu& s) {
    estimator->AddImu(s.sample);
    imu_fed.fetch_add(1, std::memory_order_relaxed);
    PublishResults(estimator->TakeDeferredResults(), s.arrival);
  }

  void FeedFrame(const TimedFrame& f) {
    frame_arrivals.emplace_back(f.frame.t_ns, f.arrival);
    const FrameResult mine = estimator->AddFrame(f.frame);
    frames_fed.fetch_add(1, std::memory_order_relaxed);
    // The earlier frames this call processed or dropped come before this frame's result.
    PublishResults(estimator->TakeDeferredResults(), f.arrival);
    if (mine.status != FrameStatus::kDeferred) PublishResults({mine}, f.arrival);
  }

  // The results one Estimator call produced (they share the estimate after it).
  void PublishResults(const std::vector<FrameResult>& results, StreamClock::time_point trigger) {
    for (const FrameResult& r : results) Publish(r, trigger);
  }

  StreamClock::time_point TakeArrival(int64_t t_cam_ns, StreamClock::time_point fallback) {
    while (!frame_arrivals.empty() && frame_arrivals.front().first < t_cam_ns) {
      frame_arrivals.pop_front();  // not expected: every frame fed gets one result
    }
    if (frame_arrivals.empty() || frame_arrivals.front().first != t_cam_ns) return fallback;
    const StreamClock::time_point a = frame_arrivals.front().second;
    frame_arrivals.pop_front();
    return a;
  }

  void Publish(const FrameResult& r, StreamClock::time_point trigger) {
    StreamOutput o;
    o.frame = r;
    const StreamClock::time_point arrived = TakeArrival(r.t_cam_ns, trigger);
    o.has_estimate = IsProcessed(r.status) && estimator->initialized();
    if (o.has_estimate) {
      o.estimate = estimator->estimate();
      if (o.estimate.imu_estimated) predictor.SetBase(o.estimate);
    }
    o.health = estimator->health();
    o.identifiability = estimator->identifiability();
    const StreamClock::time_point now = StreamClock::now();
    o.latency_ns = NsBetween(std::max(arrived, trigger), now);
    o.frame_age_ns = NsBetween(arrived, now);
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      if (unread.size() >= static_cast<std::size_t>(options.output_capacity)) {
        unread.pop_front();
        ++outputs_overwritten;
      }
      unread.push_back(o);
      if (o.has_estimate) latest = o;
      ++outputs;
    }
    if (o.has_estimate) {
      camera_latency.Record(o.latency_ns);
      frame_age.Record(o.frame_age_ns);
    }
    if (callback) {
      try {
        callback(o);
      } catch (const std::exception& e) {
        RecordError(std::string("output callback: ") + e.what());
      } catch (...) {
        RecordError("output callback: an exception that is not a std::exception");
      }
    }
  }

  void PublishCounters() {
    const EstimatorCounters c = estimator->counters();
    const int pending = estimator->pending_frames();
    std::vector<IdentifiabilitySegment> segments = estimator->identifiability_segments();
    std::vector<LandmarkEstimate> lms = estimator->landmarks();
    std::lock_guard<std::mutex> lock(out_mutex);
    estimator_counters = c;
    pending_frames = pending;
    identifiability_segments = std::move(segments);
    slam_landmarks = std::move(lms);
  }
};

StreamingEstimator::StreamingEstimator(const StreamingOptions& options,
                                       const EstimatorOptions& estimator_options,
                                       const CameraImuCalibration& initial_calibration,
                                       const ImuNoise& imu_noise)
    : impl_(std::make_unique<Impl>(options, estimator_options, initial_calibration, imu_noise)) {}

StreamingEstimator::~StreamingEstimator() {
  if (!impl_) return;
  std::lock_guard<std::mutex> lock(impl_->control_mutex);
  impl_->StopLocked(StopMode::kDiscard);
}

void StreamingEstimator::SetMapLandmarks(const std::vector<Landmark>& landmarks,
                                         LandmarkFrame frame) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.control_mutex);
  m.RequireStopped("SetMapLandmarks");
  m.estimator->SetMapLandmarks(landmarks, frame);  // throws on bad landmarks
  m.has_landmarks = true;
  m.landmarks = landmarks;
  m.landmark_frame = frame;
}

void StreamingEstimator::SetGroundTruthInit(const GroundTruthSample& truth,
                                            const Eigen::Matrix3d& R_G_B) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.control_mutex);
  m.RequireStopped("SetGroundTruthInit");
  m.estimator->SetGroundTruthInit(truth, R_G_B);
  m.has_gt_init = true;
  m.gt_init = truth;
  m.gt_R_G_B = R_G_B;
}

void StreamingEstimator::SetOutputCallback(OutputCallback callback) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.control_mutex);
  m.RequireStopped("SetOutputCallback");
  m.callback = std::move(callback);
}

void StreamingEstimator::SetImuRateCallback(ImuRateCallback callback) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.control_mutex);
  m.RequireStopped("SetImuRateCallback");
  m.imu_callback = std::move(callback);
}

void StreamingEstimator::SetImageFrontend(ImageFrontendKind kind, const AprilGridTarget& target) {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.control_mutex);
  m.RequireStopped("SetImageFrontend");
  if (kind == ImageFrontendKind::kAprilGrid) {
    const std::string why = target.validate();
    if (!why.empty()) throw InputError("SetImageFrontend: AprilGrid target: " + why);
  }
  m.has_frontend = true;
  m.frontend_kind = kind;
  m.frontend_target = target;
  Impl* impl = &m;
  m.stage = std::make_unique<FrontendStage>(
      m.MakeFrontend(), static_cast<std::size_t>(m.options.image_queue_capacity),
      m.options.frame_policy, [impl](CameraFrame f, StreamClock::time_point arrival) {
        return impl->inbox.PushFrame(std::move(f), arrival);
      });
}

void StreamingEstimator::Start() {
  Impl& m = *impl_;
  m.RequireNotFilterThread("Start");
  std::lock_guard<std::mutex> lock(m.control_mutex);
  if (m.running.load()) return;
  m.drain_at_end = true;
  m.inbox.Open();
  m.filter = std::thread([&m] { m.Run(); });
  if (m.stage) m.stage->Start();
  m.running = true;
}

void StreamingEstimator::Stop(StopMode mode) {
  Impl& m = *impl_;
  m.RequireNotFilterThread("Stop");
  std::lock_guard<std::mutex> lock(m.control_mutex);
  m.StopLocked(mode);
}

void StreamingEstimator::Reset() {
  Impl& m = *impl_;
  m.RequireNotFilterThread("Reset");
  std::lock_guard<std::mutex> lock(m.control_mutex);
  m.StopLocked(StopMode::kDiscard);
  m.estimator = std::make_unique<Estimator>(m.estimator_options, m.calib, m.noise);
  m.ApplyConfiguration();
  m.frame_arrivals.clear();
  if (m.stage) m.stage->Clear(m.MakeFrontend());
  m.inbox.Clear();
  m.predictor.Clear();
  m.camera_latency.Clear();
  m.frame_age.Clear();
  m.imu_latency.Clear();
  std::lock_guard<std::mutex> out(m.out_mutex);
  m.unread.clear();
  m.latest.reset();
  m.imu_fed = 0;
  m.frames_fed = 0;
  m.outputs = m.outputs_overwritten = 0;
  m.estimator_counters = EstimatorCounters();
  m.identifiability_segments.clear();
  m.slam_landmarks.clear();
  m.pending_frames = 0;
  m.error.clear();
}

bool StreamingEstimator::AddImu(const ImuSample& sample) {
  Impl& m = *impl_;
  const StreamClock::time_point arrival = StreamClock::now();
  if (m.inbox.PushImu(sample, arrival) != InputVerdict::kAccepted) return false;
  ImuRateState state;
  if (!m.predictor.AddImu(sample, &state)) return true;
  m.imu_latency.Record(NsBetween(arrival, StreamClock::now()));
  if (m.imu_callback) {
    try {
      m.imu_callback(state);
    } catch (const std::exception& e) {
      m.RecordError(std::string("IMU-rate callback: ") + e.what());
    } catch (...) {
      m.RecordError("IMU-rate callback: an exception that is not a std::exception");
    }
  }
  return true;
}

bool StreamingEstimator::AddFeatures(int64_t t_ns, std::vector<FeatureObservation> observations) {
  Impl& m = *impl_;
  const StreamClock::time_point arrival = StreamClock::now();
  CameraFrame f;
  f.t_ns = t_ns;
  f.features = std::move(observations);
  return m.inbox.PushFrame(std::move(f), arrival) == InputVerdict::kAccepted;
}

bool StreamingEstimator::AddImage(int64_t t_ns, const cv::Mat& gray) {
  Impl& m = *impl_;
  const StreamClock::time_point arrival = StreamClock::now();
  if (!m.stage) {
    throw InputError("StreamingEstimator::AddImage: no image front end (SetImageFrontend "
                     "before Start)");
  }
  return m.stage->Push(t_ns, gray, arrival) == InputVerdict::kAccepted;
}

std::optional<StreamOutput> StreamingEstimator::Latest() const {
  std::lock_guard<std::mutex> lock(impl_->out_mutex);
  return impl_->latest;
}

std::vector<StreamOutput> StreamingEstimator::Drain() {
  std::lock_guard<std::mutex> lock(impl_->out_mutex);
  std::vector<StreamOutput> out(std::make_move_iterator(impl_->unread.begin()),
                                std::make_move_iterator(impl_->unread.end()));
  impl_->unread.clear();
  return out;
}

ImuRateState StreamingEstimator::LatestImuRate() const { return impl_->predictor.Latest(); }

StreamingStatus StreamingEstimator::Status() const {
  const Impl& m = *impl_;
  StreamingStatus s;
  s.running = m.running.load();
  const InboxCounters c = m.inbox.counters();
  s.imu_queue_depth = c.imu_depth;
  s.frame_queue_depth = c.frame_depth;
  s.imu_accepted = c.imu_accepted;
  s.frames_accepted = c.frames_accepted;
  s.imu_rejected_out_of_order = c.imu_rejected_out_of_order;
  s.imu_rejected_duplicate = c.imu_rejected_duplicate;
  s.imu_rejected_non_finite = c.imu_rejected_non_finite;
  s.imu_rejected_not_running = c.imu_rejected_not_running;
  s.frames_rejected_out_of_order = c.frames_rejected_out_of_order;
  s.frames_rejected_duplicate = c.frames_rejected_duplicate;
  s.frames_rejected_non_finite = c.frames_rejected_non_finite;
  s.frames_rejected_not_running = c.frames_rejected_not_running;
  s.imu_gaps = c.imu_gaps;
  s.frames_dropped_queue_full = c.frames_dropped_queue_full;
  s.imu_discarded_on_stop = c.imu_discarded_on_stop;
  s.frames_discarded_on_stop = c.frames_discarded_on_stop;
  if (m.stage) {
    const FrontendStageCounters f = m.stage->counters();
    s.image_queue_depth = f.image_queue_depth;
    s.images_accepted = f.images_accepted;
    s.images_rejected_out_of_order = f.images_rejected_out_of_order;
    s.images_rejected_duplicate = f.images_rejected_duplicate;
    s.images_rejected_format = f.images_rejected_format;
    s.images_rejected_not_running = f.images_rejected_not_running;
    s.images_dropped_queue_full = f.images_dropped_queue_full;
    s.images_refused_by_frontend = f.images_refused_by_frontend;
    s.images_discarded_on_stop = f.images_discarded_on_stop;
    s.images_processed = f.images_processed;
    const int64_t n = f.images_processed + f.images_refused_by_frontend;
    s.frontend_ms_mean = n > 0 ? f.frontend_ms_total / static_cast<double>(n) : 0.0;
  }
  {
    std::lock_guard<std::mutex> lock(m.out_mutex);
    s.filter_pending_frames = m.pending_frames;
    s.outputs_unread = m.unread.size();
    s.imu_fed = m.imu_fed.load();
    s.frames_fed = m.frames_fed.load();
    s.outputs = m.outputs;
    s.outputs_overwritten = m.outputs_overwritten;
    s.estimator = m.estimator_counters;
    s.identifiability = m.identifiability_segments;
    s.error = m.error;
  }
  s.camera_latency = m.camera_latency.Percentiles();
  s.camera_frame_age = m.frame_age.Percentiles();
  s.imu_rate_latency = m.imu_latency.Percentiles();
  return s;
}

std::vector<LandmarkEstimate> StreamingEstimator::Landmarks() const {
  std::lock_guard<std::mutex> lock(impl_->out_mutex);
  return impl_->slam_landmarks;
}

const StreamingOptions& StreamingEstimator::options() const { return impl_->options; }
const EstimatorOptions& StreamingEstimator::estimator_options() const {
  return impl_->estimator_options;
}

}  // namespace tdvio
