// Where core types meet Qt types (COLMAP's qt_utils): cv::Mat <-> QImage.
#pragma once

#include <QImage>
#include <opencv2/core.hpp>

namespace seampilot::gui {

// 8-bit grey or BGR(A) Mat to a QImage that owns a copy of the pixels.
QImage qImageFromMat(const cv::Mat& image);

}  // namespace seampilot::gui
