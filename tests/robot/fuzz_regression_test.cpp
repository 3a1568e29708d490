// Replays the robot fuzz targets' committed inputs (tests/fuzz/regressions/<target>/ crashers
// and the minimised tests/fuzz/corpus/<target>/) through the same entry points as
// tests/fuzz/{ddcmp,alter,path_file}_fuzz.cpp, in the normal build: nothing throws and the
// fuzzers' invariants hold.
#include <gtest/gtest.h>

#include <fstream>

#include "seampilot/robot/alter_protocol.h"
#include "seampilot/robot/ddcmp.h"
#include "seampilot/robot/ddcmp_link.h"
#include "seampilot/robot/motion.h"
#include "test_support.h"

namespace seampilot::robot {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> fuzzInputs(const std::string& target) {
  std::vector<fs::path> files;
  for (const char* kind : {"regressions", "corpus"}) {
    const fs::path dir = test::sourceDir() / "tests/fuzz" / kind / target;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_regular_file()) files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

Bytes readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(FuzzRegression, AlterInputsDecodeAndReencode) {
  const auto codec = makeProjectAlterCodec();
  const auto files = fuzzInputs("alter");
  ASSERT_FALSE(files.empty());
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const Bytes bytes = readBytes(file);
    EXPECT_NO_THROW((void)codec->decodeHost(bytes));
    auto controller = codec->decodeController(bytes);
    if (!controller) continue;
    // Found by alter_fuzz: a field of INT32_MIN steps decoded but did not encode.
    Bytes again;
    ASSERT_NO_THROW(again = codec->encode(*controller));
    EXPECT_TRUE(codec->decodeController(again));
  }
}

TEST(FuzzRegression, AlterInt32MinFieldsEncode) {
  const auto codec = makeProjectAlterCodec();
  const Bytes bytes = readBytes(test::sourceDir() / "tests/fuzz/regressions/alter/int32_min_joint");
  auto decoded = codec->decodeController(bytes);
  ASSERT_TRUE(decoded) << decoded.message();
  Bytes again;
  ASSERT_NO_THROW(again = codec->encode(*decoded));  // threw ContractError before the fix
  auto twice = codec->decodeController(again);
  ASSERT_TRUE(twice) << twice.message();
  const auto& first = std::get<StatusMessage>(*decoded);
  const auto& second = std::get<StatusMessage>(*twice);
  EXPECT_EQ(first.joints, second.joints);  // INT32_MIN steps in, INT32_MIN steps out
}

TEST(FuzzRegression, DdcmpInputsDecode) {
  const auto files = fuzzInputs("ddcmp");
  ASSERT_FALSE(files.empty());
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const Bytes bytes = readBytes(file);
    if (bytes.empty()) continue;
    const std::size_t max_payload = 1 + bytes[0] % 64 * 8;  // as ddcmp_fuzz.cpp
    ddcmp::Decoder decoder(max_payload);
    decoder.feed(std::span<const std::uint8_t>(bytes).subspan(1));
    while (auto event = decoder.next()) {
      if (event->kind == ddcmp::DecodeEvent::Kind::kData) {
        EXPECT_GE(event->data.payload.size(), 1u);
        EXPECT_LE(event->data.payload.size(), max_payload);
      }
    }
    ddcmp::Link link;
    link.start(TimePoint{});
    EXPECT_NO_THROW(link.receive(std::span<const std::uint8_t>(bytes).subspan(1), TimePoint{}));
    (void)link.takeOutput();
  }
}

TEST(FuzzRegression, PathFileInputsRead) {
  const auto files = fuzzInputs("path_file");
  ASSERT_FALSE(files.empty());
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    std::vector<int> lines;
    Result<std::vector<Isometry3>> points = Status::error("not read");
    ASSERT_NO_THROW(points = readPathFile(file, &lines));
    if (!points) {
      EXPECT_NE(points.message().find(file.string()), std::string::npos) << points.message();
      continue;
    }
    EXPECT_EQ(lines.size(), points->size());
    for (const Isometry3& pose : *points) EXPECT_TRUE(pose.matrix().allFinite());
  }
}

}  // namespace
}  // namespace seampilot::robot
