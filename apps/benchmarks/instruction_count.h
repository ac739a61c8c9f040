// Instructions per benchmark, for hosts without hardware counters (this one: `perf stat -e
// instructions` says "not supported") and whose speed per CPU second drifts: the
// instructions a detection executes do not drift. Under callgrind, one InstructionSection
// per benchmark turns instrumentation on for its timed loop and writes the counts to a
// dump of its own, named after the benchmark (callgrind.out.<pid>.<n>, "Dump reason:"):
//
//   valgrind --tool=callgrind --instr-atstart=no \
//     --toggle-collect='tdvio::AprilGridDetector::Track(cv::Mat const&, tdvio::AprilGridTrack*) const' \
//     --toggle-collect='tdvio::AprilGridDetector::Detect(cv::Mat const&) const' \
//     build/tdvio_bench_frontend --benchmark_filter=Variants --benchmark_min_time=0.001
//
// (Track, the stateful path of the tracked benchmarks, and Detect, the single images; neither
// calls the other, so the two toggles never nest.)
//
// (then callgrind_annotate per dump; Ir / frames = instructions per frame). Outside
// valgrind, or without the valgrind headers, the macros do nothing.
#pragma once

#include <string>
#include <utility>

#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define TDVIO_HAVE_CALLGRIND 1
#endif
#endif

namespace tdvio_bench {

class InstructionSection {
 public:
  explicit InstructionSection(std::string name) : name_(std::move(name)) {
#ifdef TDVIO_HAVE_CALLGRIND
    CALLGRIND_ZERO_STATS;
    CALLGRIND_START_INSTRUMENTATION;
#endif
  }
  ~InstructionSection() {
#ifdef TDVIO_HAVE_CALLGRIND
    CALLGRIND_STOP_INSTRUMENTATION;
    CALLGRIND_DUMP_STATS_AT(name_.c_str());
#endif
  }
  InstructionSection(const InstructionSection&) = delete;
  InstructionSection& operator=(const InstructionSection&) = delete;

 private:
  std::string name_;
};

}  // namespace tdvio_bench
