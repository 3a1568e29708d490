#include "seampilot/gui/qt_utils.h"

#include <opencv2/imgproc.hpp>

#include "seampilot/core/error.h"

namespace seampilot::gui {

QImage qImageFromMat(const cv::Mat& image) {
  if (image.empty()) return {};
  SP_CHECK(image.depth() == CV_8U, "qImageFromMat needs an 8-bit image");
  switch (image.channels()) {
    case 1:
      return QImage(image.data, image.cols, image.rows, static_cast<qsizetype>(image.step), QImage::Format_Grayscale8)
          .copy();
    case 3: {
      cv::Mat rgb;
      cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
      return QImage(rgb.data, rgb.cols, rgb.rows, static_cast<qsizetype>(rgb.step), QImage::Format_RGB888).copy();
    }
    case 4: {
      cv::Mat rgba;
      cv::cvtColor(image, rgba, cv::COLOR_BGRA2RGBA);
      return QImage(rgba.data, rgba.cols, rgba.rows, static_cast<qsizetype>(rgba.step), QImage::Format_RGBA8888).copy();
    }
    default:
      SP_CHECK(false, "qImageFromMat: unsupported channel count ", image.channels());
  }
  return {};
}

}  // namespace seampilot::gui
