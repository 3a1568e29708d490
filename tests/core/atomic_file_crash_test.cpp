// Crash-safe files: a child process saves a large file over and over with
// writeTextFileAtomically and is SIGKILLed at random moments; the target is always one
// complete version. And a full disk (RLIMIT_FSIZE) fails the text, YAML and PNG writers with
// an error while the previous file stays as it was.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/path_io.h"
#include "seampilot/core/yaml_io.h"
#include "test_support.h"

namespace seampilot {
namespace {

namespace fs = std::filesystem;

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

constexpr std::size_t kSize = 2 << 20;  // 2 MB a version: a write takes long enough to be hit

// Version v: a header line, then kSize bytes of one letter, then an end marker.
std::string version(int v) {
  return "version " + std::to_string(v) + "\n" + std::string(kSize, static_cast<char>('a' + v % 26)) + "\nend\n";
}

// True when `text` is exactly version(v) for some v.
bool isCompleteVersion(const std::string& text) {
  if (text.rfind("version ", 0) != 0) return false;
  const auto newline = text.find('\n');
  if (newline == std::string::npos) return false;
  const int v = std::stoi(text.substr(8, newline - 8));
  return text == version(v);
}

TEST(CrashSafeFiles, KilledDuringSavesTheTargetIsAlwaysOneCompleteVersion) {
  const fs::path dir = test::tempDir();
  const fs::path target = dir / "big.txt";
  ASSERT_TRUE(writeTextFileAtomically(target, version(0)));
  constexpr int kKills = 25;
  int saves_seen = 0;
  for (int kill_index = 0; kill_index < kKills; ++kill_index) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      for (int v = 1;; ++v) {
        if (!writeTextFileAtomically(target, version(v))) _exit(3);
      }
    }
    // Kill at a random moment: before, during or between saves.
    std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(test::uniform(1, 60))));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the child stopped by itself: a save failed";
    const std::string text = readText(target);
    ASSERT_TRUE(isCompleteVersion(text)) << "partial target after kill " << kill_index << " (" << text.size()
                                         << " bytes)";
    if (text != version(0)) ++saves_seen;
  }
  // Killed saves leave their temporary (".big.txt.tmp-PID-N.txt") behind: at most one per
  // kill, never anything else. writeFileAtomically does not sweep other processes' temporaries.
  int temporaries = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path() == target) continue;
    EXPECT_THAT(entry.path().filename().string(), ::testing::StartsWith(".big.txt.tmp-"));
    ++temporaries;
  }
  EXPECT_LE(temporaries, kKills);
  RecordProperty("kills", kKills);
  RecordProperty("kills_after_a_completed_save", saves_seen);
  RecordProperty("temporaries_left", temporaries);
}

// Full disk: files may not grow beyond 4 KB while `write` runs.
template <typename Write>
Status withFullDisk(Write write) {
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit saved{};
  getrlimit(RLIMIT_FSIZE, &saved);
  rlimit limit = saved;
  limit.rlim_cur = 4096;
  setrlimit(RLIMIT_FSIZE, &limit);
  Status status = write();
  setrlimit(RLIMIT_FSIZE, &saved);
  return status;
}

TEST(CrashSafeFiles, FullDiskKeepsThePreviousTextFile) {
  const fs::path file = test::tempDir() / "path.txt";
  ASSERT_TRUE(writeTextFileAtomically(file, "old\n"));
  const Status status = withFullDisk([&] { return writeTextFileAtomically(file, std::string(100000, 'x')); });
  EXPECT_FALSE(status);
  EXPECT_THAT(status.message(), ::testing::HasSubstr("disk full"));
  EXPECT_EQ(readText(file), "old\n");
}

// Regression: cv::FileStorage ignored the failed writes and the truncated YAML replaced the
// old file with success reported.
TEST(CrashSafeFiles, FullDiskKeepsThePreviousYamlFile) {
  const fs::path file = test::tempDir() / "rig.yml";
  ASSERT_TRUE(writeYamlFile(file, [](cv::FileStorage& storage) {
    storage << "a" << 1;
    return Status::ok();
  }));
  const std::string old = readText(file);
  const cv::Mat big(100, 100, CV_64F, cv::Scalar(1.2345678901234));
  const Status status = withFullDisk([&] {
    return writeYamlFile(file, [&](cv::FileStorage& storage) {
      storage << "M" << big;
      return Status::ok();
    });
  });
  EXPECT_FALSE(status);
  EXPECT_THAT(status.message(), ::testing::HasSubstr("rig.yml"));
  EXPECT_EQ(readText(file), old);
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(file.parent_path())) ++entries;
  EXPECT_EQ(entries, 1) << "no temporary left behind";
}

TEST(CrashSafeFiles, FullDiskKeepsThePreviousPng) {
  const fs::path file = test::tempDir() / "overlay.png";
  ASSERT_TRUE(writePng(file, cv::Mat(4, 4, CV_8UC1, cv::Scalar(7))));
  const std::string old = readText(file);
  cv::Mat noise(400, 400, CV_8UC3);
  cv::randu(noise, 0, 256);
  const Status status = withFullDisk([&] { return writePng(file, noise); });
  EXPECT_FALSE(status);
  EXPECT_THAT(status.message(), ::testing::HasSubstr("overlay.png"));
  EXPECT_EQ(readText(file), old);
}

}  // namespace
}  // namespace seampilot
