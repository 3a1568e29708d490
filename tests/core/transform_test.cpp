#include "seampilot/core/transform.h"

#include <gtest/gtest.h>

#include "seampilot/core/error.h"
#include "test_support.h"

namespace seampilot {
namespace {

Isometry3 randomPose() {
  Eigen::Quaterniond q(test::gaussian(1), test::gaussian(1), test::gaussian(1), test::gaussian(1));
  return makeIsometry(q.normalized().toRotationMatrix(),
                      Eigen::Vector3d(test::uniform(-500, 500), test::uniform(-500, 500), test::uniform(-500, 500)));
}

TEST(Transform, ChainMapsAPointThroughFlangeAndCamera) {
  // Camera 100 mm along the flange's z; flange 1 m above the world origin, pointing down.
  const Isometry3 flange_from_camera = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 100));
  Eigen::Matrix3d pointing_down;
  pointing_down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Isometry3 world_from_flange = makeIsometry(pointing_down, Eigen::Vector3d(0, 0, 1000));
  const Isometry3 camera_from_point = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(10, 20, 400));
  const Isometry3 world_from_point = worldFromPoint(world_from_flange, flange_from_camera, camera_from_point);
  // z: 1000 - (100 + 400) = 500; y flips.
  EXPECT_MATRIX_NEAR(world_from_point.translation(), Eigen::Vector3d(10, -20, 500), 1e-12);
  EXPECT_MATRIX_NEAR(world_from_point.linear(), pointing_down, 1e-15);
}

TEST(Transform, ChainIsAssociativeAndInverts) {
  for (int i = 0; i < 100; ++i) {
    const Isometry3 a = randomPose(), b = randomPose(), c = randomPose();
    const Isometry3 chain = worldFromPoint(a, b, c);
    EXPECT_MATRIX_NEAR((chain.inverse() * a * b * c).matrix(), Eigen::Matrix4d::Identity(), 1e-9);
  }
}

TEST(Transform, RejectsNonRotations) {
  Eigen::Matrix3d scaled = 1.01 * Eigen::Matrix3d::Identity();
  EXPECT_FALSE(isRotation(scaled));
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1;
  EXPECT_FALSE(isRotation(reflection));
  EXPECT_THROW(makeIsometry(reflection, Eigen::Vector3d::Zero()), ContractError);
  EXPECT_THROW(makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, NAN, 0)), ContractError);
  Eigen::Matrix3d not_finite = Eigen::Matrix3d::Identity();
  not_finite(0, 1) = INFINITY;
  EXPECT_FALSE(isRotation(not_finite));
}

TEST(Transform, NearestRotationRepairsRoundedMatrices) {
  const Isometry3 pose = randomPose();
  Eigen::Matrix3d rounded = (pose.linear() * 1e4).array().round() / 1e4;
  EXPECT_FALSE(isRotation(rounded, 1e-9));
  const Eigen::Matrix3d repaired = nearestRotation(rounded);
  EXPECT_TRUE(isRotation(repaired, 1e-12));
  EXPECT_LT(rotationDistance(repaired, pose.linear()), 1e-4);
  // A reflection is projected to a proper rotation, never to a mirror.
  EXPECT_TRUE(isRotation(nearestRotation(-Eigen::Matrix3d::Identity()), 1e-12));
}

TEST(Transform, RotationDistanceIsTheAngle) {
  const Eigen::Matrix3d a = Eigen::AngleAxisd(0.25, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(rotationDistance(Eigen::Matrix3d::Identity(), a), 0.25, 1e-15);
  EXPECT_NEAR(rotationDistance(a, a), 0.0, 1e-15);
  EXPECT_NEAR(radToDeg(degToRad(33.0)), 33.0, 1e-13);
}

}  // namespace
}  // namespace seampilot
