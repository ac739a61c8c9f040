// TUM trajectory files (readable by evo): one pose per line,
//   t_s tx ty tz qx qy qz qw
// whitespace-separated, '#' starts a comment line, blank lines ignored. The pose is
// p_G_I / q_G_I (Hamilton, I -> G). Timestamps are read exactly to the nanosecond from
// their decimal text (no double rounding: 1403715274.302140000 s stays ...302140000 ns).
#pragma once

#include <string>
#include <string_view>

#include "tdvio/core/stamped_pose.h"

namespace tdvio {

/// Parses TUM text. `source` names the input in messages ("<source>:<line>: ..."). Throws
/// InputError for a line without exactly 8 numbers, a non-finite value, a quaternion whose
/// norm is not within 1e-3 of 1 (others are normalised), or a timestamp not strictly
/// greater than the previous one.
Trajectory ParseTumTrajectory(std::string_view text, const std::string& source);

/// Reads a TUM file (InputError naming the path when it cannot be opened or parsed).
Trajectory ReadTumTrajectory(const std::string& path);

/// TUM text: a '# timestamp(s) tx ty tz qx qy qz qw' header, the time in seconds with 9
/// decimals (exact), the rest in shortest round-trip form.
std::string FormatTumTrajectory(const Trajectory& trajectory);

/// Writes FormatTumTrajectory to path (InputError naming the path when it cannot).
void WriteTumTrajectory(const std::string& path, const Trajectory& trajectory);

/// Decimal seconds text ("1403715274.30214", "-0.5", "12") -> ns, exact up to 9 decimals,
/// rounded half away from zero beyond; exponent forms ("1.4e9") go through double.
/// False when the text is not a number.
bool ParseSecondsToNs(std::string_view text, int64_t* t_ns);

/// ns -> "<s>.<9 digits>" (e.g. -1500000000 -> "-1.500000000").
std::string FormatNsAsSeconds(int64_t t_ns);

}  // namespace tdvio
