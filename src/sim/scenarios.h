// Named simulation scenarios after the papers' simulation sections (docs/math/simulator.md
// lists what each one reproduces and what was chosen where the papers are silent).
#pragma once

#include <string>
#include <vector>

#include "sim/sim_config.h"

namespace tdvio {
namespace sim {

/// lm-map, lm-room, lm-loop, lm-drift, ks-board1, ks-board2, ks-board3, qs-vio.
std::vector<std::string> ScenarioNames();

/// The configuration of a named scenario. Throws InputError listing the known names.
SimulationConfig ScenarioConfig(const std::string& name);

}  // namespace sim
}  // namespace tdvio
