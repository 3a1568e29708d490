#include "seampilot/robot/safety_config.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

namespace seampilot::robot {

using detail::concat;

Result<SafetyLimits> loadSafetyLimits(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return Status::error(path.string() + ": cannot open the safety configuration");
  SafetyLimits limits;
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string where = concat(path.string(), ":", line_number, ": ");
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::string key, extra;
    if (!(fields >> key)) continue;
    if (key == "workspace_min" || key == "workspace_max") {
      Eigen::Vector3d corner;
      if (!(fields >> corner.x() >> corner.y() >> corner.z()) || (fields >> extra) || !corner.allFinite()) {
        return Status::error(where + "expected '" + key + " <x> <y> <z>' in mm");
      }
      (key == "workspace_min" ? limits.workspace.min() : limits.workspace.max()) = corner;
      continue;
    }
    double value = 0;
    if (!(fields >> value) || (fields >> extra) || !std::isfinite(value)) {
      return Status::error(where + "expected '" + key + " <number>'");
    }
    if (key == "max_step") {
      limits.max_step = value;
    } else if (key == "max_rotation_step") {
      limits.max_rotation_step = value * 3.14159265358979323846 / 180.0;
    } else if (key == "max_speed") {
      limits.max_speed = value;
    } else if (key == "watchdog_cycles") {
      if (value != std::floor(value))
        return Status::error(where + concat("watchdog_cycles ", value, " is not a whole number"));
      limits.watchdog_cycles = static_cast<int>(value);
    } else {
      return Status::error(where + "unknown key '" + key +
                           "' (workspace_min workspace_max max_step max_rotation_step max_speed watchdog_cycles)");
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (!(limits.workspace.min()[axis] < limits.workspace.max()[axis])) {
      return Status::error(concat(path.string(), ": workspace_min ", "xyz"[axis], " ", limits.workspace.min()[axis],
                                  " is not below workspace_max ", limits.workspace.max()[axis]));
    }
  }
  if (Status valid = limits.check(); !valid) return Status::error(path.string() + ": " + valid.message());
  return limits;
}

}  // namespace seampilot::robot
