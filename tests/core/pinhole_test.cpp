#include "seampilot/core/pinhole.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <vector>

#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

PinholeCamera typicalCamera() {
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 534.1;
  camera.fy = 532.7;
  camera.cx = 322.5;
  camera.cy = 238.9;
  camera.distortion = {-0.28, 0.09, 0.0012, -0.0004, 0.02, 0, 0, 0};
  return camera;
}

std::vector<Eigen::Vector3d> pointsInView(const PinholeCamera& camera, int count) {
  std::vector<Eigen::Vector3d> points;
  while (static_cast<int>(points.size()) < count) {
    const double z = test::uniform(200, 2000);
    // Inside ~90 % of the field of view: distortion models are fitted there.
    const double u = test::uniform(0.05, 0.95) * camera.width, v = test::uniform(0.05, 0.95) * camera.height;
    points.emplace_back((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z);
  }
  return points;
}

TEST(Pinhole, ProjectAgreesWithOpenCv) {
  for (bool rational : {false, true}) {
    PinholeCamera camera = typicalCamera();
    if (rational) camera.distortion = {0.4, -0.1, 0.001, 0.002, 0.01, 0.7, -0.05, 0.02};
    const auto points = pointsInView(camera, 500);
    std::vector<cv::Point3d> cv_points;
    for (const auto& p : points) cv_points.emplace_back(p.x(), p.y(), p.z());
    std::vector<cv::Point2d> cv_pixels;
    cv::projectPoints(cv_points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera.cameraMatrixCv(), camera.distortionCv(),
                      cv_pixels);
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d pixel = camera.project(points[i]);
      ASSERT_NEAR(pixel.x(), cv_pixels[i].x, 1e-9);
      ASSERT_NEAR(pixel.y(), cv_pixels[i].y, 1e-9);
    }
  }
}

TEST(Pinhole, SkewEntersAsInSeed001Eq2) {
  PinholeCamera camera = typicalCamera();
  camera.distortion = {};
  camera.skew = 2.5;  // -alpha cot(theta) for theta slightly off 90 deg
  const Eigen::Vector3d point(30, -40, 500);
  const Eigen::Vector3d homogeneous = camera.cameraMatrix() * point;
  EXPECT_MATRIX_NEAR(camera.project(point), Eigen::Vector2d(homogeneous.head<2>() / homogeneous.z()), 1e-12);
}

TEST(Pinhole, UnprojectInvertsProject) {
  PinholeCamera camera = typicalCamera();
  camera.skew = 0.8;
  for (const auto& point : pointsInView(camera, 2000)) {
    const Eigen::Vector2d pixel = camera.project(point);
    const Eigen::Vector3d ray = camera.unproject(pixel);
    ASSERT_NEAR(ray.z(), 1.0, 0.0);
    ASSERT_TRUE(test::matricesNear(ray, Eigen::Vector3d(point / point.z()), 1e-10));
    ASSERT_TRUE(test::matricesNear(camera.project(ray * 700.0), pixel, 1e-8));
  }
}

TEST(Pinhole, UnprojectMatchesOpenCvIterativeUndistortion) {
  const PinholeCamera camera = typicalCamera();
  std::vector<cv::Point2d> pixels, normalized;
  for (int i = 0; i < 200; ++i) pixels.emplace_back(test::uniform(20, 620), test::uniform(20, 460));
  cv::undistortPoints(pixels, normalized, camera.cameraMatrixCv(), camera.distortionCv(), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector3d ray = camera.unproject({pixels[i].x, pixels[i].y});
    EXPECT_NEAR(ray.x(), normalized[i].x, 1e-7);
    EXPECT_NEAR(ray.y(), normalized[i].y, 1e-7);
  }
}

TEST(Pinhole, OpenCvMatricesRoundTrip) {
  const PinholeCamera camera = typicalCamera();
  const PinholeCamera back = PinholeCamera::fromOpenCv(camera.cameraMatrixCv(), camera.distortionCv(), {640, 480});
  EXPECT_EQ(back.fx, camera.fx);
  EXPECT_EQ(back.cy, camera.cy);
  EXPECT_EQ(back.distortion, camera.distortion);
  EXPECT_EQ(back.width, 640);
  // Four coefficients (k1 k2 p1 p2) and a transposed column vector are accepted.
  const PinholeCamera four =
      PinholeCamera::fromOpenCv(camera.cameraMatrixCv(), (cv::Mat_<double>(4, 1) << 0.1, 0.2, 0.3, 0.4), {640, 480});
  EXPECT_EQ(four.distortion[3], 0.4);
  EXPECT_EQ(four.distortion[4], 0.0);
}

TEST(Pinhole, BadArgumentsAreRejected) {
  const PinholeCamera camera = typicalCamera();
  EXPECT_THROW(camera.project({1, 2, 0}), ContractError);
  EXPECT_THROW(camera.project({1, 2, -5}), ContractError);
  EXPECT_THROW(PinholeCamera::fromOpenCv(cv::Mat::eye(2, 3, CV_64F), cv::Mat(), {640, 480}), ContractError);
  EXPECT_THROW(PinholeCamera::fromOpenCv(camera.cameraMatrixCv(), cv::Mat::zeros(1, 3, CV_64F), {640, 480}),
               ContractError);
  cv::Mat not_upper = camera.cameraMatrixCv();
  not_upper.at<double>(2, 0) = 0.5;
  EXPECT_THROW(PinholeCamera::fromOpenCv(not_upper, cv::Mat(), {640, 480}), ContractError);
}

TEST(Pinhole, ValidateNamesTheParameter) {
  PinholeCamera camera = typicalCamera();
  EXPECT_TRUE(camera.validate().isOk());
  camera.fx = -1;
  EXPECT_THAT(camera.validate().message(), HasSubstr("fx"));
  camera = typicalCamera();
  camera.cy = NAN;
  EXPECT_THAT(camera.validate().message(), HasSubstr("cy"));
  camera = typicalCamera();
  camera.distortion[2] = INFINITY;
  EXPECT_THAT(camera.validate().message(), HasSubstr("distortion[2]"));
  camera = typicalCamera();
  camera.width = 0;
  EXPECT_THAT(camera.validate().message(), HasSubstr("image_width"));
}

}  // namespace
}  // namespace seampilot
