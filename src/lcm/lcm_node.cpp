#include "lcm/lcm_node.h"

#include <algorithm>
#include <thread>
#include <vector>

#include "tdvio/core/error.h"
#include "lcm/flush.h"

namespace tdvio {

namespace {

constexpr int kHandleTimeoutMs = 10;

int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

LcmNode::LcmNode(const std::string& url, const LcmNodeOptions& options,
                 StreamingEstimator* estimator)
    : options_(options), estimator_(estimator), lcm_(url) {
  const std::string why = options_.validate();
  if (!why.empty()) throw InputError("node options: " + why);
  if (estimator_ == nullptr) throw InputError("LcmNode: no estimator");
  if (!lcm_.good()) throw InputError("--lcm-url: cannot open LCM at '" + url + "'");
  // Private to this node (process and object): its shutdown marker is not anyone else's.
  flush_channel_ = PrivateFlushChannel(options_.channels.status, this);
}

LcmNode::~LcmNode() = default;

template <class Msg>
void LcmNode::Publish(const std::string& channel, const Msg& msg) {
  if (lcm_.publish(channel, &msg) != 0) ++counters_.publish_failures;
}

void LcmNode::OnImu(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  ++counters_.imu_received;
  ImuSample sample;
  const DecodeError e = DecodeImu(rbuf->data, static_cast<int>(rbuf->data_size), &sample);
  if (e != DecodeError::kNone) {
    counters_.decode.Count(e);
    return;
  }
  // Rejections (order, duplicates, not running) are counted by the estimator.
  if (!estimator_->AddImu(sample)) return;
  // The IMU-rate state changes exactly on an accepted sample: publish it now.
  const ImuRateState state = estimator_->LatestImuRate();
  Publish(options_.channels.imu_rate, ImuRateMessage(state));
  ++counters_.imu_rate_published;
  if (state.valid) ++counters_.imu_rate_valid;
  const Clock::time_point now = Clock::now();
  if (have_imu_rate_) {
    const double gap_ms = std::chrono::duration<double, std::milli>(now - last_imu_rate_).count();
    counters_.imu_rate_max_gap_ms = std::max(counters_.imu_rate_max_gap_ms, gap_ms);
  }
  last_imu_rate_ = now;
  have_imu_rate_ = true;
}

void LcmNode::OnImage(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  ++counters_.images_received;
  int64_t t_ns = 0;
  cv::Mat gray;
  const DecodeError e = DecodeImage(rbuf->data, static_cast<int>(rbuf->data_size), &t_ns, &gray);
  if (e != DecodeError::kNone) {
    counters_.decode.Count(e);
    return;
  }
  estimator_->AddImage(t_ns, gray);  // drops and rejections: the estimator's status
}

void LcmNode::OnFeatures(const lcm::ReceiveBuffer* rbuf, const std::string&) {
  ++counters_.features_received;
  int64_t t_ns = 0;
  std::vector<FeatureObservation> observations;
  const DecodeError e =
      DecodeFeatures(rbuf->data, static_cast<int>(rbuf->data_size), &t_ns, &observations);
  if (e != DecodeError::kNone) {
    counters_.decode.Count(e);
    return;
  }
  estimator_->AddFeatures(t_ns, std::move(observations));
}

void LcmNode::PublishOutputs() {
  for (const StreamOutput& o : estimator_->Drain()) {
    Publish(options_.channels.estimate, EstimateMessage(o));
    ++counters_.estimates_published;
  }
}

status_t LcmNode::StatusMessage() const {
  const StreamingStatus s = estimator_->Status();
  const LcmNodeCounters& c = counters_;
  status_t m{};
  m.wall_t_ns = WallNs();
  const ImuRateState imu_rate = estimator_->LatestImuRate();
  m.imu_t_ns = imu_rate.t_ns;
  m.running = s.running;
  m.imu_queue_depth = static_cast<int32_t>(s.imu_queue_depth);
  m.frame_queue_depth = static_cast<int32_t>(s.frame_queue_depth);
  m.image_queue_depth = static_cast<int32_t>(s.image_queue_depth);
  m.imu_received = c.imu_received;
  m.images_received = c.images_received;
  m.features_received = c.features_received;
  m.decode_truncated = c.decode.truncated;
  m.decode_wrong_type = c.decode.wrong_type;
  m.decode_wrong_size = c.decode.wrong_size;
  m.decode_non_finite = c.decode.non_finite;
  m.decode_bad_encoding = c.decode.bad_encoding;
  m.imu_rejected_out_of_order = s.imu_rejected_out_of_order;
  m.imu_rejected_duplicate = s.imu_rejected_duplicate;
  m.imu_rejected_not_running = s.imu_rejected_not_running;
  m.frames_rejected_out_of_order = s.frames_rejected_out_of_order;
  m.frames_rejected_duplicate = s.frames_rejected_duplicate;
  m.frames_rejected_not_running = s.frames_rejected_not_running;
  m.images_rejected = s.images_rejected_out_of_order + s.images_rejected_duplicate +
                      s.images_rejected_format + s.images_rejected_not_running;
  m.images_refused_by_frontend = s.images_refused_by_frontend;
  m.imu_gaps = s.imu_gaps;
  m.frames_dropped_queue_full = s.frames_dropped_queue_full;
  m.images_dropped_queue_full = s.images_dropped_queue_full;
  m.outputs = s.outputs;
  m.estimates_published = c.estimates_published;
  m.imu_rate_published = c.imu_rate_published;
  m.imu_rate_max_gap_ms = c.imu_rate_max_gap_ms;
  m.camera_latency_p50_ms = s.camera_latency.p50_ms;
  m.camera_latency_max_ms = s.camera_latency.max_ms;
  const std::optional<StreamOutput> latest = estimator_->Latest();
  m.lost = latest && latest->health.lost;
  if (latest && !s.identifiability.empty()) {
    m.identifiability = IdentifiabilityName(latest->identifiability.status);
    m.identifiability_reason = latest->identifiability.reason;
  }
  m.error = s.error;
  return m;
}

void LcmNode::PublishStatus() {
  Publish(options_.channels.status, StatusMessage());
  ++counters_.status_published;
}

void LcmNode::Flush() {
  const LcmFlushResult r = FlushLcm(lcm_, flush_channel_, options_.flush_timeout_s);
  counters_.flushed = r.confirmed;
  counters_.flush_ms = r.wait_ms;
}

void LcmNode::Run(const std::function<bool()>& stop_requested,
                  const std::function<void()>& on_ready) {
  const LcmChannels& ch = options_.channels;
  std::vector<lcm::Subscription*> subs;
  auto subscribe = [&](const std::string& channel,
                       void (LcmNode::*handler)(const lcm::ReceiveBuffer*, const std::string&),
                       int capacity) {
    lcm::Subscription* sub = lcm_.subscribe(channel, handler, this);
    sub->setQueueCapacity(capacity);
    subs.push_back(sub);
  };
  estimator_->Start();
  subscribe(ch.imu, &LcmNode::OnImu, options_.imu_lcm_queue);
  subscribe(ch.features, &LcmNode::OnFeatures, options_.frame_lcm_queue);
  subscribe(ch.image, &LcmNode::OnImage, options_.frame_lcm_queue);
  if (on_ready) on_ready();

  const auto period = std::chrono::duration<double>(options_.status_period_s);
  Clock::time_point last_status = Clock::now();
  while (!stop_requested()) {
    if (lcm_.handleTimeout(kHandleTimeoutMs) < 0) {
      // The provider lost its connection (a tcpq hub went away): stay up, try again.
      ++counters_.lcm_errors;
      std::this_thread::sleep_for(std::chrono::milliseconds(kHandleTimeoutMs));
    }
    PublishOutputs();
    if (Clock::now() - last_status >= period) {
      PublishStatus();
      last_status = Clock::now();
    }
  }
  for (lcm::Subscription* sub : subs) lcm_.unsubscribe(sub);
  estimator_->Stop(StreamingEstimator::StopMode::kDrain);
  PublishOutputs();
  PublishStatus();
  Flush();
}

}  // namespace tdvio
