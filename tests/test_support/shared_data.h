// Real data for the tests: the shared datasets of ../shared/data (see its README; not in the
// repository) and the one dataset the repository ships in data/.
//
// A test that needs shared data asks for it here, and never checks for it by hand:
//
//   TDVIO_SHARED_DATA_OR_RETURN(dir, "euroc_v1_01_tracks");  // in a TEST body or SetUp()
//   const Dataset ds = ReadDataset(dir);
//
// When the path is absent the macro returns from the function after
//   - skipping the test with a message naming the path, when TDVIO_REQUIRE_DATA is unset,
//     empty or "0" (a developer machine without ../shared/data), or
//   - FAILING it with a message naming the path, for any other value of TDVIO_REQUIRE_DATA
//     (scripts/test.sh, hence CI, sets TDVIO_REQUIRE_DATA=1: there a missing dataset is a
//     failure, never a silent skip).
// Only absence is handled here: a dataset that is present but unreadable or wrong must fail
// the test (so never wrap the reader in a try/catch that skips).
//
// Environment:
//   TDVIO_SHARED_DATA   the shared data folder, overriding the compiled-in default
//                       TDVIO_SHARED_DATA_DIR (= <repository>/../shared/data). Pointing it at
//                       an empty folder shows what a test does without the data.
//   TDVIO_REQUIRE_DATA  as above.
//
// Data shipped in data/ (data/euroc_imu_april) is always there: use RepoDataPath(), which
// never skips.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include <gtest/gtest.h>

namespace tdvio {
namespace testing {

/// The shared data folder: $TDVIO_SHARED_DATA if set and not empty, else TDVIO_SHARED_DATA_DIR.
inline std::string SharedDataRoot() {
  const char* env = std::getenv("TDVIO_SHARED_DATA");
  return (env != nullptr && *env != '\0') ? std::string(env) : std::string(TDVIO_SHARED_DATA_DIR);
}

/// True unless TDVIO_REQUIRE_DATA is unset, empty or "0".
inline bool SharedDataRequired() {
  const char* env = std::getenv("TDVIO_REQUIRE_DATA");
  return env != nullptr && *env != '\0' && std::string(env) != "0";
}

namespace internal {
// GTEST_SKIP / GTEST_FAIL return from the function they are in, so they live in a void one;
// the skip or fatal failure is recorded on the running test either way (and a skip or fatal
// failure recorded in SetUp() keeps the test body from running).
inline void ReportMissingSharedData(const std::string& path) {
  if (SharedDataRequired()) {
    GTEST_FAIL() << "shared data missing: " << path
                 << " (TDVIO_REQUIRE_DATA is set, so this is a failure; the shared data folder "
                    "is $TDVIO_SHARED_DATA or "
                 << TDVIO_SHARED_DATA_DIR << ")";
  } else {
    GTEST_SKIP() << "shared data absent: " << path
                 << " (skipped; with TDVIO_REQUIRE_DATA=1 this is a failure)";
  }
}
}  // namespace internal

/// SharedDataRoot()/relative (a file or a folder) if it exists; otherwise "" after recording
/// a skip or, when SharedDataRequired(), a fatal failure on the running test. The caller must
/// return on "": use TDVIO_SHARED_DATA_OR_RETURN, which does.
inline std::string SharedDataPath(const std::string& relative) {
  const std::string path = SharedDataRoot() + "/" + relative;
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) return path;
  internal::ReportMissingSharedData(path);
  return "";
}

/// <repository>/data/relative: data the repository ships, present in every checkout (no skip).
inline std::string RepoDataPath(const std::string& relative) {
  return std::string(TDVIO_SOURCE_DIR) + "/data/" + relative;
}

}  // namespace testing
}  // namespace tdvio

/// Declares `const std::string var` = the path of shared dataset file or folder `relative`, or
/// returns from the enclosing void function (TEST body, SetUp) when it is absent, after the
/// skip or failure of tdvio::testing::SharedDataPath.
#define TDVIO_SHARED_DATA_OR_RETURN(var, relative)                         \
  const std::string var = ::tdvio::testing::SharedDataPath(relative);      \
  if (var.empty()) return
