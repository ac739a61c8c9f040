// End-to-end tests of tdvio_montecarlo's diagnostic options (apps/montecarlo.cpp):
// --sim-config applies a simulation YAML over the scenario's (here a shorter run, seen in the
// trace), an unknown key in it ends with exit code 2 and a message naming the file and the
// key, and the trace has the extrinsics' NEES per IMU axis.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "io/temp_dir.h"
#include "test_support/run_command.h"

namespace tdvio {
namespace {

using testing::Q;
using testing::RunCommand;

const std::string kMonteCarlo = testing::ToolPath("tdvio_montecarlo");

// The last t_s of a trace and its header line.
double LastTime(const std::string& path, std::string* header) {
  std::ifstream f(path);
  std::string line, last;
  std::getline(f, *header);
  while (std::getline(f, line)) {
    if (!line.empty()) last = line;
  }
  return last.empty() ? -1.0 : std::stod(last.substr(0, last.find(',')));
}

class MonteCarloCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kMonteCarlo)) {
      GTEST_SKIP() << kMonteCarlo << " is not built (cmake --build <dir> --target tdvio_montecarlo)";
    }
  }
  testing::TempDir tmp_;
};

TEST_F(MonteCarloCli, SimConfigOverridesTheScenarioAndTheTraceHasTheExtrinsicAxes) {
  const std::string sim = tmp_.Write("short.yaml", "scenario: lm-map\nduration_s: 4\ncamera:\n  pixel_noise_px: 0.5\n");
  const std::string dir = tmp_.path() + "/runs/trace";  // made by the program
  const testing::CliRun r =
      RunCommand(Q(kMonteCarlo) + " --scenario lm-map --trials 1 --seed 3 --sim-config " +
                     Q(sim) + " --perturb-extrinsics 0 --trace-dir " + Q(dir),
                 tmp_.path());
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  std::string header;
  const double t_last = LastTime(dir + "/trial_0.csv", &header);
  EXPECT_GT(t_last, 2.0);
  EXPECT_LT(t_last, 4.0);  // the scenario's own run is 100 s
  EXPECT_NE(header.find("nees_phi_C_Ix"), std::string::npos) << header;
  EXPECT_NE(header.find("nees_p_C_I_Iz"), std::string::npos) << header;
}

TEST_F(MonteCarloCli, UnknownSimConfigKeyIsAnErrorNamingFileAndKey) {
  const std::string sim = tmp_.Write("bad.yaml", "scenario: lm-room\ncamera:\n  pixel_noise: 0.5\n");
  const testing::CliRun r = RunCommand(
      Q(kMonteCarlo) + " --scenario lm-room --trials 1 --sim-config " + Q(sim), tmp_.path());
  EXPECT_EQ(r.exit_code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("bad.yaml"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("pixel_noise"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace tdvio
