// The node's options in its --config file (src/lcm/node_options.h): the `lcm_node:` section
// beside the estimator's keys, strict loading, validation naming the key.
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "lcm/node_options.h"

namespace tdvio {
namespace {

TEST(LcmNodeOptions, DefaultsAreTheIssuesChannelsAndValid) {
  const LcmNodeOptions o;
  EXPECT_EQ(o.channels.imu, "TDVIO_IMU");
  EXPECT_EQ(o.channels.image, "TDVIO_IMAGE");
  EXPECT_EQ(o.channels.features, "TDVIO_FEATURES");
  EXPECT_EQ(o.channels.estimate, "TDVIO_ESTIMATE");
  EXPECT_EQ(o.channels.imu_rate, "TDVIO_IMU_RATE");
  EXPECT_EQ(o.channels.status, "TDVIO_STATUS");
  EXPECT_EQ(o.status_period_s, 1.0);
  EXPECT_EQ(o.validate(), "");
}

TEST(LcmNodeOptions, OneFileHoldsTheEstimatorsKeysAndTheNodes) {
  const LcmNodeConfig c = ParseLcmNodeConfig(
      "mode: msckf\n"
      "update:\n  pixel_sigma_px: 2.5\n"
      "lcm_node:\n"
      "  channels:\n    imu: ROBOT_IMU\n    estimate: ROBOT_VIO\n"
      "  status_period_s: 0.5\n"
      "  streaming:\n    frame_policy: block\n    frame_queue_capacity: 4\n",
      "node.yaml");
  EXPECT_EQ(c.estimator.mode, FilterMode::kMsckf);
  EXPECT_EQ(c.estimator.update.pixel_sigma_px, 2.5);
  EXPECT_EQ(c.node.channels.imu, "ROBOT_IMU");
  EXPECT_EQ(c.node.channels.estimate, "ROBOT_VIO");
  EXPECT_EQ(c.node.channels.status, "TDVIO_STATUS");
  EXPECT_EQ(c.node.status_period_s, 0.5);
  EXPECT_EQ(c.node.streaming.frame_policy, FramePolicy::kBlock);
  EXPECT_EQ(c.node.streaming.frame_queue_capacity, 4);
  // The printed section reads back to the same options.
  std::ostringstream os;
  c.node.Print(os);
  const LcmNodeConfig back = ParseLcmNodeConfig(os.str(), "printed");
  EXPECT_EQ(back.node.channels.estimate, "ROBOT_VIO");
  EXPECT_EQ(back.node.streaming.frame_queue_capacity, 4);
  EXPECT_EQ(back.estimator.mode, EstimatorOptions().mode);
}

// The InputError's message for `yaml` ("" when it loads).
std::string LoadError(const std::string& yaml) {
  try {
    ParseLcmNodeConfig(yaml, "node.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(LcmNodeOptions, BadKeysAndValuesAreErrorsNamingThem) {
  EXPECT_NE(LoadError("lcm_node:\n  chanels: {}\n").find("chanels"), std::string::npos);
  EXPECT_NE(LoadError("lcm_node:\n  channels:\n    imuu: X\n").find("lcm_node.channels.imuu"),
            std::string::npos);
  EXPECT_NE(LoadError("lcm_node:\n  status_period_s: -1\n").find("lcm_node.status_period_s"),
            std::string::npos);
  EXPECT_NE(LoadError("lcm_node:\n  channels:\n    imu: ''\n").find("lcm_node.channels.imu"),
            std::string::npos);
  EXPECT_NE(LoadError("lcm_node:\n  channels:\n    imu: TDVIO_STATUS\n").find("differ"),
            std::string::npos);
  EXPECT_NE(LoadError("lcm_node:\n  streaming:\n    frame_policy: sometimes\n").find("frame_policy"),
            std::string::npos);
  EXPECT_NE(LoadError("lcm_node:\n  streaming:\n    imu_queue_capacity: 0\n").find("imu_queue_capacity"),
            std::string::npos);
  // The estimator's part stays strict.
  EXPECT_NE(LoadError("modee: map\nlcm_node: {}\n").find("modee"), std::string::npos);
  EXPECT_EQ(LoadError("lcm_node:\n  flush_timeout_s: 0\n"), "");
}

}  // namespace
}  // namespace tdvio
