#include "lcm/recorded_run.h"

#include <algorithm>
#include <fstream>

#include <lcm/lcm-cpp.hpp>

#include "tdvio/core/error.h"
#include "io/json_writer.h"

namespace tdvio {

RecordedRun ReadRecordedRun(const std::string& path, const LcmChannels& channels) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw InputError(path + ": cannot open the LCM log");
  RecordedRun run;
  bool have_rate = false;
  int64_t last_rate_us = 0, last_rate_t_ns = 0;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    ++run.events;
    const int size = ev->datalen;
    if (ev->channel == channels.estimate) {
      estimate_t m;
      if (DecodeEstimate(ev->data, size, &m) != DecodeError::kNone) {
        ++run.undecodable;
        continue;
      }
      ++run.estimates;
      if (m.frame_status == "dropped") ++run.frames_dropped;
      if (m.has_estimate) {
        ++run.estimates_with_estimate;
        run.last = m;
      }
    } else if (ev->channel == channels.imu_rate) {
      imu_rate_t m;
      if (DecodeImuRate(ev->data, size, &m) != DecodeError::kNone) {
        ++run.undecodable;
        continue;
      }
      ++run.imu_rate;
      if (!m.valid) continue;  // before the first estimate: no state to speak of
      ++run.imu_rate_valid;
      if (have_rate) {
        run.imu_rate_max_receive_gap_ms =
            std::max(run.imu_rate_max_receive_gap_ms, 1e-3 * double(ev->timestamp - last_rate_us));
        run.imu_rate_max_stamp_gap_ms =
            std::max(run.imu_rate_max_stamp_gap_ms, 1e-6 * double(m.t_ns - last_rate_t_ns));
      }
      have_rate = true;
      last_rate_us = ev->timestamp;
      last_rate_t_ns = m.t_ns;
    } else if (ev->channel == channels.status) {
      status_t m;
      if (DecodeStatus(ev->data, size, &m) != DecodeError::kNone) {
        ++run.undecodable;
        continue;
      }
      ++run.status_messages;
      run.last_status = m;
    } else if (ev->channel == channels.imu) {
      ++run.imu_inputs;
    } else if (ev->channel == channels.image || ev->channel == channels.features) {
      ++run.frame_inputs;
    }
  }
  return run;
}

void PrintRecordedRun(std::ostream& os, const RecordedRun& run) {
  os << "recorded: " << run.events << " events; " << run.estimates << " estimates ("
     << run.estimates_with_estimate << " with an estimate, " << run.frames_dropped
     << " frames dropped), " << run.imu_rate << " IMU-rate states (" << run.imu_rate_valid
     << " valid; largest gap " << run.imu_rate_max_receive_gap_ms << " ms received, "
     << run.imu_rate_max_stamp_gap_ms << " ms in stamps), " << run.status_messages
     << " status messages, " << run.undecodable << " undecodable\n";
  if (run.last) {
    os.precision(6);
    os << "live td: " << 1e3 * run.last->td_s << " +- " << 1e3 * run.last->td_sigma_s
       << " ms (frame " << run.last->t_cam_ns << ")\n";
  } else {
    os << "live td: no estimate recorded\n";
  }
  if (run.last_status) {
    const status_t& s = *run.last_status;
    os << "last status: " << s.imu_received << " IMU, " << s.images_received << " images, "
       << s.features_received << " features received; skipped by decoding "
       << s.decode_truncated << " truncated, " << s.decode_wrong_type << " wrong type, "
       << s.decode_wrong_size << " wrong size, " << s.decode_non_finite << " non-finite, "
       << s.decode_bad_encoding << " bad encoding; dropped " << s.frames_dropped_queue_full
       << " frames, " << s.images_dropped_queue_full << " images at full queues; IMU gaps "
       << s.imu_gaps << "\n";
  }
}

void WriteRecordedRunJson(const std::string& path, const RecordedRun& run) {
  std::ofstream f(path);
  if (!f) throw InputError(path + ": cannot write");
  JsonWriter w(&f);
  w.BeginObject();
  w.Integer("events", run.events);
  w.Integer("estimates", run.estimates);
  w.Integer("estimates_with_estimate", run.estimates_with_estimate);
  w.Integer("frames_dropped", run.frames_dropped);
  if (run.last) {
    w.Number("td_s", run.last->td_s);
    w.Number("td_sigma_s", run.last->td_sigma_s);
    w.Integer("last_t_cam_ns", run.last->t_cam_ns);
  }
  w.Integer("imu_rate", run.imu_rate);
  w.Integer("imu_rate_valid", run.imu_rate_valid);
  w.Number("imu_rate_max_receive_gap_ms", run.imu_rate_max_receive_gap_ms);
  w.Number("imu_rate_max_stamp_gap_ms", run.imu_rate_max_stamp_gap_ms);
  w.Integer("status_messages", run.status_messages);
  w.Integer("undecodable", run.undecodable);
  w.Integer("imu_inputs", run.imu_inputs);
  w.Integer("frame_inputs", run.frame_inputs);
  if (run.last_status) {
    const status_t& s = *run.last_status;
    w.BeginObject("status");
    w.Integer("imu_received", s.imu_received);
    w.Integer("images_received", s.images_received);
    w.Integer("features_received", s.features_received);
    w.Integer("decode_truncated", s.decode_truncated);
    w.Integer("decode_wrong_type", s.decode_wrong_type);
    w.Integer("decode_wrong_size", s.decode_wrong_size);
    w.Integer("decode_non_finite", s.decode_non_finite);
    w.Integer("decode_bad_encoding", s.decode_bad_encoding);
    w.Integer("frames_dropped_queue_full", s.frames_dropped_queue_full);
    w.Integer("images_dropped_queue_full", s.images_dropped_queue_full);
    w.Integer("imu_gaps", s.imu_gaps);
    w.Integer("outputs", s.outputs);
    w.Number("imu_rate_max_gap_ms", s.imu_rate_max_gap_ms);
    w.Bool("lost", s.lost);
    w.EndObject();
  }
  w.EndObject();
  f << "\n";
  if (!f) throw InputError(path + ": write failed");
}

}  // namespace tdvio
