#include "io/encoder_csv.h"

#include <string_view>

#include "tdvio/core/error.h"
#include "io/csv.h"

namespace tdvio {

std::vector<EncoderSample> ReadEncoderCsv(const std::string& path, int angles) {
  if (angles != 1 && angles != 2) throw InputError(path + ": encoder files have 1 or 2 angles");
  const std::string text = csv::ReadFileToString(path);
  csv::DataLines lines(text);
  std::string_view line;
  int64_t number = 0;
  std::vector<EncoderSample> out;
  const char* columns = angles == 1 ? "t_ns,yaw_rad" : "t_ns,pan_rad,tilt_rad";
  while (lines.Next(&line, &number)) {
    std::string_view f[3];
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (csv::SplitFields(line, ',', f, angles + 1) != angles + 1) {
      throw InputError(where + "expected " + std::to_string(angles + 1) + " fields (" + columns + ")");
    }
    EncoderSample s;
    if (csv::ParseInt64(f[0], &s.t_ns) != csv::ParseResult::kOk) {
      throw InputError(where + "t_ns is not an integer");
    }
    for (int k = 0; k < angles; ++k) {
      const csv::ParseResult r = csv::ParseDouble(f[k + 1], &s.angles_rad(k));
      if (r != csv::ParseResult::kOk) {
        throw InputError(where + (r == csv::ParseResult::kNonFinite ? "non-finite angle"
                                                                    : "malformed angle"));
      }
    }
    if (!out.empty() && s.t_ns <= out.back().t_ns) {
      throw InputError(where + "t_ns " + std::to_string(s.t_ns) + " is not after the previous " +
                       std::to_string(out.back().t_ns));
    }
    out.push_back(s);
  }
  return out;
}

void WriteEncoderCsv(const std::string& path, const std::vector<EncoderSample>& samples,
                     int angles) {
  if (angles != 1 && angles != 2) throw InputError(path + ": encoder files have 1 or 2 angles");
  std::string text = angles == 1 ? "#t_ns,yaw_rad\n" : "#t_ns,pan_rad,tilt_rad\n";
  for (const EncoderSample& s : samples) {
    csv::AppendInt64(s.t_ns, &text);
    for (int k = 0; k < angles; ++k) {
      text += ',';
      csv::AppendDouble(s.angles_rad(k), &text);
    }
    text += '\n';
  }
  csv::WriteStringToFile(path, text);
}

}  // namespace tdvio
