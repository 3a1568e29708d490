#include "seampilot/core/dlt.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "random_cameras.h"
#include "seampilot/core/transform.h"
#include "test_support.h"

namespace seampilot {
namespace {

using test::gaussian;
using test::RandomCamera;
using test::uniform;

// The seed's calibration rig: 30 targets spread through a 600 x 400 x 300 mm box.
std::vector<Eigen::Vector3d> boxTargets(int count = 30) {
  std::vector<Eigen::Vector3d> targets;
  for (int i = 0; i < count; ++i) {
    targets.emplace_back(uniform(-300, 300), uniform(-200, 200), uniform(-150, 150));
  }
  return targets;
}

// A camera 0.9-1.4 m from the box centre (the seed's 500-1500 mm working range), looking at
// it from a random direction; the targets then span ~700 px of the image.
RandomCamera randomCameraAtBox(const Eigen::Matrix3d& camera_matrix) {
  const Eigen::Vector3d centre = uniform(900.0, 1400.0) * test::randomUnitVector();
  return test::lookAtCamera(camera_matrix, centre, Eigen::Vector3d(uniform(-50, 50), uniform(-50, 50), 0));
}

std::vector<Eigen::Vector2d> projectAll(const RandomCamera& camera, const std::vector<Eigen::Vector3d>& points,
                                        double sigma_px = 0.0) {
  std::vector<Eigen::Vector2d> pixels;
  for (const auto& point : points) {
    pixels.push_back(camera.project(point) + Eigen::Vector2d(gaussian(sigma_px), gaussian(sigma_px)));
  }
  return pixels;
}

// K with the seed's parametrisation (eq. 2).
Eigen::Matrix3d seedCameraMatrix(double alpha, double beta, double theta, double u0, double v0) {
  Eigen::Matrix3d k;
  k << alpha, -alpha / std::tan(theta), u0, 0, beta / std::sin(theta), v0, 0, 0, 1;
  return k;
}

void expectRecovers(const DltCalibration& calibration, const RandomCamera& camera, double relative_tolerance) {
  const double focal = camera.camera_matrix(0, 0);
  EXPECT_MATRIX_NEAR(calibration.camera_matrix, camera.camera_matrix, relative_tolerance * focal);
  EXPECT_MATRIX_NEAR(calibration.rotation, camera.rotation, relative_tolerance);
  EXPECT_MATRIX_NEAR(calibration.translation, camera.translation, relative_tolerance * camera.translation.norm());
  EXPECT_TRUE(isRotation(calibration.rotation, 1e-9));
}

TEST(Dlt, NoiseFreeNonPlanarRigsRecoverKRt) {
  for (int trial = 0; trial < 30; ++trial) {
    const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix(3.0));
    const auto targets = boxTargets();
    const auto calibration = calibrateDlt(targets, projectAll(camera, targets));
    ASSERT_TRUE(calibration) << calibration.message();
    SCOPED_TRACE(trial);
    expectRecovers(*calibration, camera, 1e-6);
    EXPECT_LT(calibration->rms_reprojection_px, 1e-6);
    ASSERT_EQ(calibration->per_point_error_px.size(), targets.size());
    EXPECT_LT(*std::max_element(calibration->per_point_error_px.begin(), calibration->per_point_error_px.end()), 1e-6);
    // The stored P is K [R | t] with |p3| = 1.
    ProjectionMatrix rebuilt;
    rebuilt << calibration->camera_matrix * calibration->rotation,
        calibration->camera_matrix * calibration->translation;
    EXPECT_MATRIX_NEAR(calibration->projection, rebuilt, 1e-9 * calibration->projection.cwiseAbs().maxCoeff());
    EXPECT_NEAR((calibration->projection.block<1, 3>(2, 0).norm()), 1.0, 1e-12);
  }
}

// 0.1 px noise on 30 targets: the residual of an 11-parameter fit to 60 coordinates has
// RMS (per point, 2D) sigma sqrt(2 (60 - 11) / 60) = 0.128 px; averaged over 40 rigs the
// sampling error is ~2 %. K and R: measured over 200 such rigs, the focal length error has
// median 0.08 %, 95th percentile 0.28 %, worst 0.85 %; the principal point error worst
// 1.25 % of f (it trades off against the rotation, worst 0.0126 rad). Stated tolerances,
// per rig: focal 1.5 %, principal point 2 % of f, skew 0.5 % of f, rotation 0.025 rad;
// over the 40 rigs, median focal error below 0.2 %.
TEST(Dlt, NoisyRigsReprojectAtTheNoiseLevelAndRecoverK) {
  constexpr int kTrials = 40;
  const double sigma = 0.1;
  const double expected_rms = sigma * std::sqrt(2.0 * (60 - 11) / 60.0);
  double mean_square_sum = 0.0;
  std::vector<double> focal_errors;
  for (int trial = 0; trial < kTrials; ++trial) {
    const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix());
    const auto targets = boxTargets();
    const auto calibration = calibrateDlt(targets, projectAll(camera, targets, sigma));
    ASSERT_TRUE(calibration) << calibration.message();
    mean_square_sum += calibration->rms_reprojection_px * calibration->rms_reprojection_px;
    const Eigen::Matrix3d& k = calibration->camera_matrix;
    const Eigen::Matrix3d& k_true = camera.camera_matrix;
    const double focal = k_true(0, 0);
    const double focal_error = std::max(std::abs(k(0, 0) / k_true(0, 0) - 1), std::abs(k(1, 1) / k_true(1, 1) - 1));
    focal_errors.push_back(focal_error);
    SCOPED_TRACE(trial);
    EXPECT_LT(focal_error, 0.015);
    EXPECT_LT((k.block<2, 1>(0, 2) - k_true.block<2, 1>(0, 2)).norm(), 0.02 * focal);
    EXPECT_LT(std::abs(k(0, 1) - k_true(0, 1)), 0.005 * focal);
    EXPECT_LT(rotationDistance(calibration->rotation, camera.rotation), 0.025);
    EXPECT_TRUE(isRotation(calibration->rotation, 1e-9));
  }
  const double rms = std::sqrt(mean_square_sum / kTrials);
  EXPECT_NEAR(rms, expected_rms, 0.1 * expected_rms);
  std::nth_element(focal_errors.begin(), focal_errors.begin() + kTrials / 2, focal_errors.end());
  const double median_focal_error = focal_errors[kTrials / 2];
  EXPECT_LT(median_focal_error, 0.002);
  RecordProperty("rms_px", std::to_string(rms));
  RecordProperty("median_focal_relative_error", std::to_string(median_focal_error));
}

TEST(DecomposeProjection, AgreesWithOpenCvDecomposeProjectionMatrix) {
  for (int trial = 0; trial < 30; ++trial) {
    const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix(3.0));
    // Any scale: DLT solutions come with an arbitrary one (positive here; see below for the sign).
    const ProjectionMatrix projection = uniform(1e-4, 1e3) * camera.projection();
    const auto ours = decomposeProjection(projection);
    ASSERT_TRUE(ours) << ours.message();

    cv::Mat projection_cv, k_cv, r_cv, centre_cv;
    cv::eigen2cv(projection, projection_cv);
    cv::decomposeProjectionMatrix(projection_cv, k_cv, r_cv, centre_cv);
    Eigen::Matrix3d k_opencv, r_opencv;
    Eigen::Vector4d centre_homogeneous;
    cv::cv2eigen(k_cv, k_opencv);
    cv::cv2eigen(r_cv, r_opencv);
    cv::cv2eigen(centre_cv, centre_homogeneous);
    k_opencv /= k_opencv(2, 2);  // OpenCV's K is only up to scale

    SCOPED_TRACE(trial);
    EXPECT_MATRIX_NEAR(ours->camera_matrix, k_opencv, 1e-9 * camera.camera_matrix(0, 0));
    EXPECT_MATRIX_NEAR(ours->rotation, r_opencv, 1e-9);
    EXPECT_MATRIX_NEAR(ours->centre(), centre_homogeneous.hnormalized(), 1e-9 * camera.centre().norm());
    EXPECT_MATRIX_NEAR(ours->centre(), camera.centre(), 1e-9 * camera.centre().norm());
  }
}

TEST(DecomposeProjection, NegativeScaleGivesTheSameProperCamera) {
  const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix());
  const auto positive = decomposeProjection(camera.projection());
  const auto negative = decomposeProjection(-0.37 * camera.projection());
  ASSERT_TRUE(positive && negative);
  EXPECT_MATRIX_NEAR(negative->camera_matrix, camera.camera_matrix, 1e-9 * camera.camera_matrix(0, 0));
  EXPECT_MATRIX_NEAR(negative->rotation, camera.rotation, 1e-12);
  EXPECT_NEAR(negative->rotation.determinant(), 1.0, 1e-12);
  EXPECT_MATRIX_NEAR(negative->translation, positive->translation, 1e-9 * camera.translation.norm());
}

TEST(DecomposeProjection, SkewedCameraRoundTrip) {
  for (const double theta_deg : {90.0, 80.0, 100.0, 60.0}) {
    const double theta = theta_deg * std::numbers::pi / 180.0;
    const Eigen::Matrix3d k = seedCameraMatrix(1200.0, 1100.0, theta, 655.0, 470.0);
    const RandomCamera camera = randomCameraAtBox(k);
    const auto decomposition = decomposeProjection(2.5 * camera.projection());
    ASSERT_TRUE(decomposition) << decomposition.message();
    SCOPED_TRACE(theta_deg);
    EXPECT_NEAR(decomposition->theta, theta, 1e-12);
    EXPECT_MATRIX_NEAR(decomposition->camera_matrix, k, 1e-9 * 1200.0);
    EXPECT_NEAR(decomposition->camera_matrix(0, 1), -1200.0 / std::tan(theta), 1e-9 * 1200.0);  // -alpha cot(theta)
    EXPECT_NEAR(decomposition->camera_matrix(1, 1), 1100.0 / std::sin(theta), 1e-9 * 1200.0);   // beta / sin(theta)
    EXPECT_MATRIX_NEAR(decomposition->rotation, camera.rotation, 1e-12);
    EXPECT_MATRIX_NEAR(decomposition->translation, camera.translation, 1e-9 * camera.translation.norm());

    // And through the DLT.
    const auto targets = boxTargets();
    const auto calibration = calibrateDlt(targets, projectAll(camera, targets));
    ASSERT_TRUE(calibration) << calibration.message();
    expectRecovers(*calibration, camera, 1e-6);
  }
}

TEST(DecomposeProjection, NonFiniteOrSingularIsAnError) {
  ProjectionMatrix projection = randomCameraAtBox(test::randomCameraMatrix()).projection();
  ProjectionMatrix with_nan = projection;
  with_nan(2, 3) = std::numeric_limits<double>::quiet_NaN();
  const auto nan_result = decomposeProjection(with_nan);
  ASSERT_FALSE(nan_result);
  EXPECT_NE(nan_result.message().find("non-finite"), std::string::npos) << nan_result.message();
  ProjectionMatrix singular = projection;
  singular.block<1, 3>(1, 0) = 2.0 * singular.block<1, 3>(0, 0);
  const auto singular_result = decomposeProjection(singular);
  ASSERT_FALSE(singular_result);
  EXPECT_NE(singular_result.message().find("singular"), std::string::npos) << singular_result.message();
  const auto zero_result = decomposeProjection(ProjectionMatrix::Zero());
  ASSERT_FALSE(zero_result);
  EXPECT_NE(zero_result.message().find("singular"), std::string::npos) << zero_result.message();
}

void expectDltError(const std::vector<Eigen::Vector3d>& world, const std::vector<Eigen::Vector2d>& pixels,
                    const std::string& cause) {
  const auto calibration = calibrateDlt(world, pixels);
  ASSERT_FALSE(calibration) << "expected an error containing '" << cause << "'";
  EXPECT_NE(calibration.message().find(cause), std::string::npos) << calibration.message();
}

TEST(Dlt, CountAndSizeErrors) {
  const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix());
  const auto targets = boxTargets();
  auto pixels = projectAll(camera, targets);
  pixels.pop_back();
  expectDltError(targets, pixels, "30 world points but 29 pixels");
  const std::vector<Eigen::Vector3d> five(targets.begin(), targets.begin() + 5);
  expectDltError(five, projectAll(camera, five), "5 points, at least 6");
  expectDltError({}, {}, "0 points, at least 6");
}

TEST(Dlt, NonFiniteInputIsAnError) {
  const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix());
  auto targets = boxTargets();
  auto pixels = projectAll(camera, targets);
  auto bad_pixels = pixels;
  bad_pixels[7].y() = std::numeric_limits<double>::infinity();
  expectDltError(targets, bad_pixels, "pixel 7 is not finite");
  targets[12].x() = std::numeric_limits<double>::quiet_NaN();
  expectDltError(targets, pixels, "world point 12 is not finite");
}

TEST(Dlt, PlanarCollinearAndCoincidentTargetsAreErrors) {
  const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix());
  auto planar = boxTargets();
  for (auto& point : planar) point.z() = 0.0;
  expectDltError(planar, projectAll(camera, planar), "coplanar");
  // A tilted plane, and a "plane" 0.2 mm thick over 600 mm (ratio ~2.5e-4 < 1e-3).
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  auto tilted = planar;
  for (auto& point : tilted) point = tilt * point + Eigen::Vector3d(10, 20, 30);
  expectDltError(tilted, projectAll(camera, tilted), "coplanar");
  auto thin = planar;
  for (auto& point : thin) point.z() = uniform(-0.1, 0.1);
  expectDltError(thin, projectAll(camera, thin), "coplanar");

  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 20; ++i) line.push_back(Eigen::Vector3d(1, 2, 0.5) * uniform(-200, 200));
  expectDltError(line, projectAll(camera, line), "collinear");

  const std::vector<Eigen::Vector3d> same(10, Eigen::Vector3d(5, 6, 7));
  expectDltError(same, projectAll(camera, same), "all world points coincide");

  const auto targets = boxTargets();
  expectDltError(targets, std::vector<Eigen::Vector2d>(targets.size(), Eigen::Vector2d(320, 240)),
                 "all pixels coincide");
}

TEST(Dlt, TooFewDistinctPointsIsDegenerate) {
  // 4 distinct non-coplanar points, each twice: 8 equations, a 4-dimensional null space.
  const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix());
  const std::vector<Eigen::Vector3d> corners = {{0, 0, 0}, {300, 0, 0}, {0, 300, 0}, {0, 0, 300}};
  std::vector<Eigen::Vector3d> targets = corners;
  targets.insert(targets.end(), corners.begin(), corners.end());
  expectDltError(targets, projectAll(camera, targets), "degenerate configuration");
}

TEST(Dlt, PointsBehindTheCameraAreAnError) {
  // Mirror the targets through the camera centre: same pixels' geometry, negative depths.
  const RandomCamera camera = randomCameraAtBox(test::randomCameraMatrix());
  auto targets = boxTargets();
  const Eigen::Vector3d centre = camera.centre();
  for (auto& point : targets) point = centre - (point - centre);
  std::vector<Eigen::Vector2d> pixels;
  for (const auto& point : targets) pixels.push_back((camera.projection() * point.homogeneous()).hnormalized());
  expectDltError(targets, pixels, "behind the calibrated camera");
}

}  // namespace
}  // namespace seampilot
