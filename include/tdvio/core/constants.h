// Mathematical constants, written once.
#pragma once

namespace tdvio {

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace tdvio
