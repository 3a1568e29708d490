// Rectifying a two-camera pair so that the correspondence scans rows (seed 000 §2.2
// with an ordinary stereo rig): cv::stereoRectify + cv::initUndistortRectifyMap.
#pragma once

#include <opencv2/core.hpp>

#include "seampilot/core/stereo_rig.h"

namespace seampilot {

struct RectifiedPair {
  StereoRectification rectification;
  cv::Mat left, right;                                       // rectified images (same type as the inputs)
  cv::Mat left_map_x, left_map_y, right_map_x, right_map_y;  // CV_32F remap tables
};

class StereoRectifier {
 public:
  // Uses the rig's stored rectification when it has one, else computes it. The rig's
  // image size must be set. Throws ContractError on an invalid rig.
  explicit StereoRectifier(const StereoRig& rig);

  const StereoRectification& rectification() const { return rectification_; }
  // Both images must have the rig's size (an error names the image otherwise).
  Result<RectifiedPair> rectify(const cv::Mat& left, const cv::Mat& right) const;
  // A pixel of the original left (right) image in the rectified left (right) image.
  cv::Point2d rectifiedFromLeft(const cv::Point2d& pixel) const;
  cv::Point2d rectifiedFromRight(const cv::Point2d& pixel) const;

 private:
  StereoRig rig_;
  StereoRectification rectification_;
  cv::Mat left_map_x_, left_map_y_, right_map_x_, right_map_y_;
};

}  // namespace seampilot
