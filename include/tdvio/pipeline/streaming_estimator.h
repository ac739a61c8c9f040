// StreamingEstimator: the thread-safe, live form of the Estimator (Li & Mourikis, IJRR 2014,
// sec. 4.4): each sensor's readings are queued as they arrive, from any thread; one filter
// thread, owned by this object, feeds the deterministic Estimator (tdvio/filter/estimator.h)
// in stamp order, and the Estimator processes a frame once the IMU covers t_cam + td_hat
// (td of either sign). Results are the camera-rate outputs (state with covariance, td and
// extrinsics with their sigmas in the snapshot, the frame's status) and an IMU-rate state:
// the latest filtered state propagated with the IMU samples received since. docs/API.md
// shows how to feed it and read its results.
//
// Time and frames: as everywhere in tdvio (docs/DESIGN.md): t_ns int64 nanoseconds, IMU
// samples stamped in IMU time, frames in camera time (a frame stamped t_cam was taken at IMU
// time t_cam + td). IMU stamps are never shifted by td.
//
// Input: observations (AddFeatures), or gray images (AddImage) that a front-end thread of
// this object turns into observations (SetImageFrontend: KLT tracks or AprilGrid corners).
//
// Threads: the filter thread (and the front-end thread, with images) exist between Start()
// and Stop() and are always joined (by Stop(), Reset() or the destructor); no thread is
// detached.
//
// Back-pressure (what happens when a queue is full):
//   - IMU samples are never dropped: AddImu() blocks its caller until the filter thread has
//     made room in the IMU queue (StreamingOptions::imu_queue_capacity).
//   - Frames: with FramePolicy::kDropOldest (default, live sensors) a frame arriving at a
//     full frame queue makes the oldest queued frame drop (counted in
//     StreamingStatus::frames_dropped_queue_full); AddFeatures() never blocks. With
//     FramePolicy::kBlock (offline replay as fast as the filter goes) AddFeatures() blocks
//     like AddImu(), and no frame is dropped. Images: the same policy on the image queue
//     (image_queue_capacity; images_dropped_queue_full) in front of the front end.
// A frame stays in the frame queue until the IMU data received reach its stamp t_cam, and IMU
// samples more than max_imu_lead_s beyond the newest frame's stamp stay in the IMU queue
// (unless it is full), so that the filter sees both streams in stamp order as the
// deterministic replay feeds them (exactly so with max_imu_lead_s = 0). Producers faster than
// real time (an offline replay) may outrun each other by more than the queues hold: use
// FramePolicy::kBlock, max_imu_lead_s = 0 and an IMU queue that holds the whole input, as
// tdvio_replay --threaded does at --rate 0, or pace the producers.
//
// Bad input never reaches the filter: a sample or frame that is not after the previous one
// of its stream (out of order, or a duplicate stamp), a non-finite value, or one that arrives
// while the estimator is not running is rejected (the call returns false) and counted by cause
// in Status(). IMU gaps longer than EstimatorOptions::propagation.max_imu_gap_s are counted
// (imu_gaps) and forwarded: the filter's health monitor decides (health.max_imu_gap_s).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "tdvio/core/calibration.h"
#include "tdvio/core/options_table.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/filter/estimator_options.h"
#include "tdvio/filter/frame_result.h"
#include "tdvio/filter/health.h"
#include "tdvio/filter/identifiability.h"
#include "tdvio/frontend/aprilgrid_target.h"

namespace tdvio {

/// What AddFeatures() does when the frame queue is full (see the back-pressure note above).
enum class FramePolicy { kDropOldest, kBlock };
inline constexpr OptionChoice<FramePolicy> kFramePolicyChoices[] = {
    {FramePolicy::kDropOldest, "drop_oldest"}, {FramePolicy::kBlock, "block"}};

struct StreamingOptions {
  /// IMU samples queued for the filter thread; AddImu() blocks while it is full. Keep it
  /// under a few seconds of IMU data (see max_imu_lead_s).
  int imu_queue_capacity = 1000;
  /// The filter thread takes IMU samples at most this far beyond the newest frame's stamp
  /// [s], so that the IMU stream cannot outrun the frames (the Estimator keeps a bounded IMU
  /// history before it is initialised); beyond it only when the IMU queue is full (a camera
  /// that stopped does not stop the IMU). Live: more than td + the filter's look-ahead, so
  /// that no frame waits for the next one. 0: the filter sees exactly the deterministic
  /// replay's order (IMU samples after a frame wait for the next frame to arrive; with an
  /// IMU queue that never fills the outputs are the replay's, snapshot for snapshot); with
  /// a lead the filter's states are the same, but when the replay processes two frames in one
  /// Estimator call (both outputs show the state after the second) the stream may process them
  /// in two.
  double max_imu_lead_s = 2.0;
  /// Frames queued for the filter thread (including those waiting for the IMU to reach their
  /// stamp).
  int frame_queue_capacity = 8;
  FramePolicy frame_policy = FramePolicy::kDropOldest;
  /// Images queued for the front-end thread (AddImage); frame_policy applies to it too.
  int image_queue_capacity = 2;
  /// Camera-rate outputs kept for Drain(); when full, the oldest unread one is overwritten
  /// (counted in StreamingStatus::outputs_overwritten).
  int output_capacity = 10000;
  /// The IMU-rate state is propagated at most this far beyond the filtered state [s]; past
  /// it (the filter stalled, or lost) it is marked not valid.
  double imu_rate_horizon_s = 1.0;
  /// The most recent latencies kept for the percentiles of Status().
  int latency_window = 20000;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("imu_queue_capacity", s.imu_queue_capacity, OptionRange::AtLeast(1),
            "IMU samples queued for the filter; AddImu blocks while it is full");
    t.Field("max_imu_lead_s", s.max_imu_lead_s, OptionRange::Closed(0.0, 5.0),
            "IMU handed to the filter at most this far beyond the newest frame [s]; 0: the "
            "replay's order");
    t.Field("frame_queue_capacity", s.frame_queue_capacity, OptionRange::AtLeast(1),
            "frames queued for the filter");
    t.Choice("frame_policy", s.frame_policy, kFramePolicyChoices,
             "full frame queue: drop_oldest (live) or block (offline replay)");
    t.Field("image_queue_capacity", s.image_queue_capacity, OptionRange::AtLeast(1),
            "images queued for the front-end thread (AddImage)");
    t.Field("output_capacity", s.output_capacity, OptionRange::AtLeast(1),
            "camera-rate outputs kept for Drain(); the oldest unread is overwritten");
    t.Field("imu_rate_horizon_s", s.imu_rate_horizon_s, OptionRange::Positive(),
            "IMU-rate state propagated at most this far beyond the filtered state [s]");
    t.Field("latency_window", s.latency_window, OptionRange::AtLeast(1),
            "most recent latencies kept for the percentiles");
  }
  /// "" when valid, else the reason (names the key).
  std::string validate() const;
};

/// Percentiles of a latency over the most recent StreamingOptions::latency_window outputs
/// (nearest rank; all 0 when count == 0) [ms].
struct LatencyPercentiles {
  int64_t count = 0;  ///< outputs measured since Start (or Reset), not only those kept
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
};

/// A snapshot of the queues and counters (Status()).
struct StreamingStatus {
  bool running = false;
  // Queue depths at the time of the snapshot.
  std::size_t imu_queue_depth = 0;
  std::size_t frame_queue_depth = 0;
  int filter_pending_frames = 0;  ///< frames inside the Estimator waiting for t_cam + td_hat
  std::size_t outputs_unread = 0;  ///< camera-rate outputs waiting for Drain()
  // Inputs accepted into the queues.
  int64_t imu_accepted = 0;
  int64_t frames_accepted = 0;
  // Inputs rejected, by cause (the call returned false).
  int64_t imu_rejected_out_of_order = 0;   ///< t_ns before the previous sample's
  int64_t imu_rejected_duplicate = 0;      ///< t_ns equal to the previous sample's
  int64_t imu_rejected_non_finite = 0;
  int64_t imu_rejected_not_running = 0;    ///< before Start(), after Stop(), or while stopping
  int64_t frames_rejected_out_of_order = 0;
  int64_t frames_rejected_duplicate = 0;
  int64_t frames_rejected_non_finite = 0;  ///< a non-finite pixel coordinate
  int64_t frames_rejected_not_running = 0;
  // Images (AddImage), when an image front end is set.
  std::size_t image_queue_depth = 0;
  int64_t images_accepted = 0;
  int64_t images_rejected_out_of_order = 0;
  int64_t images_rejected_duplicate = 0;
  int64_t images_rejected_format = 0;      ///< empty, or not 8-bit single-channel
  int64_t images_rejected_not_running = 0;
  int64_t images_dropped_queue_full = 0;   ///< kDropOldest, oldest first
  int64_t images_refused_by_frontend = 0;  ///< e.g. not the calibration's size (no frame)
  int64_t images_discarded_on_stop = 0;
  int64_t images_processed = 0;            ///< turned into frames
  double frontend_ms_mean = 0;             ///< the front end's time per image
  /// Accepted IMU samples more than propagation.max_imu_gap_s after the previous one (not
  /// rejected: forwarded to the filter, whose health monitor handles them).
  int64_t imu_gaps = 0;
  // Drops, by cause.
  int64_t frames_dropped_queue_full = 0;   ///< FramePolicy::kDropOldest, oldest first
  int64_t imu_discarded_on_stop = 0;       ///< queued when Stop(kDiscard) or Reset() came
  int64_t frames_discarded_on_stop = 0;
  int64_t outputs_overwritten = 0;         ///< not Drain()ed before output_capacity was reached
  // The filter thread's work.
  int64_t imu_fed = 0;                     ///< samples handed to the Estimator
  int64_t frames_fed = 0;
  int64_t outputs = 0;                     ///< camera-rate outputs published (one per frame)
  EstimatorCounters estimator;             ///< the Estimator's own counters (as of its last output)
  /// The run's identifiability segments (Estimator::identifiability_segments()), as of then.
  std::vector<IdentifiabilitySegment> identifiability;
  /// Camera-rate output: from the arrival of the last input it needed (the frame itself, or
  /// the IMU sample that brought the IMU data to t_cam + td_hat) to its publication.
  LatencyPercentiles camera_latency;
  /// Camera-rate output: from the frame's arrival to its publication (includes the wait for
  /// the IMU data to reach t_cam + td_hat when td_hat > 0).
  LatencyPercentiles camera_frame_age;
  /// IMU-rate state: from the sample's arrival (AddImu() called) to the state it produced.
  LatencyPercentiles imu_rate_latency;
  /// What the filter thread or the output callback threw, if anything ("" else). A throw of
  /// the Estimator ends the filter thread's work: inputs are then rejected as not running.
  std::string error;
};

/// One camera-rate output: every frame handed to the filter gets one (processed, dropped by
/// the filter, or stopped); a frame dropped at the full frame queue gets none (it is counted
/// in StreamingStatus::frames_dropped_queue_full).
struct StreamOutput {
  FrameResult frame;
  /// The filter is initialised and the frame was processed (IsProcessed(frame.status)): the
  /// estimate after it is valid. Same rule as the deterministic replay's records.
  bool has_estimate = false;
  EstimateSnapshot estimate;  ///< at IMU time estimate.t_ns = t_cam + td_hat; td, extrinsics, P
  FilterHealth health;
  /// Whether the recent motion reveals td (Estimator::identifiability()).
  IdentifiabilityVerdict identifiability;
  /// As StreamingStatus::camera_latency and camera_frame_age, for this output [ns].
  int64_t latency_ns = 0;
  int64_t frame_age_ns = 0;
};

/// The IMU-rate state: the latest camera-rate estimate propagated (value only, biases held)
/// with the IMU samples received since, to the newest sample's stamp (IMU time).
struct ImuRateState {
  bool valid = false;      ///< false before the first estimate, or beyond imu_rate_horizon_s
  int64_t t_ns = 0;        ///< IMU time of the state: the newest IMU sample's stamp
  int64_t base_t_ns = 0;   ///< IMU time of the filtered state it was propagated from
  Eigen::Quaterniond q_G_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_I_rad_s = Eigen::Vector3d::Zero();  ///< bias-corrected rate at t_ns
};

class StreamingEstimator {
 public:
  /// Runs on the filter thread, once per camera-rate output, in frame order. It may read
  /// the output, call Status(), Latest(), Drain(), LatestImuRate(); it must be quick (the
  /// filter waits for it) and must not call AddImu(), AddFeatures() (a full queue would wait
  /// for the filter thread itself), Start(), Stop() or Reset() (they throw InputError when
  /// called from it). What it throws is caught and reported in StreamingStatus::error.
  using OutputCallback = std::function<void(const StreamOutput&)>;
  /// The IMU-rate output by callback: runs on the thread that called AddImu(), before
  /// AddImu() returns, once per accepted sample that produced a valid IMU-rate state, with
  /// that state (the one LatestImuRate() returned right then). It must be quick (its
  /// producer waits, and so does the IMU queue behind it); it may call what that producer
  /// thread may call, except AddImu() (it would recurse). What it throws is caught and
  /// reported in StreamingStatus::error; the sample stays accepted.
  using ImuRateCallback = std::function<void(const ImuRateState&)>;

  enum class StopMode {
    /// Stop taking input, process everything queued, then the end of the input
    /// (Estimator::Flush(): frames the IMU never reached are dropped with the reason).
    kDrain,
    /// Stop taking input and throw away what is queued (counted as discarded); the frame
    /// being processed is finished. The Estimator keeps its state (Start() continues it).
    kDiscard,
  };

  /// Throws InputError if the options (either), the calibration or the IMU noise are
  /// invalid, naming what and why. Not running until Start().
  StreamingEstimator(const StreamingOptions& options, const EstimatorOptions& estimator_options,
                     const CameraImuCalibration& initial_calibration, const ImuNoise& imu_noise);
  /// Stop(StopMode::kDiscard) if running.
  ~StreamingEstimator();
  StreamingEstimator(const StreamingEstimator&) = delete;
  StreamingEstimator& operator=(const StreamingEstimator&) = delete;

  // Configuration: before Start() (InputError while running); kept across Reset().
  /// As Estimator::SetMapLandmarks.
  void SetMapLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame);
  /// As Estimator::SetGroundTruthInit.
  void SetGroundTruthInit(const GroundTruthSample& truth,
                          const Eigen::Matrix3d& R_G_B = Eigen::Matrix3d::Identity());
  void SetOutputCallback(OutputCallback callback);
  void SetImuRateCallback(ImuRateCallback callback);
  /// The front end of AddImage(): KLT point tracks (MSCKF) or the corners of `target`
  /// (map mode; ids 4 * tag + corner, as LoadAprilGrid(...).CornerLandmarks()), on the
  /// initial calibration's intrinsics.
  enum class ImageFrontendKind { kKlt, kAprilGrid };
  void SetImageFrontend(ImageFrontendKind kind, const AprilGridTarget& target = {});

  // Control: from any thread but the output callback's; serialised among themselves.
  /// Starts the filter thread and the intake of inputs. No-op when running.
  void Start();
  /// Stops the intake, then the filter thread as `mode` says, and joins it. Producers
  /// blocked in AddImu()/AddFeatures() return false (rejected: not running). No-op when not
  /// running.
  void Stop(StopMode mode = StopMode::kDrain);
  /// Stop(kDiscard), then a new Estimator from the constructor's arguments and the
  /// configuration above; queues, outputs, counters and latencies cleared. Not running
  /// afterwards: call Start().
  void Reset();

  // Input: thread-safe, from any thread (typically one per sensor).
  /// One IMU sample (IMU time). Blocks while the IMU queue is full. On acceptance it also
  /// advances the IMU-rate state, on the calling thread. False when rejected (see above).
  bool AddImu(const ImuSample& sample);
  /// One frame's observations (raw pixels), stamped t_ns in camera time. Never blocks with
  /// FramePolicy::kDropOldest. False when rejected.
  bool AddFeatures(int64_t t_ns, std::vector<FeatureObservation> observations);
  /// One 8-bit gray image (CV_8UC1, the calibration's resolution), stamped t_ns in camera
  /// time; copied (the caller may reuse its buffer). The front-end thread turns it into a
  /// frame's observations. InputError without SetImageFrontend(). Never blocks with
  /// kDropOldest. False when rejected (order, duplicate, format, not running).
  bool AddImage(int64_t t_ns, const cv::Mat& gray);

  // Results: thread-safe, from any thread.
  /// The latest camera-rate output with an estimate (has_estimate), if any.
  std::optional<StreamOutput> Latest() const;
  /// Every camera-rate output since the previous Drain(), in frame order (at most
  /// output_capacity of them).
  std::vector<StreamOutput> Drain();
  /// The IMU-rate state as of the newest accepted IMU sample (polling; SetImuRateCallback
  /// for every state).
  ImuRateState LatestImuRate() const;
  StreamingStatus Status() const;
  /// The SLAM landmarks in the state (mode slam; empty in the other modes) with their
  /// marginal covariances, as Estimator::landmarks() returned after the filter thread's
  /// latest step (updated after the step's outputs are published: an output callback sees
  /// the step before); after Stop(kDrain), those at the end of the input (the deterministic
  /// replay's ReplayResult::landmarks). Cleared by Reset().
  std::vector<LandmarkEstimate> Landmarks() const;

  const StreamingOptions& options() const;
  const EstimatorOptions& estimator_options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tdvio
