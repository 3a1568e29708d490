#include "seampilot/robot/safety_config.h"

#include <cmath>
#include <sstream>
#include <string>

#include "config_lines.h"

namespace seampilot::robot {

using detail::concat;

Result<SafetyLimits> loadSafetyLimits(const std::filesystem::path& path) {
  SafetyLimits limits;
  const Status read = config_lines::forEachConfigLine(
      path, "the safety configuration",
      [&](const std::string& where, const std::string& key, std::istringstream& fields) -> Status {
        if (key == "workspace_min" || key == "workspace_max") {
          Eigen::Vector3d corner;
          std::string extra;
          if (!(fields >> corner.x() >> corner.y() >> corner.z()) || (fields >> extra) || !corner.allFinite()) {
            return Status::error(where + "expected '" + key + " <x> <y> <z>' in mm");
          }
          (key == "workspace_min" ? limits.workspace.min() : limits.workspace.max()) = corner;
          return Status::ok();
        }
        double value = 0;
        if (Status number = config_lines::readConfigNumber(where, key, fields, value); !number) return number;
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
        return Status::ok();
      });
  if (!read) return read;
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
