// Progress report for long replays: a one-line bar with rate and ETA on a terminal, plain
// periodic lines otherwise (logs, CI). Writes to the stream it is given; no globals.
#pragma once

#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>

namespace tdvio {

class ProgressReporter {
 public:
  /// `total` items (e.g. frames), `data_span_s` seconds of data they cover (for the
  /// real-time factor). `is_terminal` chooses the bar or plain lines.
  ProgressReporter(std::ostream* os, int64_t total, double data_span_s, bool is_terminal,
                   double plain_period_s = 5.0);

  /// Reports `done` items processed; cheap to call every item (rate-limited output).
  void Update(int64_t done, const std::string& status = "");
  /// Final line.
  void Finish(const std::string& status = "");

  /// True if file descriptor `fd` is a terminal.
  static bool IsTerminal(int fd);

 private:
  std::string Line(int64_t done, const std::string& status) const;
  double ElapsedS() const;

  std::ostream* os_;
  int64_t total_;
  double data_span_s_;
  bool is_terminal_;
  double plain_period_s_;
  std::chrono::steady_clock::time_point start_;
  double last_print_s_ = -1e9;
};

}  // namespace tdvio
