// CliArgs::ParseForMain and GuardedMain: the exit codes and messages every program shares
// (docs/DESIGN.md, "Errors": 0 ok, 1 other error, 2 bad input).
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "core/cli_args.h"

namespace tdvio {
namespace {

std::optional<int> ParseWith(std::vector<std::string> words, std::ostream& out,
                             std::ostream& err) {
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  CliArgs args("prog");
  args.Option("n", "a number", "1");
  return args.ParseForMain(static_cast<int>(argv.size()), argv.data(), out, err);
}

TEST(CliMain, ParseForMainGoesOnPrintsHelpOrRejects) {
  std::ostringstream out, err;
  EXPECT_FALSE(ParseWith({"prog", "--n", "3"}, out, err).has_value());
  EXPECT_TRUE(out.str().empty() && err.str().empty());
  const std::optional<int> help = ParseWith({"prog", "--help"}, out, err);
  ASSERT_TRUE(help.has_value());
  EXPECT_EQ(*help, 0);
  EXPECT_NE(out.str().find("usage: prog"), std::string::npos) << out.str();
  const std::optional<int> bad = ParseWith({"prog", "--m", "3"}, out, err);
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(*bad, 2);
  EXPECT_NE(err.str().find("prog: unknown option '--m'"), std::string::npos) << err.str();
}

TEST(CliMain, GuardedMainMapsExceptionsToExitCodes) {
  std::ostringstream err;
  EXPECT_EQ(GuardedMain("prog", [] { return 3; }, err), 3);
  EXPECT_EQ(GuardedMain("prog", []() -> int { throw InputError("f.csv:2: bad"); }, err), 2);
  EXPECT_NE(err.str().find("prog: input error: f.csv:2: bad"), std::string::npos) << err.str();
  EXPECT_EQ(GuardedMain("prog", []() -> int { throw std::runtime_error("boom"); }, err), 1);
  EXPECT_NE(err.str().find("prog: error: boom"), std::string::npos) << err.str();
}

}  // namespace
}  // namespace tdvio
