// A dataset in memory: the IMU samples, camera frames (with their observations), known
// landmarks and ground truth of one recording, as the readers of tdvio/io/dataset.h and
// the simulator produce it, and what a reader skipped.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tdvio/core/types.h"

namespace tdvio {

/// What the reader skipped, and why (each message names file and line).
struct DatasetReadReport {
  int64_t imu_read = 0, imu_skipped = 0;
  int64_t frames_read = 0, frames_skipped = 0;
  int64_t features_read = 0, features_skipped = 0;
  /// Of features_skipped: stamps not in cam0/data.csv (when that file exists).
  int64_t features_unmatched = 0;
  int64_t landmarks_read = 0, landmarks_skipped = 0;
  int64_t groundtruth_read = 0, groundtruth_skipped = 0;
  std::vector<std::string> messages;  ///< one per skipped line (capped, see max_messages)
  int64_t messages_dropped = 0;       ///< messages beyond the cap (still counted above)

  int64_t total_skipped() const {
    return imu_skipped + frames_skipped + features_skipped + landmarks_skipped +
           groundtruth_skipped;
  }
  /// One line: what was read and skipped per file kind.
  std::string summary() const;
};

struct Dataset {
  std::string root;                        ///< the dataset folder
  std::vector<ImuSample> imu;              ///< strictly increasing t_ns
  std::vector<CameraFrame> frames;         ///< strictly increasing t_ns; features attached
  std::vector<Landmark> landmarks;         ///< map-mode landmarks (G or B frame)
  std::vector<GroundTruthSample> groundtruth;  ///< strictly increasing t_ns; q as read
  bool has_features = false;               ///< features.csv was present
  bool has_images = false;                 ///< at least one frame's PNG exists
  DatasetReadReport report;
};

}  // namespace tdvio
