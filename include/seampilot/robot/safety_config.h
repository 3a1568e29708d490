// The safety envelope's limits from a text file (config/robot/safety.conf):
//   workspace_min x y z / workspace_max x y z   (mm, world frame)
//   max_step mm / max_rotation_step deg / max_speed mm/s / watchdog_cycles K
// All keys optional (defaults of SafetyLimits), '#' comments. Errors name file:line and
// the key; the result passes SafetyLimits::check().
#pragma once

#include <filesystem>

#include "seampilot/core/error.h"
#include "seampilot/robot/safety.h"

namespace seampilot::robot {

Result<SafetyLimits> loadSafetyLimits(const std::filesystem::path& path);

}  // namespace seampilot::robot
