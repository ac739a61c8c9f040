#include "tdvio/io/tum.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "io/csv.h"

namespace tdvio {

bool ParseSecondsToNs(std::string_view s, int64_t* t_ns) {
  if (s.empty()) return false;
  if (s.find_first_of("eE") != std::string_view::npos) {
    double v = 0.0;
    if (csv::ParseDouble(s, &v) != csv::ParseResult::kOk) return false;
    if (!(std::abs(v) < 9.2e9)) return false;
    *t_ns = static_cast<int64_t>(std::llround(v * 1e9));
    return true;
  }
  size_t i = 0;
  bool neg = false;
  if (s[i] == '+' || s[i] == '-') {
    neg = s[i] == '-';
    ++i;
  }
  int64_t whole = 0;
  int n_whole = 0;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
    if (whole > (std::numeric_limits<int64_t>::max() / kNsPerS) / 10) return false;  // overflow
    whole = whole * 10 + (s[i] - '0');
    ++i;
    ++n_whole;
  }
  int64_t frac = 0;
  int n_frac = 0;
  bool round_up = false;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) {
      if (n_frac < 9) {
        frac = frac * 10 + (s[i] - '0');
      } else if (n_frac == 9) {
        round_up = s[i] >= '5';
      }
      ++n_frac;
      ++i;
    }
  }
  if (i != s.size() || (n_whole == 0 && n_frac == 0)) return false;
  for (int k = std::min(n_frac, 9); k < 9; ++k) frac *= 10;
  int64_t ns = whole * kNsPerS + frac + (round_up ? 1 : 0);
  *t_ns = neg ? -ns : ns;
  return true;
}

std::string FormatNsAsSeconds(int64_t t_ns) {
  std::string out;
  // Magnitude via unsigned arithmetic (safe for INT64_MIN).
  uint64_t mag = t_ns < 0 ? static_cast<uint64_t>(-(t_ns + 1)) + 1u : static_cast<uint64_t>(t_ns);
  if (t_ns < 0) out += '-';
  out += std::to_string(mag / 1000000000u);
  std::string frac = std::to_string(mag % 1000000000u);
  out += '.';
  out += std::string(9 - frac.size(), '0') + frac;
  return out;
}

namespace {

int SplitWhitespace(std::string_view line, std::string_view* fields, int max_fields) {
  int n = 0;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i >= line.size()) break;
    size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (n == max_fields) return max_fields + 1;
    fields[n++] = line.substr(i, j - i);
    i = j;
  }
  return n;
}

}  // namespace

Trajectory ParseTumTrajectory(std::string_view text, const std::string& source) {
  Trajectory out;
  csv::DataLines lines(text);
  std::string_view line;
  int64_t line_no = 0;
  static const char* kNames[8] = {"t_s", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  while (lines.Next(&line, &line_no)) {
    const std::string where = source + ":" + std::to_string(line_no) + ": ";
    std::string_view f[8];
    const int n = SplitWhitespace(line, f, 8);
    if (n != 8) {
      throw InputError(where + "expected 8 fields 't_s tx ty tz qx qy qz qw', got " +
                       (n > 8 ? std::string("more than 8") : std::to_string(n)));
    }
    StampedPose p;
    if (!ParseSecondsToNs(f[0], &p.t_ns)) {
      throw InputError(where + "t_s: expected a time in seconds, got '" + std::string(f[0]) + "'");
    }
    double v[7];
    for (int k = 0; k < 7; ++k) {
      const csv::ParseResult r = csv::ParseDouble(f[k + 1], &v[k]);
      if (r != csv::ParseResult::kOk) {
        throw InputError(where + kNames[k + 1] + ": expected a finite number, got '" +
                         std::string(f[k + 1]) + "'");
      }
    }
    p.p_G_I = Eigen::Vector3d(v[0], v[1], v[2]);
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    const double norm = q.norm();
    if (!(std::abs(norm - 1.0) <= 1e-3)) {
      throw InputError(where + "quaternion (qx qy qz qw) must have unit norm (within 1e-3), got norm " +
                       std::to_string(norm));
    }
    p.q_G_I = q.normalized();
    if (!out.empty() && p.t_ns <= out.back().t_ns) {
      throw InputError(where + "timestamps must increase strictly (" + std::string(f[0]) +
                       " s after " + FormatNsAsSeconds(out.back().t_ns) + " s)");
    }
    out.push_back(p);
  }
  return out;
}

Trajectory ReadTumTrajectory(const std::string& path) {
  return ParseTumTrajectory(csv::ReadFileToString(path), path);
}

std::string FormatTumTrajectory(const Trajectory& trajectory) {
  std::string out = "# timestamp(s) tx ty tz qx qy qz qw\n";
  out.reserve(out.size() + trajectory.size() * 120);
  for (const StampedPose& p : trajectory) {
    out += FormatNsAsSeconds(p.t_ns);
    const double v[7] = {p.p_G_I.x(), p.p_G_I.y(), p.p_G_I.z(), p.q_G_I.x(),
                         p.q_G_I.y(), p.q_G_I.z(), p.q_G_I.w()};
    for (double x : v) {
      out += ' ';
      csv::AppendDouble(x, &out);
    }
    out += '\n';
  }
  return out;
}

void WriteTumTrajectory(const std::string& path, const Trajectory& trajectory) {
  csv::WriteStringToFile(path, FormatTumTrajectory(trajectory));
}

}  // namespace tdvio
