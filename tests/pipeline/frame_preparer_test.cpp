#include "pipeline/frame_preparer.h"

#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"

namespace tdvio {
namespace {

std::vector<CameraFrame> Frames(int n) {
  std::vector<CameraFrame> frames(n);
  for (int i = 0; i < n; ++i) frames[i].t_ns = 1000 + 10 * i;
  return frames;
}

// Adds one feature whose id is the frame's stamp; refuses every fifth frame.
bool Prepare(CameraFrame* f, std::string* why) {
  if ((f->t_ns / 10) % 5 == 0) {
    *why = "refused " + std::to_string(f->t_ns);
    return false;
  }
  FeatureObservation o;
  o.feature_id = f->t_ns;
  f->features.push_back(o);
  return true;
}

TEST(FramePreparer, GivesTheSequentialResultsInOrderFromAnotherThread) {
  const std::vector<CameraFrame> frames = Frames(50);
  std::thread::id prepared_on;
  FramePreparer ahead(frames, frames.size(),
                      [&](CameraFrame* f, std::string* why) {
                        prepared_on = std::this_thread::get_id();
                        return Prepare(f, why);
                      },
                      3);
  for (const CameraFrame& in : frames) {
    CameraFrame expected = in;
    std::string why_expected;
    const bool ok_expected = Prepare(&expected, &why_expected);
    const PreparedFrame p = ahead.Next();
    ASSERT_EQ(p.frame.t_ns, in.t_ns);
    EXPECT_EQ(p.ok, ok_expected);
    EXPECT_EQ(p.why, why_expected);
    ASSERT_EQ(p.frame.features.size(), expected.features.size());
    if (p.ok) EXPECT_EQ(p.frame.features[0].feature_id, in.t_ns);
  }
  EXPECT_NE(prepared_on, std::this_thread::get_id());
  EXPECT_THROW(ahead.Next(), FilterError);  // beyond count
}

TEST(FramePreparer, RethrowsAPreparationErrorAtItsFrame) {
  const std::vector<CameraFrame> frames = Frames(10);
  FramePreparer ahead(frames, frames.size(),
                      [](CameraFrame* f, std::string*) {
                        if (f->t_ns == 1040) throw std::runtime_error("bad frame 1040");
                        return true;
                      },
                      2);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ahead.Next().ok);
  try {
    ahead.Next();
    ADD_FAILURE() << "expected the preparation's exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "bad frame 1040");
  }
  EXPECT_THROW(ahead.Next(), FilterError);  // nothing was prepared after the error
}

TEST(FramePreparer, StopsCleanlyWhenTheConsumerStopsEarly) {
  const std::vector<CameraFrame> frames = Frames(1000);
  int calls = 0;
  {
    FramePreparer ahead(frames, 600, [&](CameraFrame*, std::string*) { return ++calls > 0; }, 2);
    EXPECT_TRUE(ahead.Next().ok);
    EXPECT_TRUE(ahead.Next().ok);
  }  // joins here: the worker is blocked on a full queue and must wake up
  EXPECT_GE(calls, 2);
  EXPECT_LE(calls, 2 + 2 + 1);  // taken + queue capacity + one in hand
}

}  // namespace
}  // namespace tdvio
