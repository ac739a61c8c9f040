#include "io/json_writer.h"

#include <cmath>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

namespace tdvio {
namespace {

TEST(JsonWriter, WritesNestedObjectsArraysAndEscapes) {
  std::ostringstream os;
  JsonWriter w(&os, 0);
  w.BeginObject();
  w.Number("td_s", 0.025).Integer("frames", 12).String("name", "a\"b\\c\n").Bool("ok", true);
  w.BeginObject("rmse").Number("td_ms", 1.5).EndObject();
  w.NumberArray("v", {1.0, 2.5});
  w.BeginArray("empty").EndArray();
  w.EndObject();
  const std::string s = os.str();
  EXPECT_NE(s.find("\"td_s\": 0.025"), std::string::npos) << s;
  EXPECT_NE(s.find("\"frames\": 12"), std::string::npos) << s;
  EXPECT_NE(s.find("\"name\": \"a\\\"b\\\\c\\n\""), std::string::npos) << s;
  EXPECT_NE(s.find("\"ok\": true"), std::string::npos) << s;
  EXPECT_NE(s.find("\"rmse\": {\n\"td_ms\": 1.5\n}"), std::string::npos) << s;
  EXPECT_NE(s.find("\"v\": [1, 2.5]"), std::string::npos) << s;
  EXPECT_NE(s.find("\"empty\": []"), std::string::npos) << s;
  EXPECT_EQ(s.front(), '{');
}

TEST(JsonWriter, NonFiniteBecomesNull) {
  std::ostringstream os;
  JsonWriter w(&os);
  w.BeginObject().Number("x", std::numeric_limits<double>::quiet_NaN()).Number("y", INFINITY);
  w.EndObject();
  EXPECT_NE(os.str().find("\"x\": null"), std::string::npos);
  EXPECT_NE(os.str().find("\"y\": null"), std::string::npos);
}

}  // namespace
}  // namespace tdvio
