#include "seampilot/core/image_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"

namespace seampilot {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

void writeBytes(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << bytes;
}

std::string readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A grey gradient, so a decoder that got the layout wrong would not match it.
cv::Mat gradient() {
  cv::Mat image(48, 64, CV_8UC1);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u) image.at<uchar>(v, u) = static_cast<uchar>(3 * u + v);
  return image;
}

TEST(ImageFile, EverySupportedFormatIsDetectedAndDecoded) {
  const cv::Mat image = gradient();
  const std::vector<std::pair<std::string, ImageFileFormat>> formats = {
      {"png", ImageFileFormat::kPng}, {"tif", ImageFileFormat::kTiff},  {"bmp", ImageFileFormat::kBmp},
      {"pgm", ImageFileFormat::kPnm}, {"webp", ImageFileFormat::kWebp}, {"jpg", ImageFileFormat::kJpeg}};
  for (const auto& [extension, format] : formats) {
    const fs::path file = test::tempDir() / ("image." + extension);
    std::vector<int> parameters;
    if (extension == "webp") parameters = {cv::IMWRITE_WEBP_QUALITY, 101};  // lossless
    ASSERT_TRUE(cv::imwrite(file.string(), image, parameters)) << extension;
    EXPECT_EQ(detectImageFileFormat(readBytes(file).substr(0, 16)), format) << extension;
    auto read = readImageFile(file, cv::IMREAD_GRAYSCALE);
    ASSERT_TRUE(read) << extension << ": " << read.message();
    ASSERT_EQ(read->size(), image.size()) << extension;
    // JPEG is lossy: within a few grey levels; the others are exact.
    const double tolerance = extension == "jpg" ? 6.0 : 0.0;
    EXPECT_LE(cv::norm(*read, image, cv::NORM_INF), tolerance) << extension;
  }
}

TEST(ImageFile, FilesOfOtherKindsAreRefusedBeforeDecoding) {
  const fs::path dir = test::tempDir();
  writeBytes(dir / "nitf.ntf", "NITF02.10" + std::string(200, ' '));
  writeBytes(dir / "text.png", "not an image\n");
  writeBytes(dir / "gif.gif", "GIF89a" + std::string(32, '\0'));
  for (const char* name : {"nitf.ntf", "text.png", "gif.gif"}) {
    auto read = readImageFile(dir / name);
    ASSERT_FALSE(read) << name;
    EXPECT_THAT(read.message(), HasSubstr(name));
    EXPECT_THAT(read.message(), HasSubstr("not a PNG, JPEG, TIFF, BMP, PNM or WebP image"));
  }
  EXPECT_EQ(detectImageFileFormat("P5"), ImageFileFormat::kUnknown);    // too short to say
  EXPECT_EQ(detectImageFileFormat("P8\n"), ImageFileFormat::kUnknown);  // no such Netpbm
  EXPECT_EQ(detectImageFileFormat("RIFF1234WAVE"), ImageFileFormat::kUnknown);
}

TEST(ImageFile, MissingEmptyFolderAndTruncatedFilesNameTheCause) {
  const fs::path dir = test::tempDir();
  EXPECT_THAT(readImageFile(dir / "missing.png").message(), HasSubstr("missing.png: no such file"));
  EXPECT_THAT(readImageFile(dir).message(), HasSubstr("is a folder"));
  writeBytes(dir / "empty.png", "");
  EXPECT_THAT(readImageFile(dir / "empty.png").message(), HasSubstr("empty.png: empty file"));
  std::vector<uchar> png;
  cv::imencode(".png", gradient(), png);
  writeBytes(dir / "truncated.png", std::string(png.begin(), png.begin() + 40));
  EXPECT_THAT(readImageFile(dir / "truncated.png").message(), HasSubstr("truncated.png: not a readable image"));
}

// The corpus file that once reached GDAL's NITF driver (alloc-dealloc mismatch under ASan)
// and every other corpus input: refused or decoded, never thrown.
TEST(ImageFile, FuzzCorpusInputsGiveAnImageOrAMessage) {
  int refused = 0, decoded = 0;
  for (const auto& entry : fs::directory_iterator(test::sourceDir() / "tests/fuzz/corpus/image")) {
    auto read = readImageFile(entry.path());
    if (read) {
      EXPECT_FALSE(read->empty());
      ++decoded;
    } else {
      EXPECT_THAT(read.message(), HasSubstr(entry.path().filename().string()));
      ++refused;
    }
  }
  EXPECT_GT(refused + decoded, 10);
}

}  // namespace
}  // namespace seampilot
