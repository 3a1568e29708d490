// Private to seampilot_robot: the line format of the robot's configuration files
// (config/robot/*.conf): one "key value..." per line, '#' starts a comment, blank lines are
// skipped. Shared by loadPumaConfig and loadSafetyLimits.
#pragma once

#include <filesystem>
#include <functional>
#include <sstream>
#include <string>

#include "seampilot/core/error.h"

namespace seampilot::robot::config_lines {

// Calls `handle` for each line with a key: `where` is "FILE:LINE: " for its messages,
// `fields` the rest of the line. The first error stops the reading and is returned. `what`
// names the file in the "cannot open" error ("the safety configuration").
using ConfigLineHandler =
    std::function<Status(const std::string& where, const std::string& key, std::istringstream& fields)>;
Status forEachConfigLine(const std::filesystem::path& path, const std::string& what, const ConfigLineHandler& handle);

// The single finite number that must be the rest of the line, or an error naming the key.
Status readConfigNumber(const std::string& where, const std::string& key, std::istringstream& fields, double& value);

}  // namespace seampilot::robot::config_lines
