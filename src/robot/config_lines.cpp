#include "config_lines.h"

#include <cmath>
#include <fstream>

namespace seampilot::robot::config_lines {

Status forEachConfigLine(const std::filesystem::path& path, const std::string& what, const ConfigLineHandler& handle) {
  std::ifstream in(path);
  if (!in) return Status::error(path.string() + ": cannot open " + what);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    std::string key;
    if (!(fields >> key)) continue;
    if (Status status = handle(seampilot::detail::concat(path.string(), ":", line_number, ": "), key, fields);
        !status) {
      return status;
    }
  }
  return Status::ok();
}

Status readConfigNumber(const std::string& where, const std::string& key, std::istringstream& fields, double& value) {
  std::string extra;
  if (!(fields >> value) || (fields >> extra) || !std::isfinite(value)) {
    return Status::error(where + "expected '" + key + " <number>'");
  }
  return Status::ok();
}

}  // namespace seampilot::robot::config_lines
