// Tests of the csv helpers: exact number printing (bit-exact round trip over random bit
// patterns), strict parsing, field splitting and line walking.
#include "io/csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

namespace tdvio {
namespace {

using csv::ParseResult;

TEST(Csv, DoublesRoundTripBitExactly) {
  std::mt19937_64 rng(7);
  int tested = 0;
  for (int i = 0; i < 200000; ++i) {
    const uint64_t bits = rng();
    double x;
    std::memcpy(&x, &bits, sizeof(x));
    if (!std::isfinite(x)) continue;
    std::string s;
    csv::AppendDouble(x, &s);
    double y = 0;
    ASSERT_EQ(csv::ParseDouble(s, &y), ParseResult::kOk) << s;
    ASSERT_EQ(std::memcmp(&x, &y, sizeof(x)), 0) << s;
    ++tested;
  }
  EXPECT_GT(tested, 190000);
  for (double x : {0.0, -0.0, std::numeric_limits<double>::denorm_min(),
                   std::numeric_limits<double>::max(), 0.1, 1.0 / 3.0}) {
    std::string s;
    csv::AppendDouble(x, &s);
    double y = 1;
    ASSERT_EQ(csv::ParseDouble(s, &y), ParseResult::kOk) << s;
    EXPECT_EQ(std::memcmp(&x, &y, sizeof(x)), 0) << s;
  }
}

TEST(Csv, ParsingIsStrict) {
  double d = 0;
  int64_t i = 0;
  EXPECT_EQ(csv::ParseDouble("1.5", &d), ParseResult::kOk);
  EXPECT_EQ(d, 1.5);
  EXPECT_EQ(csv::ParseDouble("+2e-3", &d), ParseResult::kOk);
  EXPECT_EQ(d, 2e-3);
  EXPECT_EQ(csv::ParseDouble("", &d), ParseResult::kMalformed);
  EXPECT_EQ(csv::ParseDouble("1.5x", &d), ParseResult::kMalformed);
  EXPECT_EQ(csv::ParseDouble("1,5", &d), ParseResult::kMalformed);
  EXPECT_EQ(csv::ParseDouble("nan", &d), ParseResult::kNonFinite);
  EXPECT_EQ(csv::ParseDouble("-inf", &d), ParseResult::kNonFinite);
  EXPECT_EQ(csv::ParseDouble("1e400", &d), ParseResult::kNonFinite);
  EXPECT_EQ(csv::ParseInt64("1404733405732800000", &i), ParseResult::kOk);
  EXPECT_EQ(i, 1404733405732800000);
  EXPECT_EQ(csv::ParseInt64("-12", &i), ParseResult::kOk);
  EXPECT_EQ(i, -12);
  EXPECT_EQ(csv::ParseInt64("1.0", &i), ParseResult::kMalformed);
  EXPECT_EQ(csv::ParseInt64("99999999999999999999", &i), ParseResult::kMalformed);
  EXPECT_EQ(csv::ParseInt64("", &i), ParseResult::kMalformed);
}

TEST(Csv, SplitFieldsTrimsAndCounts) {
  std::string_view f[4];
  EXPECT_EQ(csv::SplitFields(" a , b,c\t", ',', f, 4), 3);
  EXPECT_EQ(f[0], "a");
  EXPECT_EQ(f[1], "b");
  EXPECT_EQ(f[2], "c");
  EXPECT_EQ(csv::SplitFields("a,b,c,d,e", ',', f, 4), 5);  // more than max: max + 1
  EXPECT_EQ(csv::SplitFields("a,,", ',', f, 4), 3);
  EXPECT_EQ(f[1], "");
  EXPECT_EQ(csv::SplitFields("", ',', f, 4), 1);
}

TEST(Csv, DataLinesSkipCommentsBlanksBomAndKeepLineNumbers) {
  const std::string text = "\xEF\xBB\xBF#header\r\n1,2\r\n\n   \n  # note\n3,4";
  csv::DataLines lines(text);
  std::string_view line;
  int64_t n = 0;
  ASSERT_TRUE(lines.Next(&line, &n));
  EXPECT_EQ(line, "1,2");
  EXPECT_EQ(n, 2);
  ASSERT_TRUE(lines.Next(&line, &n));
  EXPECT_EQ(line, "3,4");
  EXPECT_EQ(n, 6);
  EXPECT_FALSE(lines.Next(&line, &n));
}

}  // namespace
}  // namespace tdvio
