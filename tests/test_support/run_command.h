// Runs a shell command for the end-to-end tests of the command-line programs, capturing its
// exit code, stdout and stderr (through files in a scratch folder).
#pragma once

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace tdvio {
namespace testing {

/// The whole content of a file ("" when it cannot be read).
inline std::string ReadText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

/// `s` in single quotes for the shell (s must not contain a single quote).
inline std::string ShellQuote(const std::string& s) { return "'" + s + "'"; }
/// The same, short: what the command lines of the CLI tests are built with.
inline std::string Q(const std::string& s) { return ShellQuote(s); }

#ifdef TDVIO_BINARY_DIR
/// A program of this build by name ("tdvio_replay"): its path in the build tree.
inline std::string ToolPath(const std::string& name) { return std::string(TDVIO_BINARY_DIR) + "/" + name; }
#endif

struct CliRun {
  int exit_code = -1;  ///< -1 when the command did not exit normally
  std::string out, err;
};

/// Runs `command` (already quoted) through the shell with stdout and stderr redirected to
/// `scratch_dir`/stdout.txt and stderr.txt, and returns the exit code and both texts.
inline CliRun RunCommand(const std::string& command, const std::string& scratch_dir) {
  const std::string out = scratch_dir + "/stdout.txt", err = scratch_dir + "/stderr.txt";
  const std::string cmd = command + " > " + ShellQuote(out) + " 2> " + ShellQuote(err);
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadText(out);
  r.err = ReadText(err);
  return r;
}

/// The number after "key": by string search, starting after the first "object" key when one
/// is given (first occurrence); NaN when absent. Enough for the flat JSON the apps write.
inline double JsonNumber(const std::string& json, const std::string& key,
                         const std::string& object = "") {
  size_t from = 0;
  if (!object.empty()) {
    from = json.find("\"" + object + "\"");
    if (from == std::string::npos) return std::nan("");
  }
  const size_t k = json.find("\"" + key + "\"", from);
  if (k == std::string::npos) return std::nan("");
  const size_t colon = json.find(':', k);
  if (colon == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + colon + 1, nullptr);
}

}  // namespace testing
}  // namespace tdvio
