#include "tdvio/core/dataset.h"

namespace tdvio {

std::string DatasetReadReport::summary() const {
  auto part = [](const char* what, int64_t read, int64_t skipped) {
    return std::string(what) + " " + std::to_string(read) + " read, " +
           std::to_string(skipped) + " skipped";
  };
  std::string s = part("imu", imu_read, imu_skipped) + "; " +
                  part("frames", frames_read, frames_skipped) + "; " +
                  part("features", features_read, features_skipped);
  if (features_unmatched > 0) {
    s += " (" + std::to_string(features_unmatched) + " of frames not in cam0/data.csv)";
  }
  s += "; " + part("landmarks", landmarks_read, landmarks_skipped) + "; " +
       part("groundtruth", groundtruth_read, groundtruth_skipped);
  return s;
}

}  // namespace tdvio
