#include "pipeline/progress.h"

#include <sstream>

#include <gtest/gtest.h>

namespace tdvio {
namespace {

TEST(ProgressReporter, PlainLinesWhenNotATerminal) {
  std::ostringstream os;
  ProgressReporter p(&os, 10, 1.0, /*is_terminal=*/false, /*plain_period_s=*/0.0);
  p.Update(5);
  p.Finish("done");
  const std::string s = os.str();
  EXPECT_EQ(s.find('\r'), std::string::npos);
  EXPECT_NE(s.find("50.0%"), std::string::npos) << s;
  EXPECT_NE(s.find("100.0%"), std::string::npos) << s;
  EXPECT_NE(s.find("done"), std::string::npos) << s;
}

TEST(ProgressReporter, BarOnATerminal) {
  std::ostringstream os;
  ProgressReporter p(&os, 4, 1.0, /*is_terminal=*/true);
  p.Update(1);
  EXPECT_NE(os.str().find("\r["), std::string::npos);
  EXPECT_NE(os.str().find("ETA"), std::string::npos);
}

}  // namespace
}  // namespace tdvio
