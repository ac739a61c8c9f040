#include "lcm/log_writer.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "lcm/messages.h"
#include "pipeline/image_prefetcher.h"

namespace tdvio {

namespace {

// The IMU samples to log (damage gaps cut out) with the time each is delivered at.
struct ImuDelivery {
  size_t index = 0;       // into dataset.imu
  int64_t deliver_ns = 0; // the log event's time: the stamp, or the end of its burst
};

std::vector<ImuDelivery> PlanImu(const Dataset& dataset, const LcmLogDamage& d,
                                 LcmLogStats* stats) {
  std::vector<ImuDelivery> out;
  if (dataset.imu.empty()) return out;
  const int64_t t0 = dataset.imu.front().t_ns;
  int64_t next_gap = d.gap_period_s > 0 ? t0 + SecondsToNs(d.gap_period_s)
                                        : std::numeric_limits<int64_t>::max();
  for (size_t k = 0; k < dataset.imu.size(); ++k) {
    const int64_t t = dataset.imu[k].t_ns;
    if (t >= next_gap + SecondsToNs(d.gap_s)) next_gap += SecondsToNs(d.gap_period_s);
    if (t >= next_gap && t < next_gap + SecondsToNs(d.gap_s)) {
      ++stats->imu_cut;
      continue;
    }
    out.push_back({k, t});
  }
  if (d.burst_period_s > 0) {
    int64_t next_burst = t0 + SecondsToNs(d.burst_period_s);
    for (size_t i = 0; i < out.size(); ++i) {
      if (dataset.imu[out[i].index].t_ns < next_burst) continue;
      const size_t end = std::min(out.size(), i + static_cast<size_t>(d.burst_samples));
      const int64_t deliver = out[end - 1].deliver_ns;
      for (size_t j = i; j < end; ++j) out[j].deliver_ns = deliver;
      next_burst += SecondsToNs(d.burst_period_s);
      i = end - 1;
    }
  }
  return out;
}

// Damages an encoded message as `kind` says (0 truncated, 1 fingerprint, 2 bytes appended;
// 3, the non-finite value, is set before encoding by the caller).
void Corrupt(int kind, std::vector<uint8_t>* bytes) {
  if (kind == 0) bytes->resize(bytes->size() / 2);
  if (kind == 1) (*bytes)[0] ^= 0xFF;
  if (kind == 2) bytes->insert(bytes->end(), {0xDE, 0xAD, 0x00});
}

class LogOut {
 public:
  explicit LogOut(const std::string& path) : path_(path), log_(path, "w") {
    if (!log_.good()) throw InputError(path + ": cannot create the LCM log file");
  }
  void Write(const std::string& channel, int64_t t_ns, const std::vector<uint8_t>& bytes) {
    lcm::LogEvent ev;
    ev.eventnum = 0;  // set by LCM
    ev.timestamp = t_ns / 1000;
    ev.channel = channel;
    ev.datalen = static_cast<int32_t>(bytes.size());
    ev.data = const_cast<uint8_t*>(bytes.data());
    if (log_.writeEvent(&ev) != 0) throw InputError(path_ + ": writing an LCM log event failed");
  }

 private:
  std::string path_;
  lcm::LogFile log_;
};

}  // namespace

std::string LcmLogDamage::validate() const {
  if (!(corrupt_fraction >= 0 && corrupt_fraction <= 1)) return "corrupt_fraction must be in [0, 1]";
  if (!(burst_period_s >= 0) || !std::isfinite(burst_period_s)) return "burst_period_s must be >= 0";
  if (burst_samples < 1) return "burst_samples must be >= 1";
  if (!(gap_period_s >= 0) || !std::isfinite(gap_period_s)) return "gap_period_s must be >= 0";
  if (!(gap_s > 0) || !std::isfinite(gap_s)) return "gap_s must be > 0";
  if (gap_period_s > 0 && gap_s >= gap_period_s) return "gap_s must be below gap_period_s";
  return "";
}

LcmLogStats WriteDatasetLcmLog(const Dataset& dataset, const std::string& path,
                               const LcmLogOptions& options) {
  const std::string why = options.damage.validate();
  if (!why.empty()) throw InputError("LCM log damage: " + why);
  const std::string why_ch = [&] {
    LcmNodeOptions n;
    n.channels = options.channels;
    return n.validate();
  }();
  if (!why_ch.empty()) throw InputError("LCM log channels: " + why_ch);
  const bool images = options.frames == LcmLogOptions::Frames::kImages;
  if (images && !dataset.has_images) {
    throw InputError(dataset.root + ": no images (mav0/cam0/data/*.png) to log");
  }
  if (!images && !dataset.has_features) {
    throw InputError(dataset.root + ": no cam0/features.csv to log");
  }
  LcmLogStats stats;
  const std::vector<ImuDelivery> imu = PlanImu(dataset, options.damage, &stats);
  std::mt19937_64 rng(options.damage.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  int next_kind = 0;
  // The damage of the next message: -1 none, else the kind (in turn).
  auto damage = [&]() {
    if (options.damage.corrupt_fraction <= 0 || uniform(rng) >= options.damage.corrupt_fraction) {
      return -1;
    }
    ++stats.corrupted;
    return next_kind++ % 4;
  };
  {
    LogOut log(path);
    size_t i = 0, j = 0;
    const std::vector<CameraFrame>& frames = dataset.frames;
    while (i < imu.size() || j < frames.size()) {
      const bool take_imu =
          j >= frames.size() || (i < imu.size() && imu[i].deliver_ns <= frames[j].t_ns);
      std::vector<uint8_t> bytes;
      int kind = damage();
      int64_t t_ns = 0;
      const std::string* channel = nullptr;
      if (take_imu) {
        imu_sample_t m = ImuMessage(dataset.imu[imu[i].index]);
        if (kind == 3) m.w_I_rad_s[0] = std::nan("");
        bytes = Encode(m);
        t_ns = imu[i].deliver_ns;
        channel = &options.channels.imu;
        ++stats.imu_events;
        ++i;
      } else {
        const CameraFrame& f = frames[j++];
        t_ns = f.t_ns;
        if (images) {
          const cv::Mat gray = f.image_path.empty() ? cv::Mat() : ReadGrayImage(f.image_path);
          if (gray.empty()) {
            ++stats.frames_without_image;
            continue;
          }
          image_t m = ImageMessage(f.t_ns, gray);
          if (kind == 3) m.encoding = "rgb8";
          bytes = Encode(m);
          channel = &options.channels.image;
        } else {
          features_t m = FeaturesMessage(f.t_ns, f.features);
          if (kind == 3 && m.u_px.empty()) kind = 0;  // no value to make NaN: truncate
          if (kind == 3) m.u_px[0] = std::nan("");
          bytes = Encode(m);
          channel = &options.channels.features;
        }
        ++stats.frame_events;
      }
      Corrupt(kind, &bytes);
      stats.bytes += static_cast<int64_t>(bytes.size());
      log.Write(*channel, t_ns, bytes);
    }
  }  // closed: everything is on disk
  lcm::LogFile in(path, "r");
  if (!in.good()) throw InputError(path + ": cannot read back the LCM log just written");
  while (in.readNextEvent() != nullptr) ++stats.events_read_back;
  if (stats.events_read_back != stats.imu_events + stats.frame_events) {
    throw InputError(path + ": read back " + std::to_string(stats.events_read_back) +
                     " events of the " + std::to_string(stats.imu_events + stats.frame_events) +
                     " written");
  }
  return stats;
}

}  // namespace tdvio
