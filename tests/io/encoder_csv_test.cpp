// The encoder CSV reader (io/encoder_csv.h): every kind of bad line is an InputError that
// names the file and the line.
#include "io/encoder_csv.h"

#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "io/temp_dir.h"

namespace tdvio {
namespace {

// The message of the InputError that reading `text` as a file with `angles` columns throws.
std::string ErrorOf(const testing::TempDir& tmp, const std::string& name, const std::string& text,
                    int angles) {
  const std::string path = tmp.Write(name, text);
  try {
    ReadEncoderCsv(path, angles);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(EncoderCsv, HeaderAndBlankLinesArePassedOver) {
  testing::TempDir tmp;
  const std::string path =
      tmp.Write("pt.csv", "#t_ns,pan_rad,tilt_rad\n\n100, 0.5 ,-0.25\n# a comment\n200,0.75,1e-3\n");
  const std::vector<EncoderSample> s = ReadEncoderCsv(path, 2);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].t_ns, 100);
  EXPECT_EQ(s[0].angles_rad, Eigen::Vector2d(0.5, -0.25));
  EXPECT_EQ(s[1].t_ns, 200);
  EXPECT_EQ(s[1].angles_rad, Eigen::Vector2d(0.75, 1e-3));
  const std::vector<EncoderSample> y = ReadEncoderCsv(tmp.Write("yaw.csv", "#t_ns,yaw_rad\n5,-3.5\n"), 1);
  ASSERT_EQ(y.size(), 1u);
  EXPECT_EQ(y[0].angles_rad, Eigen::Vector2d(-3.5, 0.0));
}

TEST(EncoderCsv, EveryBadLineIsNamedByFileAndLine) {
  testing::TempDir tmp;
  const std::string head = "#t_ns,yaw_rad\n10,0.1\n";  // line 3 is the bad one
  struct Case {
    const char* name;
    std::string text;
    int angles;
    const char* expected;
  };
  const Case cases[] = {
      {"missing.csv", head + "20\n", 1, "missing.csv:3: expected 2 fields (t_ns,yaw_rad)"},
      {"missing_tilt.csv", "#t_ns,pan_rad,tilt_rad\n10,0.1,0.2\n20,0.3\n", 2,
       "missing_tilt.csv:3: expected 3 fields (t_ns,pan_rad,tilt_rad)"},
      {"extra.csv", head + "20,0.1,0.2\n", 1, "extra.csv:3: expected 2 fields"},
      {"empty_field.csv", head + "20,\n", 1, "empty_field.csv:3: malformed angle"},
      {"stamp.csv", head + "2e10,0.1\n", 1, "stamp.csv:3: t_ns is not an integer"},
      {"angle.csv", head + "20,0.1rad\n", 1, "angle.csv:3: malformed angle"},
      {"nan.csv", head + "20,nan\n", 1, "nan.csv:3: non-finite angle"},
      {"inf.csv", "#t_ns,pan_rad,tilt_rad\n10,0.1,0.2\n20,0.1,-inf\n", 2, "inf.csv:3: non-finite angle"},
      {"back.csv", head + "9,0.2\n", 1, "back.csv:3: t_ns 9 is not after the previous 10"},
      {"same.csv", head + "10,0.2\n", 1, "same.csv:3: t_ns 10 is not after the previous 10"},
  };
  for (const Case& c : cases) {
    const std::string e = ErrorOf(tmp, c.name, c.text, c.angles);
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.name << ": " << e;
  }
  EXPECT_NE(ErrorOf(tmp, "three.csv", head, 3).find("1 or 2 angles"), std::string::npos);
  EXPECT_THROW(ReadEncoderCsv(tmp.File("does_not_exist.csv"), 1), InputError);
}

TEST(EncoderCsv, WriteThenReadIsExact) {
  testing::TempDir tmp;
  std::vector<EncoderSample> s(3);
  for (int i = 0; i < 3; ++i) {
    s[i].t_ns = 1600000000000000000 + 10000000LL * i;
    s[i].angles_rad = Eigen::Vector2d(0.1 * i + 1e-17, -0.2 / 3.0 * i);
  }
  WriteEncoderCsv(tmp.File("pt.csv"), s, 2);
  const std::vector<EncoderSample> r = ReadEncoderCsv(tmp.File("pt.csv"), 2);
  ASSERT_EQ(r.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(r[i].t_ns, s[i].t_ns);
    EXPECT_EQ(r[i].angles_rad, s[i].angles_rad);
  }
  WriteEncoderCsv(tmp.File("yaw.csv"), s, 1);  // the second angle is not written
  const std::vector<EncoderSample> y = ReadEncoderCsv(tmp.File("yaw.csv"), 1);
  ASSERT_EQ(y.size(), 3u);
  EXPECT_EQ(y[2].angles_rad, Eigen::Vector2d(s[2].angles_rad(0), 0.0));
}

}  // namespace
}  // namespace tdvio
