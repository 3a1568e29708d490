// Crash-safe writes: every file SeamPilot writes goes to a temporary next to the target,
// is flushed to disk, then renamed over the target. A failure leaves the previous file
// intact and no partial file behind.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "seampilot/core/error.h"

namespace seampilot {

// Calls `write_to(temporary_path)`; on success fsyncs and renames the temporary onto
// `target`. On any failure removes the temporary and returns an error naming `target`.
Status writeFileAtomically(const std::filesystem::path& target,
                           const std::function<Status(const std::filesystem::path& temporary)>& write_to);

// Convenience: the whole content as one string.
Status writeTextFileAtomically(const std::filesystem::path& target, const std::string& content);

}  // namespace seampilot
