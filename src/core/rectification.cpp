#include "seampilot/core/rectification.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace seampilot {

StereoRectifier::StereoRectifier(const StereoRig& rig) : rig_(rig) {
  const Status status = rig.validate();
  SP_CHECK(status.isOk(), "invalid stereo rig: ", status.message());
  SP_CHECK(rig.left.width > 0 && rig.left.height > 0, "the rig's image size must be known to rectify");
  rectification_ = rig.rectification ? *rig.rectification : rig.computeRectification();
  const cv::Size size(rig.left.width, rig.left.height);
  cv::initUndistortRectifyMap(rig.left.cameraMatrixCv(), rig.left.distortionCv(), rectification_.R1, rectification_.P1,
                              size, CV_32FC1, left_map_x_, left_map_y_);
  cv::initUndistortRectifyMap(rig.right.cameraMatrixCv(), rig.right.distortionCv(), rectification_.R2,
                              rectification_.P2, size, CV_32FC1, right_map_x_, right_map_y_);
}

Result<RectifiedPair> StereoRectifier::rectify(const cv::Mat& left, const cv::Mat& right) const {
  const cv::Size size(rig_.left.width, rig_.left.height);
  if (left.size() != size) {
    return Status::error(detail::concat("left image is ", left.cols, "x", left.rows, " but the rig is calibrated for ",
                                        size.width, "x", size.height));
  }
  if (right.size() != size) {
    return Status::error(detail::concat("right image is ", right.cols, "x", right.rows,
                                        " but the rig is calibrated for ", size.width, "x", size.height));
  }
  RectifiedPair pair;
  pair.rectification = rectification_;
  cv::remap(left, pair.left, left_map_x_, left_map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, pair.right, right_map_x_, right_map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  pair.left_map_x = left_map_x_;
  pair.left_map_y = left_map_y_;
  pair.right_map_x = right_map_x_;
  pair.right_map_y = right_map_y_;
  return pair;
}

namespace {
cv::Point2d mapPoint(const PinholeCamera& camera, const cv::Mat& rotation, const cv::Mat& projection,
                     const cv::Point2d& pixel) {
  std::vector<cv::Point2d> in{pixel}, out;
  cv::undistortPoints(in, out, camera.cameraMatrixCv(), camera.distortionCv(), rotation, projection,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  return out.front();
}
}  // namespace

cv::Point2d StereoRectifier::rectifiedFromLeft(const cv::Point2d& pixel) const {
  return mapPoint(rig_.left, rectification_.R1, rectification_.P1, pixel);
}

cv::Point2d StereoRectifier::rectifiedFromRight(const cv::Point2d& pixel) const {
  return mapPoint(rig_.right, rectification_.R2, rectification_.P2, pixel);
}

}  // namespace seampilot
