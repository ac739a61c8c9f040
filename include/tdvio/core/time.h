// Time conventions of tdvio (see docs/CONVENTIONS.md):
//  - int64_t nanoseconds at every interface and in every file (`t_ns`);
//  - double seconds only inside the math, relative to a reference epoch (`t_s`);
//  - the camera-IMU offset td: an image stamped t_cam_ns was taken at IMU time
//    t_cam_ns + td (Li & Mourikis' t_d, Kalibr's timeshift_cam_imu, OpenVINS' calib_camimu_dt).
#pragma once

#include <cmath>
#include <cstdint>

namespace tdvio {

constexpr int64_t kNsPerS = 1000000000;

/// Seconds (double) -> nanoseconds (int64), rounded to the nearest nanosecond.
inline int64_t SecondsToNs(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e9)); }

/// Nanoseconds -> seconds as a double (use only relative to an epoch for precision).
inline double NsToSeconds(int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }

/// Difference of two stamps in seconds, exact in int64 before conversion.
inline double DtSeconds(int64_t t1_ns, int64_t t0_ns) { return NsToSeconds(t1_ns - t0_ns); }

}  // namespace tdvio
