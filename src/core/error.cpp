#include "seampilot/core/error.h"

namespace seampilot {

void throwContractError(const char* file, int line, const std::string& message) {
  throw ContractError(detail::concat(file, ":", line, ": ", message));
}

const std::string& Status::message() const {
  static const std::string kOk = "ok";
  return message_.empty() ? kOk : message_;
}

}  // namespace seampilot
