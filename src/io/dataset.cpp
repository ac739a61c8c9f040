// Reader and writer of the EuRoC-style dataset layout (see tdvio/io/dataset.h).
#include "tdvio/io/dataset.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string_view>
#include <unordered_set>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "io/csv.h"

namespace tdvio {
namespace {

using csv::ParseResult;

std::string Join(const std::string& a, const std::string& b) {
  return (std::filesystem::path(a) / b).string();
}

/// Collects skip messages under the cap of DatasetReadOptions::max_messages.
class Skipper {
 public:
  Skipper(DatasetReadReport* report, int max_messages)
      : report_(report), max_messages_(max_messages) {}
  void Skip(const std::string& file, int64_t line, const std::string& why, int64_t* counter) {
    ++*counter;
    if (static_cast<int64_t>(report_->messages.size()) < max_messages_) {
      report_->messages.push_back(file + ":" + std::to_string(line) + ": " + why);
    } else {
      ++report_->messages_dropped;
    }
  }

 private:
  DatasetReadReport* report_;
  int64_t max_messages_;
};

/// Parses `n` comma-separated fields: the first as int64 (stamp or id), the rest as
/// doubles into values[0..n-2]. Returns "" or why the line is bad.
std::string ParseRow(std::string_view line, int min_fields, int max_fields, int64_t* first,
                     double* values, int* fields_found) {
  std::string_view fields[32];
  const int n = csv::SplitFields(line, ',', fields, max_fields);
  if (n < min_fields || n > max_fields) {
    *fields_found = n;
    return "expected " +
           (min_fields == max_fields ? std::to_string(min_fields)
                                     : std::to_string(min_fields) + " to " +
                                           std::to_string(max_fields)) +
           " comma-separated fields, got " + (n > max_fields ? "more" : std::to_string(n));
  }
  *fields_found = n;
  if (csv::ParseInt64(fields[0], first) != ParseResult::kOk) {
    return "field 1: expected an integer, got '" + std::string(fields[0]) + "'";
  }
  for (int i = 1; i < n; ++i) {
    const ParseResult r = csv::ParseDouble(fields[i], &values[i - 1]);
    if (r == ParseResult::kMalformed) {
      return "field " + std::to_string(i + 1) + ": expected a number, got '" +
             std::string(fields[i]) + "'";
    }
    if (r == ParseResult::kNonFinite) {
      return "field " + std::to_string(i + 1) + ": expected a finite number, got '" +
             std::string(fields[i]) + "'";
    }
  }
  return "";
}

std::string StampOrder(int64_t t_ns, int64_t last_ns) {
  return t_ns == last_ns ? "duplicate timestamp " + std::to_string(t_ns)
                         : "timestamp " + std::to_string(t_ns) + " goes backwards (previous " +
                               std::to_string(last_ns) + ")";
}

void ReadImu(const std::string& path, Skipper* skipper, Dataset* out) {
  const std::string text = csv::ReadFileToString(path);
  csv::DataLines lines(text);
  std::string_view line;
  int64_t line_no = 0;
  out->imu.reserve(text.size() / 60 + 1);
  DatasetReadReport& rep = out->report;
  while (lines.Next(&line, &line_no)) {
    int64_t t_ns = 0;
    double v[6];
    int n = 0;
    const std::string why = ParseRow(line, 7, 7, &t_ns, v, &n);
    if (!why.empty()) {
      skipper->Skip(path, line_no, why, &rep.imu_skipped);
      continue;
    }
    if (!out->imu.empty() && t_ns <= out->imu.back().t_ns) {
      skipper->Skip(path, line_no, StampOrder(t_ns, out->imu.back().t_ns), &rep.imu_skipped);
      continue;
    }
    ImuSample s;
    s.t_ns = t_ns;
    s.w_I_rad_s = Eigen::Vector3d(v[0], v[1], v[2]);
    s.a_I_mps2 = Eigen::Vector3d(v[3], v[4], v[5]);
    out->imu.push_back(s);
  }
  rep.imu_read = static_cast<int64_t>(out->imu.size());
}

void ReadFrames(const std::string& path, const std::string& image_dir, Skipper* skipper,
                Dataset* out) {
  const std::string text = csv::ReadFileToString(path);
  csv::DataLines lines(text);
  std::string_view line;
  int64_t line_no = 0;
  DatasetReadReport& rep = out->report;
  while (lines.Next(&line, &line_no)) {
    std::string_view fields[3];
    const int n = csv::SplitFields(line, ',', fields, 2);
    int64_t t_ns = 0;
    if (n != 2 || fields[1].empty()) {
      skipper->Skip(path, line_no,
                    "expected 2 comma-separated fields (t_ns, filename), got " +
                        (n > 2 ? std::string("more") : std::to_string(n)),
                    &rep.frames_skipped);
      continue;
    }
    if (csv::ParseInt64(fields[0], &t_ns) != ParseResult::kOk) {
      skipper->Skip(path, line_no,
                    "field 1: expected an integer, got '" + std::string(fields[0]) + "'",
                    &rep.frames_skipped);
      continue;
    }
    if (!out->frames.empty() && t_ns <= out->frames.back().t_ns) {
      skipper->Skip(path, line_no, StampOrder(t_ns, out->frames.back().t_ns),
                    &rep.frames_skipped);
      continue;
    }
    CameraFrame frame;
    frame.t_ns = t_ns;
    const std::string image = Join(image_dir, std::string(fields[1]));
    if (csv::IsRegularFile(image)) {
      frame.image_path = image;
      out->has_images = true;
    }
    out->frames.push_back(std::move(frame));
  }
  rep.frames_read = static_cast<int64_t>(out->frames.size());
}

/// features.csv: t_ns, feature_id, u_px, v_px; non-decreasing t_ns.
void ReadFeatures(const std::string& path, bool frames_from_file, Skipper* skipper,
                  Dataset* out) {
  const std::string text = csv::ReadFileToString(path);
  csv::DataLines lines(text);
  std::string_view line;
  int64_t line_no = 0;
  DatasetReadReport& rep = out->report;
  std::vector<CameraFrame>& frames = out->frames;
  int64_t last_t_ns = 0;
  bool have_last = false;
  CameraFrame* current = nullptr;  // frame of last_t_ns (nullptr: not in cam0/data.csv)
  std::unordered_set<int64_t> ids_in_frame;
  size_t cursor = 0;  // frames[cursor] is the first frame with t_ns >= last_t_ns
  while (lines.Next(&line, &line_no)) {
    std::string_view fields[5];
    const int n = csv::SplitFields(line, ',', fields, 4);
    int64_t t_ns = 0, id = 0;
    double uv[2];
    std::string why;
    if (n != 4) {
      why = "expected 4 comma-separated fields (t_ns, feature_id, u_px, v_px), got " +
            (n > 4 ? std::string("more") : std::to_string(n));
    } else if (csv::ParseInt64(fields[0], &t_ns) != ParseResult::kOk) {
      why = "field 1: expected an integer, got '" + std::string(fields[0]) + "'";
    } else if (csv::ParseInt64(fields[1], &id) != ParseResult::kOk) {
      why = "field 2: expected an integer feature id, got '" + std::string(fields[1]) + "'";
    } else {
      for (int i = 0; i < 2 && why.empty(); ++i) {
        const ParseResult r = csv::ParseDouble(fields[2 + i], &uv[i]);
        if (r != ParseResult::kOk) {
          why = "field " + std::to_string(3 + i) + ": expected a " +
                (r == ParseResult::kNonFinite ? "finite " : "") + "number, got '" +
                std::string(fields[2 + i]) + "'";
        }
      }
    }
    if (!why.empty()) {
      skipper->Skip(path, line_no, why, &rep.features_skipped);
      continue;
    }
    if (have_last && t_ns < last_t_ns) {
      skipper->Skip(path, line_no, StampOrder(t_ns, last_t_ns), &rep.features_skipped);
      continue;
    }
    if (!have_last || t_ns != last_t_ns) {
      have_last = true;
      last_t_ns = t_ns;
      ids_in_frame.clear();
      if (frames_from_file) {
        while (cursor < frames.size() && frames[cursor].t_ns < t_ns) ++cursor;
        current = (cursor < frames.size() && frames[cursor].t_ns == t_ns) ? &frames[cursor]
                                                                           : nullptr;
      } else {
        CameraFrame frame;
        frame.t_ns = t_ns;
        frames.push_back(std::move(frame));
        current = &frames.back();
      }
    }
    if (current == nullptr) {
      ++rep.features_unmatched;
      skipper->Skip(path, line_no,
                    "timestamp " + std::to_string(t_ns) + " is not a frame of cam0/data.csv",
                    &rep.features_skipped);
      continue;
    }
    if (!ids_in_frame.insert(id).second) {
      skipper->Skip(path, line_no,
                    "feature id " + std::to_string(id) + " repeated in frame " +
                        std::to_string(t_ns),
                    &rep.features_skipped);
      continue;
    }
    FeatureObservation obs;
    obs.feature_id = id;
    obs.uv_px = Eigen::Vector2d(uv[0], uv[1]);
    current->features.push_back(obs);
    ++rep.features_read;
  }
  if (!frames_from_file) rep.frames_read = static_cast<int64_t>(frames.size());
}

void ReadLandmarks(const std::string& path, Skipper* skipper, Dataset* out) {
  const std::string text = csv::ReadFileToString(path);
  csv::DataLines lines(text);
  std::string_view line;
  int64_t line_no = 0;
  DatasetReadReport& rep = out->report;
  std::unordered_set<int64_t> ids;
  while (lines.Next(&line, &line_no)) {
    int64_t id = 0;
    double v[3];
    int n = 0;
    const std::string why = ParseRow(line, 4, 4, &id, v, &n);
    if (!why.empty()) {
      skipper->Skip(path, line_no, why, &rep.landmarks_skipped);
      continue;
    }
    if (!ids.insert(id).second) {
      skipper->Skip(path, line_no, "landmark id " + std::to_string(id) + " repeated",
                    &rep.landmarks_skipped);
      continue;
    }
    Landmark lm;
    lm.id = id;
    lm.p_m = Eigen::Vector3d(v[0], v[1], v[2]);
    out->landmarks.push_back(lm);
  }
  rep.landmarks_read = static_cast<int64_t>(out->landmarks.size());
}

/// EuRoC ground truth: t_ns, p(3), q(w x y z) [, v(3) [, bg(3), ba(3)]] = 8, 11 or 17
/// fields; every line must have as many as the first good line.
void ReadGroundTruth(const std::string& path, Skipper* skipper, Dataset* out) {
  const std::string text = csv::ReadFileToString(path);
  csv::DataLines lines(text);
  std::string_view line;
  int64_t line_no = 0;
  DatasetReadReport& rep = out->report;
  int columns = 0;  // fixed by the first good line
  while (lines.Next(&line, &line_no)) {
    int64_t t_ns = 0;
    double v[16];
    int n = 0;
    std::string why = ParseRow(line, columns ? columns : 8, columns ? columns : 17, &t_ns, v, &n);
    if (why.empty() && columns == 0 && n != 8 && n != 11 && n != 17) {
      why = "expected 8, 11 or 17 comma-separated fields, got " + std::to_string(n);
    }
    if (why.empty()) {
      const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
      if (!(std::abs(norm - 1.0) <= 1e-3)) {
        why = "quaternion (w x y z) has norm " + std::to_string(norm) + ", expected 1";
      }
    }
    if (!why.empty()) {
      skipper->Skip(path, line_no, why, &rep.groundtruth_skipped);
      continue;
    }
    if (!out->groundtruth.empty() && t_ns <= out->groundtruth.back().t_ns) {
      skipper->Skip(path, line_no, StampOrder(t_ns, out->groundtruth.back().t_ns),
                    &rep.groundtruth_skipped);
      continue;
    }
    columns = n;
    GroundTruthSample s;
    s.t_ns = t_ns;
    s.p_G_I = Eigen::Vector3d(v[0], v[1], v[2]);
    s.q_G_I = Eigen::Quaterniond(v[3], v[4], v[5], v[6]);
    if (n >= 11) {
      s.has_velocity = true;
      s.v_G_I = Eigen::Vector3d(v[7], v[8], v[9]);
    }
    if (n >= 17) {
      s.has_biases = true;
      s.bg_rad_s = Eigen::Vector3d(v[10], v[11], v[12]);
      s.ba_mps2 = Eigen::Vector3d(v[13], v[14], v[15]);
    }
    out->groundtruth.push_back(s);
  }
  rep.groundtruth_read = static_cast<int64_t>(out->groundtruth.size());
}

std::string MavRoot(const std::string& dir) {
  const std::string mav0 = Join(dir, "mav0");
  return csv::IsDirectory(mav0) ? mav0 : dir;
}

void AppendVec(const Eigen::Ref<const Eigen::VectorXd>& v, std::string* out) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    out->push_back(',');
    csv::AppendDouble(v[i], out);
  }
}

std::string BaseName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

/// Why `d` would not read back as written ("" when it would): stamps strictly
/// increasing, feature ids unique per frame, landmark ids unique, numbers finite.
std::string WhyNotWritable(const Dataset& d) {
  auto at = [](const char* what, size_t i) {
    return std::string(what) + "[" + std::to_string(i) + "]";
  };
  for (size_t i = 0; i < d.imu.size(); ++i) {
    if (i > 0 && d.imu[i].t_ns <= d.imu[i - 1].t_ns) return at("imu", i) + ": t_ns not increasing";
    if (!d.imu[i].w_I_rad_s.allFinite() || !d.imu[i].a_I_mps2.allFinite()) {
      return at("imu", i) + ": non-finite value";
    }
  }
  for (size_t i = 0; i < d.frames.size(); ++i) {
    const CameraFrame& f = d.frames[i];
    if (i > 0 && f.t_ns <= d.frames[i - 1].t_ns) return at("frames", i) + ": t_ns not increasing";
    std::unordered_set<int64_t> ids;
    for (const FeatureObservation& o : f.features) {
      if (!ids.insert(o.feature_id).second) {
        return at("frames", i) + ": feature id " + std::to_string(o.feature_id) + " repeated";
      }
      if (!o.uv_px.allFinite()) return at("frames", i) + ": non-finite feature";
    }
  }
  for (size_t i = 0; i < d.groundtruth.size(); ++i) {
    const GroundTruthSample& g = d.groundtruth[i];
    if (i > 0 && g.t_ns <= d.groundtruth[i - 1].t_ns) {
      return at("groundtruth", i) + ": t_ns not increasing";
    }
    if (!g.p_G_I.allFinite() || !g.q_G_I.coeffs().allFinite() || !g.v_G_I.allFinite() ||
        !g.bg_rad_s.allFinite() || !g.ba_mps2.allFinite()) {
      return at("groundtruth", i) + ": non-finite value";
    }
    if (!(std::abs(g.q_G_I.norm() - 1.0) <= 1e-3)) {
      return at("groundtruth", i) + ": quaternion not unit";
    }
  }
  std::unordered_set<int64_t> ids;
  for (size_t i = 0; i < d.landmarks.size(); ++i) {
    if (!ids.insert(d.landmarks[i].id).second) return at("landmarks", i) + ": id repeated";
    if (!d.landmarks[i].p_m.allFinite()) return at("landmarks", i) + ": non-finite value";
  }
  return "";
}

}  // namespace

std::string DatasetReadOptions::validate() const {
  if (camera.empty()) return "camera folder name must not be empty";
  if (imu.empty()) return "imu folder name must not be empty";
  if (camera.find('/') != std::string::npos || imu.find('/') != std::string::npos) {
    return "camera and imu must be folder names under mav0, without '/'";
  }
  if (max_messages < 0) return "max_messages must be >= 0 (got " + std::to_string(max_messages) + ")";
  return "";
}

Dataset ReadDataset(const std::string& dir, const DatasetReadOptions& options) {
  if (!csv::IsDirectory(dir)) throw InputError(dir + ": dataset folder does not exist");
  const std::string why = options.validate();
  if (!why.empty()) throw InputError(dir + ": DatasetReadOptions: " + why);
  Dataset out;
  out.root = dir;
  Skipper skipper(&out.report, options.max_messages);
  const std::string mav = MavRoot(dir);

  const std::string imu_path = Join(mav, options.imu + "/data.csv");
  if (!csv::IsRegularFile(imu_path)) {
    throw InputError(imu_path + ": IMU file is missing (expected the EuRoC layout " + dir +
                     "/mav0/" + options.imu + "/data.csv, or " + options.imu +
                     "/data.csv when " + dir + " is the mav0 folder itself)");
  }
  const std::string cam_dir = Join(mav, options.camera);
  const std::string frames_path = Join(cam_dir, "data.csv");
  const std::string features_path = Join(cam_dir, "features.csv");
  const bool have_frames = csv::IsRegularFile(frames_path);
  const bool have_features = csv::IsRegularFile(features_path);
  if (!have_frames && !have_features) {
    throw InputError(cam_dir + ": neither data.csv nor features.csv exists");
  }

  ReadImu(imu_path, &skipper, &out);
  if (have_frames) ReadFrames(frames_path, Join(cam_dir, "data"), &skipper, &out);
  if (have_features && options.read_features) {
    out.has_features = true;
    ReadFeatures(features_path, have_frames, &skipper, &out);
  }
  const std::string gt_path = Join(mav, "state_groundtruth_estimate0/data.csv");
  if (options.read_groundtruth && csv::IsRegularFile(gt_path)) {
    ReadGroundTruth(gt_path, &skipper, &out);
  }
  const std::string lm_path = Join(dir, "landmarks.csv");
  if (options.read_landmarks && csv::IsRegularFile(lm_path)) {
    ReadLandmarks(lm_path, &skipper, &out);
  }
  return out;
}

std::vector<Landmark> ReadLandmarksCsv(const std::string& path) {
  if (!csv::IsRegularFile(path)) throw InputError(path + ": landmarks file does not exist");
  Dataset d;
  Skipper skipper(&d.report, 1);
  ReadLandmarks(path, &skipper, &d);
  if (!d.report.messages.empty()) throw InputError(d.report.messages.front());
  return d.landmarks;
}

void WriteDataset(const std::string& dir, const Dataset& dataset) {
  const std::string why = WhyNotWritable(dataset);
  if (!why.empty()) throw InputError(dir + ": WriteDataset: " + why + " (would not read back)");
  const std::string mav = Join(dir, "mav0");
  csv::MakeDirectories(Join(mav, "imu0"));
  csv::MakeDirectories(Join(mav, "cam0"));

  std::string text;
  text.reserve(dataset.imu.size() * 120 + 256);
  text +=
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
      "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  for (const ImuSample& s : dataset.imu) {
    csv::AppendInt64(s.t_ns, &text);
    AppendVec(s.w_I_rad_s, &text);
    AppendVec(s.a_I_mps2, &text);
    text.push_back('\n');
  }
  csv::WriteStringToFile(Join(mav, "imu0/data.csv"), text);

  text.clear();
  text += "#timestamp [ns],filename\n";
  bool any_features = false;
  for (const CameraFrame& f : dataset.frames) {
    csv::AppendInt64(f.t_ns, &text);
    text.push_back(',');
    if (f.image_path.empty()) {
      csv::AppendInt64(f.t_ns, &text);
      text += ".png";
    } else {
      text += BaseName(f.image_path);
    }
    text.push_back('\n');
    any_features = any_features || !f.features.empty();
  }
  csv::WriteStringToFile(Join(mav, "cam0/data.csv"), text);

  if (any_features) {
    text.clear();
    text += "#timestamp [ns],feature_id,u [px],v [px]\n";
    for (const CameraFrame& f : dataset.frames) {
      for (const FeatureObservation& o : f.features) {
        csv::AppendInt64(f.t_ns, &text);
        text.push_back(',');
        csv::AppendInt64(o.feature_id, &text);
        AppendVec(o.uv_px, &text);
        text.push_back('\n');
      }
    }
    csv::WriteStringToFile(Join(mav, "cam0/features.csv"), text);
  }

  if (!dataset.groundtruth.empty()) {
    bool all_v = true, all_b = true;
    for (const GroundTruthSample& s : dataset.groundtruth) {
      all_v = all_v && s.has_velocity;
      all_b = all_b && s.has_biases;
    }
    all_b = all_b && all_v;
    csv::MakeDirectories(Join(mav, "state_groundtruth_estimate0"));
    text.clear();
    text += "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
            "q_RS_y [], q_RS_z []";
    if (all_v) text += ", v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1]";
    if (all_b) {
      text += ", b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
              "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]";
    }
    text.push_back('\n');
    for (const GroundTruthSample& s : dataset.groundtruth) {
      csv::AppendInt64(s.t_ns, &text);
      AppendVec(s.p_G_I, &text);
      const Eigen::Vector4d q_wxyz(s.q_G_I.w(), s.q_G_I.x(), s.q_G_I.y(), s.q_G_I.z());
      AppendVec(q_wxyz, &text);
      if (all_v) AppendVec(s.v_G_I, &text);
      if (all_b) {
        AppendVec(s.bg_rad_s, &text);
        AppendVec(s.ba_mps2, &text);
      }
      text.push_back('\n');
    }
    csv::WriteStringToFile(Join(mav, "state_groundtruth_estimate0/data.csv"), text);
  }

  if (!dataset.landmarks.empty()) {
    text.clear();
    text += "#id,x [m],y [m],z [m]\n";
    for (const Landmark& lm : dataset.landmarks) {
      csv::AppendInt64(lm.id, &text);
      AppendVec(lm.p_m, &text);
      text.push_back('\n');
    }
    csv::WriteStringToFile(Join(dir, "landmarks.csv"), text);
  }
}

void ShiftCameraStamps(Dataset* dataset, double shift_s) {
  const int64_t shift_ns = SecondsToNs(shift_s);
  for (CameraFrame& f : dataset->frames) f.t_ns += shift_ns;
}

GroundTruthSample GroundTruthInitSample(const Dataset& dataset, double td_s,
                                        const std::string& source) {
  GroundTruthSample gt0;
  for (const CameraFrame& f : dataset.frames) {
    if (InterpolateGroundTruth(dataset.groundtruth, f.t_ns + SecondsToNs(td_s), &gt0)) return gt0;
  }
  throw InputError(source + ": --init groundtruth needs ground truth at the IMU time of a frame (" +
                   std::to_string(dataset.frames.size()) + " frames, " +
                   std::to_string(dataset.groundtruth.size()) + " ground-truth samples)");
}

bool InterpolateGroundTruth(const std::vector<GroundTruthSample>& gt, int64_t t_ns,
                            GroundTruthSample* out) {
  if (gt.empty() || t_ns < gt.front().t_ns || t_ns > gt.back().t_ns) return false;
  auto it = std::lower_bound(gt.begin(), gt.end(), t_ns,
                             [](const GroundTruthSample& s, int64_t t) { return s.t_ns < t; });
  if (it->t_ns == t_ns) {
    *out = *it;
    return true;
  }
  const GroundTruthSample& b = *it;
  const GroundTruthSample& a = *(it - 1);
  const double u = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  GroundTruthSample s = a;
  s.t_ns = t_ns;
  s.p_G_I = (1 - u) * a.p_G_I + u * b.p_G_I;
  s.q_G_I = a.q_G_I.slerp(u, b.q_G_I).normalized();
  s.has_velocity = a.has_velocity && b.has_velocity;
  s.v_G_I = (1 - u) * a.v_G_I + u * b.v_G_I;
  s.has_biases = a.has_biases && b.has_biases;
  s.bg_rad_s = (1 - u) * a.bg_rad_s + u * b.bg_rad_s;
  s.ba_mps2 = (1 - u) * a.ba_mps2 + u * b.ba_mps2;
  *out = s;
  return true;
}

}  // namespace tdvio
