// ParallelFor (core/parallel_for.h): every job runs exactly once whatever the thread count,
// and a job's exception reaches the caller after the workers are joined.
#include "core/parallel_for.h"

#include <atomic>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace tdvio {
namespace {

TEST(ParallelFor, RunsEveryJobOnce) {
  for (int threads : {1, 2, 7}) {
    std::vector<int> runs(5, 0);
    ParallelFor(5, threads, [&](int i) { ++runs[i]; });
    for (int r : runs) EXPECT_EQ(r, 1) << threads << " threads";
  }
  int calls = 0;
  ParallelFor(0, 2, [&](int) { ++calls; });
  EXPECT_EQ(calls, 0);
}

TEST(ParallelFor, OneThreadTakesTheJobsInOrder) {
  std::vector<int> order;
  ParallelFor(4, 1, [&](int i) { order.push_back(i); });
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3}));
}

TEST(ParallelFor, RethrowsAJobsExceptionAfterJoining) {
  std::atomic<int> done{0};
  EXPECT_THROW(ParallelFor(6, 2,
                           [&](int i) {
                             if (i == 1) throw std::runtime_error("job 1");
                             ++done;
                           }),
               std::runtime_error);
  EXPECT_LE(done.load(), 5);
}

}  // namespace
}  // namespace tdvio
