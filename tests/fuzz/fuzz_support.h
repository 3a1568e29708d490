// Shared by the libFuzzer targets: loaders that read from a path get the input written to a
// file in a per-process scratch folder (overwritten every run, removed at exit), and a broken
// invariant aborts with a message so that libFuzzer keeps the input as a crasher.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace seampilot::fuzz {

inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "seampilot-fuzz-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) {
      std::perror("mkdtemp");
      std::abort();
    }
    std::atexit([] {
      std::error_code error;
      std::filesystem::remove_all(scratchDir(), error);
    });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

inline std::filesystem::path writeInput(const std::string& name, std::string_view bytes) {
  const std::filesystem::path file = scratchDir() / name;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "cannot write the fuzz input %s\n", file.c_str());
    std::abort();
  }
  return file;
}

inline std::string_view asText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what.c_str());
  std::abort();
}

}  // namespace seampilot::fuzz
