// The one options table (tdvio/core/options_table.h, tdvio/filter/estimator_options.h):
// config/estimator.yaml is the generated file of defaults, every key loads back, ranges and
// conditions come from the table, and keys of earlier layouts are named with their new place.
#include "tdvio/filter/estimator_options.h"

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"

namespace tdvio {
namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Generated(const EstimatorOptions& o) {
  std::ostringstream os;
  WriteEstimatorOptionsYaml(os, o);
  return os.str();
}

std::string Printed(const EstimatorOptions& o) {
  std::ostringstream os;
  o.Print(os);
  return os.str();
}

TEST(EstimatorOptions, ConfigFileIsTheGeneratedDefaults) {
  const std::string path = TDVIO_SOURCE_DIR "/config/estimator.yaml";
  const std::string file = Slurp(path);
  ASSERT_FALSE(file.empty()) << path;
  EXPECT_EQ(file, Generated(EstimatorOptions()))
      << "config/estimator.yaml is stale: regenerate it with build/tdvio_config > "
         "config/estimator.yaml";
  // It loads, and back to the defaults.
  EXPECT_EQ(Printed(LoadEstimatorOptions(path)), Printed(EstimatorOptions()));
}

TEST(EstimatorOptions, EveryKeyOnceAndEveryKeyLoads) {
  // Keys as dotted paths from the indentation of the printed file.
  const std::string text = Printed(EstimatorOptions());
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> stack;
  std::map<std::string, int> seen;
  const std::regex re("^( *)([a-z_0-9]+):(.*)$");
  while (std::getline(in, line)) {
    std::smatch m;
    ASSERT_TRUE(std::regex_match(line, m, re)) << line;
    const size_t depth = m[1].length() / 2;
    stack.resize(depth);
    stack.push_back(m[2]);
    std::string key;
    for (const std::string& k : stack) key += (key.empty() ? "" : ".") + k;
    ++seen[key];
  }
  EXPECT_GT(seen.size(), 70u);
  for (const auto& [key, n] : seen) EXPECT_EQ(n, 1) << key;
  // Each printed value parses back under its key (a file of one key).
  EXPECT_EQ(Printed(ParseEstimatorOptions(text, "printed")), text);
}

TEST(EstimatorOptions, RangesAndConditionsComeFromTheTable) {
  EstimatorOptions o;
  EXPECT_EQ(o.validate(), "");
  o.msckf.updater.triangulation.max_depth_m = 0.01;  // below min_depth_m
  EXPECT_NE(o.validate().find("msckf.triangulation.max_depth_m must be > min_depth_m"),
            std::string::npos)
      << o.validate();
  o = EstimatorOptions();
  o.update.pnp.min_observations = 3;
  EXPECT_NE(o.validate().find("update.pnp.min_observations must be >= 4 (got 3)"),
            std::string::npos)
      << o.validate();
  o = EstimatorOptions();
  o.propagation.td_model = TdModel::kRandomWalk;
  EXPECT_NE(o.validate().find("propagation.td_random_walk_sigma"), std::string::npos);
  o.propagation.td_random_walk_sigma = 1e-3;
  EXPECT_EQ(o.validate(), "");
  o.prior.extrinsic_rotation_sigma_rad = std::nan("");
  EXPECT_NE(o.validate().find("prior.extrinsic_rotation_sigma_deg must be finite and > 0"),
            std::string::npos)
      << o.validate();
  o = EstimatorOptions();
  o.msckf.updater.jacobians = MsckfJacobians::kOc;
  o.msckf.use_fej = false;
  EXPECT_NE(o.validate().find("msckf.jacobians"), std::string::npos);
  o.msckf.updater.jacobians = MsckfJacobians::kCurrent;
  EXPECT_EQ(o.validate(), "");
  o.mode = FilterMode::kSlam;
  EXPECT_EQ(o.validate(), "");
  o.slam.max_landmarks = 0;
  EXPECT_NE(o.validate().find("slam.max_landmarks"), std::string::npos) << o.validate();
  o.slam.max_landmarks = 10;
  o.slam.init_observations = 2;
  EXPECT_NE(o.validate().find("slam.init_observations"), std::string::npos) << o.validate();
  o.slam.init_observations = 3;
  EXPECT_EQ(o.validate(), "");
  o.slam.init_observations = 0;  // the MSCKF track length
  EXPECT_EQ(o.validate(), "");
  o.slam.init_observations = -1;
  EXPECT_NE(o.validate().find("slam.init_observations"), std::string::npos) << o.validate();
}

TEST(EstimatorOptions, MovedAndUnknownKeysAreNamed) {
  const std::map<std::string, std::string> moved = {
      {"td_model: constant\n", "propagation.td_model"},
      {"td_random_walk_sigma: 0.001\n", "propagation.td_random_walk_sigma"},
      {"check_covariance_pd: false\n", "update.check_covariance_pd"},
      {"msckf:\n  min_parallax_deg: 1\n", "msckf.triangulation.min_parallax_deg"},
      {"msckf:\n  max_depth_m: 100\n", "msckf.triangulation.max_depth_m"},
  };
  for (const auto& [yaml, where] : moved) {
    try {
      ParseEstimatorOptions(yaml, "old.yaml");
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("old.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find(where), std::string::npos) << what;
      EXPECT_NE(what.find("moved"), std::string::npos) << what;
    }
  }
  try {
    ParseEstimatorOptions("update:\n  pnp:\n    probabilty: 0.9\n", "typo.yaml");
    ADD_FAILURE() << "unknown key accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("update.pnp.probabilty"), std::string::npos) << what;
    EXPECT_NE(what.find("probability"), std::string::npos) << what;  // the known keys listed
  }
  EXPECT_THROW(ParseEstimatorOptions("msckf:\n  max_clones: 2.5\n", "t"), InputError);
  EXPECT_THROW(ParseEstimatorOptions("msckf:\n  max_clones: 99999999999\n", "t"), InputError);
  EXPECT_THROW(ParseEstimatorOptions("msckf:\n  jacobians: exact\n", "t"), InputError);
}

TEST(EstimatorOptions, AnglesAreDegreesInTheFileAndRadiansInCode) {
  const EstimatorOptions o =
      ParseEstimatorOptions("prior:\n  extrinsic_rotation_sigma_deg: 2\n", "t");
  EXPECT_NEAR(o.prior.extrinsic_rotation_sigma_rad, 2 * kPi / 180, 1e-15);
  EXPECT_NE(Printed(o).find("extrinsic_rotation_sigma_deg: 2\n"), std::string::npos);
}

}  // namespace
}  // namespace tdvio
