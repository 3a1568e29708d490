#include "seampilot/core/stereo_rig.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace seampilot {

Status StereoRig::validate() const {
  // stereo_calib's files carry no image size: 0 x 0 means "not known yet", and then only
  // the geometry is checked (the caller fills the size from the images).
  const bool size_unknown = left.width == 0 && left.height == 0 && right.width == 0 && right.height == 0;
  PinholeCamera left_checked = left, right_checked = right;
  if (size_unknown) left_checked.width = left_checked.height = right_checked.width = right_checked.height = 1;
  if (Status s = left_checked.validate(); !s) return Status::error("left camera (M1/D1): " + s.message());
  if (Status s = right_checked.validate(); !s) return Status::error("right camera (M2/D2): " + s.message());
  if (left.width != right.width || left.height != right.height) {
    return Status::error(detail::concat("left image is ", left.width, "x", left.height, " but right image is ",
                                        right.width, "x", right.height));
  }
  if (!isRotation(right_from_left.linear(), 1e-6)) return Status::error("R is not a rotation (orthonormal, det +1)");
  if (!right_from_left.translation().allFinite()) return Status::error("T is not finite");
  if (baseline() < 1e-6) return Status::error(detail::concat("T: baseline ", baseline(), " mm must be > 0"));
  return Status::ok();
}

StereoRectification StereoRig::computeRectification() const {
  const Status status = validate();
  SP_CHECK(status.isOk(), status.message());
  cv::Mat rotation, translation;
  cv::eigen2cv(Eigen::Matrix3d(right_from_left.linear()), rotation);
  cv::eigen2cv(Eigen::Vector3d(right_from_left.translation()), translation);
  StereoRectification rectification;
  cv::stereoRectify(left.cameraMatrixCv(), left.distortionCv(), right.cameraMatrixCv(), right.distortionCv(),
                    cv::Size(left.width, left.height), rotation, translation, rectification.R1, rectification.R2,
                    rectification.P1, rectification.P2, rectification.Q, cv::CALIB_ZERO_DISPARITY, 0.0);
  return rectification;
}

Eigen::Matrix<double, 3, 4> StereoRig::leftProjection() const {
  Eigen::Matrix<double, 3, 4> extrinsic;
  extrinsic << Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero();
  return left.cameraMatrix() * extrinsic;
}

Eigen::Matrix<double, 3, 4> StereoRig::rightProjection() const {
  return right.cameraMatrix() * right_from_left.matrix().topRows<3>();
}

}  // namespace seampilot
