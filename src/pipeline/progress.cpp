#include "pipeline/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace tdvio {

ProgressReporter::ProgressReporter(std::ostream* os, int64_t total, double data_span_s,
                                   bool is_terminal, double plain_period_s)
    : os_(os),
      total_(std::max<int64_t>(total, 1)),
      data_span_s_(data_span_s),
      is_terminal_(is_terminal),
      plain_period_s_(plain_period_s),
      start_(std::chrono::steady_clock::now()) {}

bool ProgressReporter::IsTerminal(int fd) { return isatty(fd) == 1; }

double ProgressReporter::ElapsedS() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

std::string ProgressReporter::Line(int64_t done, const std::string& status) const {
  const double elapsed = ElapsedS();
  const double frac = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 ? (total_ - done) / rate : 0.0;
  const double rt_factor = elapsed > 0 ? frac * data_span_s_ / elapsed : 0.0;
  char buf[256];
  if (is_terminal_) {
    const int width = 30;
    const int filled = static_cast<int>(frac * width);
    std::string bar(filled, '#');
    bar.resize(width, '.');
    std::snprintf(buf, sizeof(buf), "\r[%s] %5.1f%% %lld/%lld  %.0f/s  %.1fx RT  ETA %.0fs ",
                  bar.c_str(), 100 * frac, static_cast<long long>(done),
                  static_cast<long long>(total_), rate, rt_factor, eta);
  } else {
    std::snprintf(buf, sizeof(buf), "[progress] %5.1f%% %lld/%lld  %.0f/s  %.1fx RT  ETA %.0fs",
                  100 * frac, static_cast<long long>(done), static_cast<long long>(total_), rate,
                  rt_factor, eta);
  }
  return std::string(buf) + status;
}

void ProgressReporter::Update(int64_t done, const std::string& status) {
  const double now = ElapsedS();
  const double period = is_terminal_ ? 0.2 : plain_period_s_;
  if (now - last_print_s_ < period) return;
  last_print_s_ = now;
  *os_ << Line(done, status);
  if (!is_terminal_) *os_ << "\n";
  os_->flush();
}

void ProgressReporter::Finish(const std::string& status) {
  *os_ << Line(total_, status) << "\n";
  os_->flush();
}

}  // namespace tdvio
