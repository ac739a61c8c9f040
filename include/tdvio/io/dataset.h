// Reader and writer of the dataset layout of docs/DESIGN.md (EuRoC ASL folders):
//   DIR/mav0/imu0/data.csv                      t_ns, w_xyz [rad/s], a_xyz [m/s^2]
//   DIR/mav0/cam0/data.csv (+ data/*.png)       t_ns, filename
//   DIR/mav0/cam0/features.csv                  t_ns, feature_id, u_px, v_px  (optional)
//   DIR/mav0/state_groundtruth_estimate0/data.csv  t_ns, p, q(w x y z) [, v, bg, ba] (optional)
//   DIR/landmarks.csv                           id, x, y, z   (optional; G or B frame)
// Lines starting with '#' and blank lines are passed over. Bad lines (malformed, NaN/inf,
// non-monotonic or duplicate stamps, a feature id repeated in one frame, a repeated
// landmark id, a ground-truth quaternion whose norm is off by more than 1e-3) are skipped
// and counted, with "file:line: reason" in the report; a missing required file throws
// tdvio::InputError. features.csv must be sorted by t_ns (non-decreasing); a feature whose
// t_ns is not in cam0/data.csv is skipped and counted (features_unmatched), and when
// cam0/data.csv is absent the frames are made from the stamps of features.csv.
// Numbers are kept as read (quaternions are not re-normalised), so that
// ReadDataset(WriteDataset(x)) == x bit-exactly.
// DIR may also be the mav0 folder itself.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tdvio/core/dataset.h"
#include "tdvio/core/types.h"

namespace tdvio {

struct DatasetReadOptions {
  std::string camera = "cam0";
  std::string imu = "imu0";
  bool read_features = true;     ///< read cam0/features.csv when present
  bool read_groundtruth = true;  ///< read state_groundtruth_estimate0 when present
  bool read_landmarks = true;    ///< read DIR/landmarks.csv when present
  int max_messages = 200;         ///< skip messages kept in the report (>= 0)

  /// "" when valid, else the reason.
  std::string validate() const;
};

/// Reads a dataset folder. Throws InputError when the options are invalid, when DIR or
/// mav0/imu0/data.csv is missing, or when neither cam0/data.csv nor cam0/features.csv
/// exists.
Dataset ReadDataset(const std::string& dir, const DatasetReadOptions& options = {});

/// Reads a landmarks.csv (`id,x,y,z`, as in a dataset folder) on its own. Throws InputError
/// when the file is missing, names the first bad line (malformed, repeated id) if any.
std::vector<Landmark> ReadLandmarksCsv(const std::string& path);

/// Writes (under DIR/mav0) imu0/data.csv, cam0/data.csv, cam0/features.csv (if any features),
/// state_groundtruth_estimate0/data.csv (if any) and landmarks.csv (if any). Creates
/// folders. cam0/data.csv names the image of each frame by the file name of image_path, or
/// "<t_ns>.png" when it is empty (images are not copied). Ground truth gets the columns
/// every sample has (8: pose; 11: + velocity; 17: + velocity and biases). Numbers are
/// printed in their shortest exact form. Throws InputError, before writing anything, when
/// the data would not read back as written (stamps not strictly increasing, repeated
/// feature id in a frame or landmark id, non-finite number, ground-truth quaternion not
/// unit within 1e-3), and when a file cannot be written.
void WriteDataset(const std::string& dir, const Dataset& dataset);

/// Adds shift_s to every camera stamp (features keep their frames): the injection test of
/// an offset. With t_imu = t_cam + td, the estimated td must move by -shift_s.
void ShiftCameraStamps(Dataset* dataset, double shift_s);

/// The ground-truth sample at time t_ns (linear in p and v, slerp in q, biases linear);
/// false when t_ns is outside the ground truth.
bool InterpolateGroundTruth(const std::vector<GroundTruthSample>& gt, int64_t t_ns,
                            GroundTruthSample* out);

/// The ground truth a ground-truth initialisation starts from: at the IMU time t_cam + td_s
/// of the first frame the ground truth covers (with td_s < 0 the first frames' IMU times may
/// precede it; the filter then starts at that frame). Throws InputError naming `source` when
/// no frame is covered.
GroundTruthSample GroundTruthInitSample(const Dataset& dataset, double td_s,
                                        const std::string& source);

}  // namespace tdvio
