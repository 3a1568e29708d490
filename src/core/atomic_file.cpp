#include "seampilot/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>

namespace seampilot {
namespace {

bool syncPath(const std::filesystem::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

}  // namespace

Status writeFileAtomically(const std::filesystem::path& target,
                           const std::function<Status(const std::filesystem::path& temporary)>& write_to) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path directory = target.has_parent_path() ? target.parent_path() : ".";
  std::error_code error;
  if (!std::filesystem::is_directory(directory, error)) {
    return Status::error(detail::concat(target.string(), ": folder ", directory.string(), " does not exist"));
  }
  const std::filesystem::path temporary =
      directory /
      detail::concat(".", target.filename().string(), ".tmp-", ::getpid(), "-", counter++, target.extension().string());
  Status status;
  try {
    status = write_to(temporary);
  } catch (...) {
    std::filesystem::remove(temporary, error);
    throw;
  }
  if (status && !std::filesystem::exists(temporary, error)) {
    status = Status::error(detail::concat(target.string(), ": cannot write (is the folder writable?)"));
  }
  if (status && !syncPath(temporary, false)) {
    status = Status::error(detail::concat(target.string(), ": cannot flush to disk: ", std::strerror(errno)));
  }
  if (status) {
    std::filesystem::rename(temporary, target, error);
    if (error) status = Status::error(detail::concat(target.string(), ": cannot replace: ", error.message()));
  }
  if (!status) {
    std::filesystem::remove(temporary, error);
    return status;
  }
  syncPath(directory, true);  // best effort: makes the rename durable
  return Status::ok();
}

Status writeTextFileAtomically(const std::filesystem::path& target, const std::string& content) {
  return writeFileAtomically(target, [&](const std::filesystem::path& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out)
      return Status::error(detail::concat(target.string(), ": cannot open for writing: ", std::strerror(errno)));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.close();
    if (!out) return Status::error(detail::concat(target.string(), ": write failed (disk full?)"));
    return Status::ok();
  });
}

}  // namespace seampilot
