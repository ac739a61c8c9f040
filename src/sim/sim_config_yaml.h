// YAML form of SimulationConfig: one loader (every key optional, overriding what is already
// in the config; unknown keys are errors naming file and key) and one emitter (the effective
// config, all keys, numbers in shortest round-trip form). Keys: see config/sim/*.yaml and
// docs/math/simulator.md.
#pragma once

#include <string>

#include "sim/sim_config.h"

namespace tdvio {
namespace sim {

/// Reads a config file: starts from ScenarioConfig(scenario) when the file has a
/// `scenario:` key, else from SimulationConfig{}; then applies the file. Validated.
SimulationConfig LoadSimulationConfig(const std::string& path);

/// Applies the keys of a YAML file to *config. A `scenario:` key must equal config->name.
/// Throws InputError ("<file>: key '<path>': ...") for unknown keys, wrong types, a config
/// that fails validate().
void ApplySimulationConfigYaml(const std::string& path, SimulationConfig* config);
/// Same, from text (`name` stands for the file in messages).
void ApplySimulationConfigYamlText(const std::string& text, const std::string& name,
                                   SimulationConfig* config);

/// The whole config as YAML (readable back by the loader to an equal config).
std::string SimulationConfigToYaml(const SimulationConfig& config);

}  // namespace sim
}  // namespace tdvio
