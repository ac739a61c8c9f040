// The shared-data helper itself: a missing dataset is a failure under TDVIO_REQUIRE_DATA,
// and TDVIO_SHARED_DATA moves the folder. (The skip without TDVIO_REQUIRE_DATA cannot be
// checked from inside a test without the test itself being reported as skipped.)
#include "test_support/shared_data.h"

#include <cstdlib>
#include <optional>
#include <string>

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

namespace tdvio {
namespace {

// Sets (or unsets, for nullptr) an environment variable for its lifetime.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value != nullptr) {
      setenv(name, value, 1);
    } else {
      unsetenv(name);
    }
  }
  ~ScopedEnv() {
    if (old_) {
      setenv(name_.c_str(), old_->c_str(), 1);
    } else {
      unsetenv(name_.c_str());
    }
  }

 private:
  std::string name_;
  std::optional<std::string> old_;
};

TEST(SharedData, RequiredUnlessUnsetEmptyOrZero) {
  {
    ScopedEnv e("TDVIO_REQUIRE_DATA", nullptr);
    EXPECT_FALSE(testing::SharedDataRequired());
  }
  for (const char* off : {"", "0"}) {
    ScopedEnv e("TDVIO_REQUIRE_DATA", off);
    EXPECT_FALSE(testing::SharedDataRequired()) << "'" << off << "'";
  }
  for (const char* on : {"1", "yes"}) {
    ScopedEnv e("TDVIO_REQUIRE_DATA", on);
    EXPECT_TRUE(testing::SharedDataRequired()) << on;
  }
}

TEST(SharedData, TheFolderCanBeMoved) {
  ScopedEnv root("TDVIO_SHARED_DATA", TDVIO_SOURCE_DIR "/data");
  EXPECT_EQ(testing::SharedDataRoot(), TDVIO_SOURCE_DIR "/data");
  EXPECT_EQ(testing::SharedDataPath("euroc_imu_april/imu.yaml"),
            TDVIO_SOURCE_DIR "/data/euroc_imu_april/imu.yaml");
  ScopedEnv unset("TDVIO_SHARED_DATA", nullptr);
  EXPECT_EQ(testing::SharedDataRoot(), TDVIO_SHARED_DATA_DIR);
}

TEST(SharedData, MissingDataFailsWhenRequiredNamingThePath) {
  ScopedEnv require("TDVIO_REQUIRE_DATA", "1");
  EXPECT_FATAL_FAILURE(testing::SharedDataPath("no_such_dataset/file.csv"),
                       "shared data missing: ");
  EXPECT_FATAL_FAILURE(testing::SharedDataPath("no_such_dataset/file.csv"),
                       "no_such_dataset/file.csv");
}

}  // namespace
}  // namespace tdvio
