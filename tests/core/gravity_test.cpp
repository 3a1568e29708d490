#include "seampilot/core/gravity.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <sstream>

#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = M_PI / 180.0;

PinholeCamera camera640() {
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 600;
  camera.cx = 320;
  camera.cy = 240;
  return camera;
}

TEST(Gravity, KnownTiltsGiveTheirRollAndPitch) {
  // Level camera: the sensor reads 1 g up (-y).
  Attitude level = attitudeFromSpecificForce(Eigen::Vector3d(0, -1, 0));
  EXPECT_NEAR(level.roll_rad, 0, 1e-12);
  EXPECT_NEAR(level.pitch_rad, 0, 1e-12);
  // Looking straight down: gravity along +z.
  EXPECT_NEAR(attitudeFromSpecificForce(Eigen::Vector3d(0, 0, -1)).pitch_rad, -90 * kDeg, 1e-12);
  // Rolled so that gravity appears towards the image's right.
  EXPECT_NEAR(attitudeFromSpecificForce(Eigen::Vector3d(-1, 0, 0)).roll_rad, 90 * kDeg, 1e-12);
  // A camera physically rotated: pitch up by 20 deg about x, then rolled by 30 deg about z;
  // gravity in its frame is the world's down seen through the rotation.
  const Eigen::Matrix3d world_from_camera =
      (Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  const Eigen::Vector3d down_camera = world_from_camera.transpose() * Eigen::Vector3d(0, 1, 0);
  const Attitude tilted = attitudeFromSpecificForce(-0.98 * down_camera);  // magnitude does not matter
  EXPECT_NEAR(tilted.pitch_rad, 20 * kDeg, 1e-9);
  EXPECT_NEAR(tilted.roll_rad, 30 * kDeg, 1e-9);
  // And the inverse, over a grid of tilts.
  for (double roll = -170; roll <= 170; roll += 34) {
    for (double pitch = -80; pitch <= 80; pitch += 20) {
      const Attitude a = attitudeFromSpecificForce(specificForceFor(roll * kDeg, pitch * kDeg));
      EXPECT_NEAR(a.roll_rad, roll * kDeg, 1e-9);
      EXPECT_NEAR(a.pitch_rad, pitch * kDeg, 1e-9);
    }
  }
  EXPECT_THROW((void)attitudeFromSpecificForce(Eigen::Vector3d::Zero()), ContractError);
}

TEST(Gravity, LineParserAcceptsSerialChunksAndCountsBadLines) {
  AccelerometerLineParser parser;
  std::vector<AccelerometerSample> samples;
  // A serial port delivers arbitrary chunks; \r\n endings, commas and tabs are fine.
  parser.feed("0.01 -0.99 0.", samples);
  EXPECT_TRUE(samples.empty());
  parser.feed("05\r\n1.5,0.0,-1.0,0.0\n", samples);
  parser.feed("\n0.1\t-1\t0\nnot a line\n1 2\n" + std::string(400, '7') + "\n0 -1 0\n", samples);
  ASSERT_EQ(samples.size(), 4u);
  EXPECT_MATRIX_NEAR(samples[0].specific_force_g, Eigen::Vector3d(0.01, -0.99, 0.05), 1e-12);
  EXPECT_DOUBLE_EQ(samples[1].time_s, 1.5);
  EXPECT_MATRIX_NEAR(samples[1].specific_force_g, Eigen::Vector3d(0, -1, 0), 1e-12);
  EXPECT_MATRIX_NEAR(samples[3].specific_force_g, Eigen::Vector3d(0, -1, 0), 1e-12);
  EXPECT_EQ(parser.badLines(), 3);
  EXPECT_THAT(parser.lastError(), HasSubstr("longer than 256 bytes"));
  parser.feed("0 0 0\n", samples);
  EXPECT_THAT(parser.lastError(), HasSubstr("zero vector"));
}

TEST(Gravity, StreamRecordedAndSimulatedSources) {
  std::istringstream stream("0 -1 0\n0 0 -1\n");
  auto source = makeStreamAccelerometerSource(stream, "serial");
  EXPECT_NEAR(attitudeFromSpecificForce(source->next()->specific_force_g).pitch_rad, 0, 1e-12);
  EXPECT_NEAR(attitudeFromSpecificForce(source->next()->specific_force_g).pitch_rad, -90 * kDeg, 1e-12);
  EXPECT_THAT(source->next().message(), HasSubstr("serial: end of the accelerometer data"));
  EXPECT_TRUE(source->endOfStream());

  const auto file = test::tempDir() / "imu.txt";
  {
    std::ofstream out(file);
    const Eigen::Vector3d f = specificForceFor(10 * kDeg, -5 * kDeg);
    out << "0.00 " << f.x() << " " << f.y() << " " << f.z() << "\n";
  }
  auto recorded = openRecordedAccelerometer(file.string());
  ASSERT_TRUE(recorded) << recorded.message();
  const Attitude a = attitudeFromSpecificForce((*recorded)->next()->specific_force_g);
  EXPECT_NEAR(a.roll_rad, 10 * kDeg, 1e-5);
  EXPECT_NEAR(a.pitch_rad, -5 * kDeg, 1e-5);
  EXPECT_THAT(openRecordedAccelerometer((test::tempDir() / "missing.txt").string()).message(),
              HasSubstr("missing.txt: cannot open"));

  // Simulated with noise: the low-pass recovers the tilt.
  auto simulated = makeSimulatedAccelerometer([](double) { return std::pair{25 * kDeg, 12 * kDeg}; }, 100.0, 0.02, 3);
  AttitudeFilter filter(0.2);
  Attitude filtered;
  for (int k = 0; k < 300; ++k) filtered = filter.update(simulated->next().value());
  EXPECT_NEAR(filtered.roll_rad, 25 * kDeg, 0.5 * kDeg);
  EXPECT_NEAR(filtered.pitch_rad, 12 * kDeg, 0.5 * kDeg);
  EXPECT_THROW((void)makeSimulatedAccelerometer(nullptr), ContractError);
  EXPECT_THROW(AttitudeFilter(-1.0), ContractError);
}

TEST(Gravity, HorizonLineAndIndicatorsOnTheImage) {
  const PinholeCamera camera = camera640();
  // Level: the horizon is the row through the principal point.
  auto horizon = horizonLine(camera, attitudeFromSpecificForce(Eigen::Vector3d(0, -1, 0)));
  ASSERT_TRUE(horizon);
  EXPECT_NEAR(horizon->first.y, 240, 1e-9);
  EXPECT_NEAR(horizon->second.y, 240, 1e-9);
  // Pitched up by atan(100 / 600): the horizon moves 100 px down.
  const double pitch = std::atan(100.0 / 600.0);
  horizon = horizonLine(camera, attitudeFromSpecificForce(specificForceFor(0, pitch)));
  ASSERT_TRUE(horizon);
  EXPECT_NEAR(horizon->first.y, 340, 1e-9);
  // Rolled by 20 deg: the horizon's slope in the image is -tan(20 deg), through the centre.
  horizon = horizonLine(camera, attitudeFromSpecificForce(specificForceFor(20 * kDeg, 0)));
  ASSERT_TRUE(horizon);
  const double slope = (horizon->second.y - horizon->first.y) / (horizon->second.x - horizon->first.x);
  EXPECT_NEAR(slope, -std::tan(20 * kDeg), 1e-9);
  const double at_centre = horizon->first.y + slope * (320 - horizon->first.x);
  EXPECT_NEAR(at_centre, 240, 1e-9);
  // Straight down: no horizon in view.
  EXPECT_FALSE(horizonLine(camera, attitudeFromSpecificForce(Eigen::Vector3d(0, 0, -1))));

  cv::Mat image(480, 640, CV_8UC3, cv::Scalar::all(0));
  drawGravityIndicators(image, camera, attitudeFromSpecificForce(specificForceFor(0, pitch)));
  // The horizon is drawn at row 340 (away from the central gap), the dial at the top centre.
  EXPECT_GT(cv::norm(image.at<cv::Vec3b>(340, 100)), 100);
  EXPECT_EQ(cv::norm(image.at<cv::Vec3b>(200, 100)), 0);
  EXPECT_GT(cv::countNonZero(image(cv::Rect(280, 0, 80, 80)).reshape(1)), 50);
  cv::Mat grey(480, 640, CV_8U);
  EXPECT_THROW(drawGravityIndicators(grey, camera, Attitude{}), ContractError);
}

}  // namespace
}  // namespace seampilot
