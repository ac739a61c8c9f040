// Named simulation scenarios after the papers' simulation sections (docs/math/simulator.md
// lists what each one reproduces and what was chosen where the papers are silent).
#pragma once

#include <string>
#include <vector>

#include "sim/sim_config.h"

namespace tdvio {
namespace sim {

/// lm-map, lm-room, lm-loop, lm-drift, ks-board1, ks-board2, ks-board3, qs-vio, and
/// Kelly & Sukhatme's sec. 7 sensors: ks-wheel1..3 (wheel odometry yaw) and ks-pantilt1..3
/// (a pan-tilt unit), KsPaperBoard's motions without pitch and roll, resp. roll, with that
/// encoder (SimulationConfig::encoder).
std::vector<std::string> ScenarioNames();

/// ks-board<which> with K&S' true rotation rho_D^S = -[0.33 0.33 0.33] (R_C_I). The IMU
/// mounting R_Y_I is changed with it so that the camera moves as in the scenario (and keeps
/// the board in view): R_Y_I' = R_Y_I R_I_C R_C_I'.
SimulationConfig KsPaperBoard(int which);

/// The configuration of a named scenario. Throws InputError listing the known names.
SimulationConfig ScenarioConfig(const std::string& name);

}  // namespace sim
}  // namespace tdvio
