#include "core/cli_args.h"

#include <gtest/gtest.h>

#include "tdvio/core/error.h"

namespace tdvio {
namespace {

std::string ParseVec(CliArgs* a, std::vector<std::string> v) {
  std::vector<char*> argv;
  static char prog[] = "prog";
  argv.push_back(prog);
  for (auto& s : v) argv.push_back(&s[0]);
  return a->Parse(static_cast<int>(argv.size()), argv.data());
}

TEST(CliArgs, ParsesOptionsFlagsAndDefaults) {
  CliArgs a("prog");
  a.Option("dataset", "folder", "", true).Option("mode", "mode", "map").Flag("plots", "plots");
  EXPECT_EQ(ParseVec(&a, {"--dataset", "/d", "--plots"}), "");
  EXPECT_EQ(a.Get("dataset"), "/d");
  EXPECT_EQ(a.Get("mode"), "map");
  EXPECT_FALSE(a.Has("mode"));
  EXPECT_TRUE(a.FlagSet("plots"));
}

TEST(CliArgs, ErrorsNameTheOption) {
  CliArgs a("prog");
  a.Option("dataset", "folder", "", true).Option("trials", "n", "10");
  EXPECT_NE(ParseVec(&a, {"--bogus", "1"}).find("--bogus"), std::string::npos);
  CliArgs b("prog");
  b.Option("dataset", "folder", "", true);
  EXPECT_NE(ParseVec(&b, {}).find("--dataset"), std::string::npos);
  CliArgs c("prog");
  c.Option("trials", "n", "10");
  EXPECT_EQ(ParseVec(&c, {"--trials=abc"}), "");
  EXPECT_THROW(c.GetInt("trials"), InputError);
  CliArgs d("prog");
  d.Option("x", "x");
  EXPECT_NE(ParseVec(&d, {"--x"}).find("needs a value"), std::string::npos);
}

}  // namespace
}  // namespace tdvio
