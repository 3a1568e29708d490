// The seampilot-cli front end as a function, so tests run it in process.
// Exit codes: 0 success, 1 failure (the message says what failed), 2 bad usage.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace seampilot::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;

int run(const std::vector<std::string>& arguments, std::ostream& out, std::ostream& err);

}  // namespace seampilot::cli
