// Reading image files. Every image the application loads goes through readImageFile: the
// file's first bytes must say PNG, JPEG, TIFF, BMP, PNM (PGM/PPM/PBM) or WebP before OpenCV
// decodes it. Anything else is refused with a message, so a file of another kind never reaches
// the dozens of GDAL drivers cv::imread tries on unknown data (a corrupt file in one of them
// freed memory with the wrong deallocator under ASan; docs/reliability.md).
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "seampilot/core/error.h"

namespace seampilot {

enum class ImageFileFormat { kUnknown, kPng, kJpeg, kTiff, kBmp, kPnm, kWebp };

// The format the first bytes of `header` announce (kUnknown for none of the above).
ImageFileFormat detectImageFileFormat(const std::string& header);

// The decoded image (cv::imread with `imread_flags`). Errors name the file: missing, a
// folder, unreadable, not one of the formats above, or corrupt / truncated (OpenCV decoded
// nothing or threw).
Result<cv::Mat> readImageFile(const std::filesystem::path& file, int imread_flags = cv::IMREAD_UNCHANGED);

}  // namespace seampilot
