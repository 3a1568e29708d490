#include "seampilot/core/image_file.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

namespace seampilot {

namespace {
bool startsWith(const std::string& text, const std::string& prefix) {
  return text.size() >= prefix.size() && text.compare(0, prefix.size(), prefix) == 0;
}
}  // namespace

ImageFileFormat detectImageFileFormat(const std::string& header) {
  using namespace std::string_literals;
  if (startsWith(header, "\x89PNG\r\n\x1a\n"s)) return ImageFileFormat::kPng;
  if (startsWith(header, "\xff\xd8\xff"s)) return ImageFileFormat::kJpeg;
  if (startsWith(header, "II*\0"s) || startsWith(header, "MM\0*"s)) return ImageFileFormat::kTiff;
  if (startsWith(header, "BM"s) && header.size() >= 14) return ImageFileFormat::kBmp;
  // Netpbm: P1..P7 followed by white space.
  if (header.size() >= 3 && header[0] == 'P' && header[1] >= '1' && header[1] <= '7' &&
      std::isspace(static_cast<unsigned char>(header[2]))) {
    return ImageFileFormat::kPnm;
  }
  if (header.size() >= 12 && startsWith(header, "RIFF"s) && header.compare(8, 4, "WEBP") == 0)
    return ImageFileFormat::kWebp;
  return ImageFileFormat::kUnknown;
}

Result<cv::Mat> readImageFile(const std::filesystem::path& file, int imread_flags) {
  const std::string name = file.string();
  std::error_code error;
  const auto status = std::filesystem::status(file, error);
  if (!std::filesystem::exists(status)) return Status::error(name + ": no such file");
  if (std::filesystem::is_directory(status)) return Status::error(name + ": is a folder, not an image file");
  std::ifstream in(file, std::ios::binary);
  if (!in) return Status::error(name + ": cannot open for reading");
  std::string header(16, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header.size()));
  header.resize(static_cast<size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  if (header.empty()) return Status::error(name + ": empty file, not an image");
  if (detectImageFileFormat(header) == ImageFileFormat::kUnknown)
    return Status::error(name + ": not a PNG, JPEG, TIFF, BMP, PNM or WebP image");
  cv::Mat image;
  try {
    image = cv::imread(name, imread_flags);
  } catch (const cv::Exception& e) {
    return Status::error(name + ": cannot decode the image: " + e.what());
  }
  if (image.empty()) return Status::error(name + ": not a readable image (corrupt or truncated)");
  return image;
}

}  // namespace seampilot
