#include "test_support.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>

namespace seampilot::test {

std::mt19937_64& rng() {
  static std::mt19937_64 generator;
  return generator;
}

double uniform(double low, double high) {
  return std::uniform_real_distribution<double>(low, high)(rng());
}

double gaussian(double sigma) {
  return std::normal_distribution<double>(0.0, sigma)(rng());
}

std::filesystem::path sourceDir() {
  return SEAMPILOT_SOURCE_DIR;
}

std::filesystem::path sharedDataDir() {
  if (const char* override_dir = std::getenv("SEAMPILOT_SHARED_DATA")) return override_dir;
  return SEAMPILOT_SHARED_DATA_DIR;
}

namespace {
std::filesystem::path& currentTempDir() {
  static std::filesystem::path dir;
  return dir;
}
}  // namespace

std::filesystem::path tempDir() {
  auto& dir = currentTempDir();
  if (dir.empty()) {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info ? std::string(info->test_suite_name()) + "_" + info->name() : "test";
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    dir = std::filesystem::temp_directory_path() /
          ("seampilot_" + name + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  return dir;
}

void resetTempDir() {
  auto& dir = currentTempDir();
  if (!dir.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
    dir.clear();
  }
}

}  // namespace seampilot::test
