#include "seampilot/core/moved_camera.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "seampilot/core/triangulation.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

PinholeCamera camera() {
  PinholeCamera c;
  c.width = 1280;
  c.height = 1024;
  c.fx = 1800;
  c.fy = 1795;
  c.cx = 650;
  c.cy = 505;
  return c;
}

Isometry3 rotationAbout(const Eigen::Vector3d& axis, double degrees, const Eigen::Vector3d& translation) {
  return makeIsometry(Eigen::AngleAxisd(degToRad(degrees), axis.normalized()).toRotationMatrix(), translation);
}

struct Scene {
  Isometry3 world_from_flange_first;
  Isometry3 world_from_flange_second;
  Isometry3 flange_from_camera;
};

// Flange above a plate at z = 0, pointing down; the camera 60 mm beside and 80 mm ahead of
// the flange, tilted 3 deg; between the captures the robot moves 90 mm along world x,
// 10 mm up and turns 6 deg about world y (a verged pair).
Scene scene() {
  Scene s;
  s.world_from_flange_first = rotationAbout(Eigen::Vector3d::UnitX(), 180, Eigen::Vector3d(700, -20, 420));
  const Isometry3 move = rotationAbout(Eigen::Vector3d::UnitY(), 6, Eigen::Vector3d(90, 0, 10));
  s.world_from_flange_second = Isometry3(Eigen::Translation3d(s.world_from_flange_first.translation())) * move *
                               Isometry3(Eigen::Translation3d(-s.world_from_flange_first.translation())) *
                               s.world_from_flange_first;
  s.flange_from_camera = rotationAbout(Eigen::Vector3d(1, 1, 0), 3, Eigen::Vector3d(0, 60, 80));
  return s;
}

TEST(MovedCamera, TriangulatesASynthesizedPairBackToTheWorldPoints) {
  const Scene s = scene();
  auto moved = movedCameraRig(camera(), s.world_from_flange_first, s.world_from_flange_second, s.flange_from_camera);
  ASSERT_TRUE(moved) << moved.message();
  const Isometry3 first_camera_from_world = (s.world_from_flange_first * s.flange_from_camera).inverse();
  const Isometry3 second_camera_from_world = (s.world_from_flange_second * s.flange_from_camera).inverse();
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d world_point(test::uniform(650, 850), test::uniform(-60, 60), test::uniform(-5, 5));
    const Eigen::Vector2d left_pixel = camera().project(first_camera_from_world * world_point);
    const Eigen::Vector2d right_pixel = camera().project(second_camera_from_world * world_point);
    const Eigen::Vector3d left_point =
        triangulateLinear(moved->rig.leftProjection(), moved->rig.rightProjection(), left_pixel, right_pixel);
    EXPECT_MATRIX_NEAR(moved->world_from_left_camera * left_point, world_point, 1e-6);
  }
}

TEST(MovedCamera, RightFromLeftMatchesTheTwoCameraPoses) {
  const Scene s = scene();
  const Isometry3 right_from_left =
      movedCameraRightFromLeft(s.world_from_flange_first, s.world_from_flange_second, s.flange_from_camera);
  // A point 300 mm in front of the first camera, seen from both camera poses.
  const Eigen::Vector3d left_point(12, -7, 300);
  const Eigen::Vector3d world_point = s.world_from_flange_first * s.flange_from_camera * left_point;
  const Eigen::Vector3d right_point = (s.world_from_flange_second * s.flange_from_camera).inverse() * world_point;
  EXPECT_MATRIX_NEAR(right_from_left * left_point, right_point, 1e-9);
  // The baseline is the distance between the two optical centres in the world.
  const double centres = ((s.world_from_flange_first * s.flange_from_camera).translation() -
                          (s.world_from_flange_second * s.flange_from_camera).translation())
                             .norm();
  EXPECT_NEAR(right_from_left.translation().norm(), centres, 1e-9);
  EXPECT_GT(centres, 80.0);
}

TEST(MovedCamera, IdenticalPosesAreRefusedWithTheBaseline) {
  const Scene s = scene();
  auto moved = movedCameraRig(camera(), s.world_from_flange_first, s.world_from_flange_first, s.flange_from_camera);
  ASSERT_FALSE(moved);
  EXPECT_THAT(moved.message(), HasSubstr("below the minimum baseline of 1 mm"));
  // A turn about the optical centre alone gives no baseline either.
  const Isometry3 world_from_camera = s.world_from_flange_first * s.flange_from_camera;
  const Isometry3 turn = world_from_camera * rotationAbout(Eigen::Vector3d::UnitY(), 10, Eigen::Vector3d::Zero()) *
                         world_from_camera.inverse();
  auto turned =
      movedCameraRig(camera(), s.world_from_flange_first, turn * s.world_from_flange_first, s.flange_from_camera);
  ASSERT_FALSE(turned);
  EXPECT_THAT(turned.message(), HasSubstr("move the camera by"));
}

TEST(MovedCamera, BadInputsAreNamed) {
  const Scene s = scene();
  Isometry3 sheared = s.world_from_flange_second;
  sheared.linear()(0, 1) += 0.01;
  EXPECT_THAT(movedCameraRig(camera(), s.world_from_flange_first, sheared, s.flange_from_camera).message(),
              HasSubstr("second flange pose W_T_F2"));
  Isometry3 bad_hand_eye = s.flange_from_camera;
  bad_hand_eye.linear() *= 2.0;
  EXPECT_THAT(movedCameraRig(camera(), s.world_from_flange_first, s.world_from_flange_second, bad_hand_eye).message(),
              HasSubstr("hand-eye F_T_C"));
  Isometry3 not_finite = s.world_from_flange_first;
  not_finite.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(movedCameraRig(camera(), not_finite, s.world_from_flange_second, s.flange_from_camera).message(),
              HasSubstr("first flange pose W_T_F1 is not finite"));
  PinholeCamera no_focal = camera();
  no_focal.fx = 0;
  EXPECT_THAT(
      movedCameraRig(no_focal, s.world_from_flange_first, s.world_from_flange_second, s.flange_from_camera).message(),
      HasSubstr("moved-camera rig: left camera"));
  EXPECT_THROW(
      (void)movedCameraRig(camera(), s.world_from_flange_first, s.world_from_flange_second, s.flange_from_camera, 0.0),
      ContractError);
}

}  // namespace
}  // namespace seampilot
