// tdvio_config: the estimator options as a complete, commented YAML file.
//   tdvio_config                  every key with its default, meaning and allowed values
//   tdvio_config --config FILE    the same with FILE's keys applied (FILE is validated: an
//                                 unknown or moved key, a bad type or value is an error)
// config/estimator.yaml is `tdvio_config > config/estimator.yaml` (a test keeps it so).
#include <iostream>
#include <optional>

#include "tdvio/filter/estimator_options.h"
#include "core/cli_args.h"

int main(int argc, char** argv) {
  tdvio::CliArgs args("tdvio_config");
  args.Option("config", "estimator options yaml to apply over the defaults");
  if (const std::optional<int> exit_code = args.ParseForMain(argc, argv)) return *exit_code;
  return tdvio::GuardedMain(args.program(), [&] {
    const tdvio::EstimatorOptions options =
        args.Has("config") ? tdvio::LoadEstimatorOptions(args.Get("config"))
                           : tdvio::EstimatorOptions();
    tdvio::WriteEstimatorOptionsYaml(std::cout, options);
    return 0;
  });
}
