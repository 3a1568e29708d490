#include "seampilot/core/stereo_rig.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "seampilot/core/correspondence.h"
#include "seampilot/core/rectification.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

StereoRig parallelRig() {
  StereoRig rig;
  for (PinholeCamera* camera : {&rig.left, &rig.right}) {
    camera->width = 640;
    camera->height = 480;
    camera->fx = camera->fy = 800;
    camera->cx = 320;
    camera->cy = 240;
  }
  rig.right_from_left = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-100, 0, 0));
  return rig;
}

TEST(StereoRig, ValidatesAndNamesTheProblem) {
  StereoRig rig = parallelRig();
  EXPECT_TRUE(rig.validate());
  EXPECT_DOUBLE_EQ(rig.baseline(), 100);
  rig.right.width = 320;
  EXPECT_THAT(rig.validate().message(), HasSubstr("right image is 320x480"));
  rig = parallelRig();
  rig.right_from_left.translation().setZero();
  EXPECT_THAT(rig.validate().message(), HasSubstr("baseline"));
  rig = parallelRig();
  rig.left.fx = 0;
  EXPECT_THAT(rig.validate().message(), HasSubstr("left camera (M1/D1): fx"));
  // stereo_calib files carry no size: 0 x 0 passes, a half-known size does not.
  rig = parallelRig();
  rig.left.width = rig.left.height = rig.right.width = rig.right.height = 0;
  EXPECT_TRUE(rig.validate()) << rig.validate().message();
  rig.left.width = 640;
  EXPECT_FALSE(rig.validate());
}

TEST(StereoRig, ProjectionsAndRectifiedTriangulationAgree) {
  StereoRig rig = parallelRig();
  rig.right_from_left =
      makeIsometry(Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitY()).toRotationMatrix(), Eigen::Vector3d(-100, 2, 1));
  const StereoRectifier rectifier(rig);
  const RectifiedStereoGeometry geometry(rectifier.rectification());
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d point(test::uniform(-100, 100), test::uniform(-80, 80), test::uniform(500, 1500));
    const Eigen::Vector3d left_h = rig.leftProjection() * point.homogeneous();
    const Eigen::Vector3d right_h = rig.rightProjection() * point.homogeneous();
    const cv::Point2d left(left_h.x() / left_h.z(), left_h.y() / left_h.z());
    const cv::Point2d right(right_h.x() / right_h.z(), right_h.y() / right_h.z());
    const cv::Point2d left_rectified = rectifier.rectifiedFromLeft(left);
    const cv::Point2d right_rectified = rectifier.rectifiedFromRight(right);
    EXPECT_NEAR(left_rectified.y, right_rectified.y, 1e-6);  // rows are epipolar lines
    auto triangulated = geometry.triangulate(ViewRole::kLeft, left_rectified, right_rectified);
    ASSERT_TRUE(triangulated);
    EXPECT_MATRIX_NEAR(triangulated->camera_point, point, 1e-6 * point.norm());
  }
}

}  // namespace
}  // namespace seampilot
