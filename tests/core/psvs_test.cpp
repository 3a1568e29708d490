#include "seampilot/core/psvs.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "seampilot/core/pinhole.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

PsvsParameters seedLikeRig(double l = 0.0, double m = 0.0) {
  PsvsParameters p;
  p.image_width = 512;
  p.image_height = 512;
  p.a_u = 1000;
  p.a_v = 1010;
  p.u_l0 = 160;
  p.u_r0 = 350;
  p.v_0 = 250;
  p.b = 80;
  p.l = l;
  p.m = m;
  return p;
}

Eigen::Vector3d randomScenePoint() {
  return {test::uniform(-80, 80), test::uniform(-80, 80), test::uniform(300, 600)};
}

TEST(Psvs, ExactRoundTripWithAndWithoutRefraction) {
  for (auto [l, m] : {std::pair{0.0, 0.0}, std::pair{1.7, 0.9}, std::pair{-2.0, 3.5}}) {
    const PsvsModel model(seedLikeRig(l, m));
    for (int i = 0; i < 5000; ++i) {
      const Eigen::Vector3d point = randomScenePoint();
      const auto pixels = model.project(point);
      ASSERT_TRUE(pixels.has_value());
      const auto back = model.triangulate(*pixels);
      ASSERT_TRUE(back.isOk()) << back.message();
      ASSERT_TRUE(test::matricesNear(*back, point, 1e-9)) << "l " << l << " m " << m;
    }
  }
}

TEST(Psvs, SeedFrameHasYUpAndIsConvertedExplicitly) {
  const PsvsModel model(seedLikeRig());
  // A point above the optical axis (seed y > 0, OpenCV y < 0) images above v_0 (smaller row).
  const Eigen::Vector3d seed_point(0, 20, 400);
  const Eigen::Vector3d camera_point = PsvsModel::cameraFromSeed(seed_point);
  EXPECT_EQ(camera_point.y(), -20);
  const auto pixels = model.project(camera_point);
  ASSERT_TRUE(pixels);
  EXPECT_LT(pixels->right.y(), 250);
  EXPECT_LT(pixels->left.y(), 250);
  const auto seed_back = model.triangulateSeed(*pixels);
  ASSERT_TRUE(seed_back);
  EXPECT_MATRIX_NEAR(*seed_back, seed_point, 1e-9);
  EXPECT_MATRIX_NEAR(PsvsModel::seedFromCamera(camera_point), seed_point, 0.0);
}

TEST(Psvs, OpenCvFrameIsRightHanded) {
  // In the OpenCV camera frame x (image right) cross y (image down) = z (forward). Turning
  // a point about +z by +90 deg (right-handed) moves it from image-right to image-down.
  const PsvsModel model(seedLikeRig());
  const Eigen::Vector3d right_of_axis(30, 0, 400);
  const Eigen::Vector3d turned = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) * right_of_axis;
  EXPECT_MATRIX_NEAR(Eigen::Vector3d::UnitX().cross(Eigen::Vector3d::UnitY()), Eigen::Vector3d::UnitZ(), 0.0);
  const auto pixels = model.project(turned + model.rightCentre().cwiseProduct(Eigen::Vector3d(1, 0, 0)));
  ASSERT_TRUE(pixels);
  EXPECT_NEAR(pixels->right.x(), 350, 1e-9);  // on the right camera's vertical through u_r0
  EXPECT_GT(pixels->right.y(), 250);          // below the centre row
}

TEST(Psvs, WithoutRefractionItIsAParallelStereoRig) {
  // l = m = 0: eq. 9 reduces to z = b a_u / d - b/2, two pinholes at (+-b/2, 0, -b/2).
  const PsvsParameters p = seedLikeRig();
  const PsvsModel model(p);
  PinholeCamera left, right;
  left.width = right.width = p.image_width;
  left.height = right.height = p.image_height;
  left.fx = right.fx = p.a_u;
  left.fy = right.fy = p.a_v;
  left.cx = p.u_l0;
  right.cx = p.u_r0;
  left.cy = right.cy = p.v_0;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d point = randomScenePoint();
    const auto pixels = model.project(point);
    ASSERT_TRUE(pixels);
    EXPECT_MATRIX_NEAR(pixels->left, left.project(point - Eigen::Vector3d(-p.b / 2, 0, -p.b / 2)), 1e-9);
    EXPECT_MATRIX_NEAR(pixels->right, right.project(point - Eigen::Vector3d(p.b / 2, 0, -p.b / 2)), 1e-9);
    EXPECT_NEAR(point.z(), p.b * p.a_u / model.disparity(*pixels) - p.b / 2, 1e-9);
  }
}

TEST(Psvs, ProjectionMatricesReproduceProject) {
  const PsvsModel model(seedLikeRig(1.2, -0.7));
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d point = randomScenePoint();
    const auto pixels = model.project(point);
    ASSERT_TRUE(pixels);
    const Eigen::Vector3d left = model.leftProjection() * point.homogeneous();
    const Eigen::Vector3d right = model.rightProjection() * point.homogeneous();
    EXPECT_MATRIX_NEAR(Eigen::Vector2d(left.head<2>() / left.z()), pixels->left, 1e-9);
    EXPECT_MATRIX_NEAR(Eigen::Vector2d(right.head<2>() / right.z()), pixels->right, 1e-9);
  }
}

TEST(Psvs, DepthSigmaIsZSquaredOverFB) {
  const PsvsModel model(seedLikeRig());
  const Eigen::Vector3d point(0, 0, 400 - 40);  // Z' = z + b/2 = 400
  const auto pixels = model.project(point);
  ASSERT_TRUE(pixels);
  // dZ'/dd = Z'^2 / (a_u b) = 400^2 / 80000 = 2 mm per px.
  EXPECT_NEAR(model.depthSigma(*pixels, 0.1), 0.2, 1e-9);
}

TEST(Psvs, NonPositiveDisparityIsAnError) {
  const PsvsModel model(seedLikeRig());
  PsvsPixelPair pixels{{160, 250}, {350, 250}};  // zero disparity
  auto result = model.triangulate(pixels);
  ASSERT_FALSE(result);
  EXPECT_THAT(result.message(), HasSubstr("disparity"));
  pixels.left.x() = 100;  // negative
  EXPECT_FALSE(model.triangulate(pixels));
  EXPECT_FALSE(model.project({0, 0, -100}).has_value());
}

TEST(Psvs, ValidateNamesTheKey) {
  for (const char* key : {"a_u", "a_v", "b", "image_width", "u_l0", "l"}) {
    PsvsParameters p = seedLikeRig();
    const std::string name = key;
    if (name == "a_u") p.a_u = 0;
    if (name == "a_v") p.a_v = -3;
    if (name == "b") p.b = 0;
    if (name == "image_width") p.image_width = -1;
    if (name == "u_l0") p.u_l0 = NAN;
    if (name == "l") p.l = INFINITY;
    const Status status = p.validate();
    ASSERT_FALSE(status) << key;
    EXPECT_THAT(status.message(), HasSubstr(key));
    EXPECT_THROW(PsvsModel{p}, ContractError);
  }
  EXPECT_TRUE(seedLikeRig().validate());
}

}  // namespace
}  // namespace seampilot
