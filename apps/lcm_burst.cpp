// tdvio_lcm_burst: publishes a burst of messages on an LCM URL (src/lcm/burst.h), flushed
// before exit or not (--no-flush), and prints what it sent: the stock-tool checks of
// docs/RESULTS.md, section 11 (scripts/lcm_stock_check.sh). A thin program.
#include <iostream>
#include <optional>
#include <string>

#include "tdvio/core/error.h"
#include "core/cli_args.h"
#include "lcm/burst.h"

namespace {

int Run(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_lcm_burst");
  args.Option("lcm-url", "LCM provider URL (tcpq://127.0.0.1:PORT)", "", true)
      .Option("channel", "channel", "BURST")
      .Option("count", "messages", "20")
      .Option("bytes", "bytes per message (>= 8; a counter in the first 8)", "64")
      .Option("rate-hz", "publishing rate (0: back to back)", "0")
      .Flag("no-flush", "destroy the lcm_t right after the last publish (no flush)");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  tdvio::LcmBurstOptions o;
  o.url = args.Get("lcm-url");
  o.channel = args.Get("channel");
  o.count = static_cast<int>(args.GetInt("count"));
  o.bytes = static_cast<int>(args.GetInt("bytes"));
  o.rate_hz = args.GetDouble("rate-hz");
  o.flush = !args.FlagSet("no-flush");
  const tdvio::LcmBurstResult r = tdvio::PublishLcmBurst(o);
  std::cout << "{\"published\": " << r.published << ", \"publish_failures\": " << r.publish_failures
            << ", \"flush\": " << (o.flush ? "true" : "false") << ", \"flush_confirmed\": "
            << (r.flush_confirmed ? "true" : "false") << ", \"flush_ms\": " << r.flush_ms
            << ", \"publish_ms\": " << r.publish_ms << "}\n";
  return r.publish_failures == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  return tdvio::GuardedMain("tdvio_lcm_burst", [&] { return Run(argc, argv); });
}
