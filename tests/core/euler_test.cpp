#include "seampilot/core/euler.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "seampilot/core/transform.h"
#include "test_support.h"

namespace seampilot {
namespace {

using test::uniform;
constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d randomRotation() {
  Eigen::Quaterniond q(test::gaussian(1), test::gaussian(1), test::gaussian(1), test::gaussian(1));
  return q.normalized().toRotationMatrix();
}

TEST(SeedEuler, MatchesTheSeedsElementaryRotations) {
  // R = Rz(roll) Ry(pitch) Rx(yaw): a pure roll turns x into y.
  const Eigen::Matrix3d roll_only = rotationFromSeedEuler({0.0, 0.0, kPi / 2});
  EXPECT_MATRIX_NEAR(roll_only * Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 1e-15);
  const Eigen::Matrix3d yaw_only = rotationFromSeedEuler({kPi / 2, 0.0, 0.0});
  EXPECT_MATRIX_NEAR(yaw_only * Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), 1e-15);
  const Eigen::Matrix3d pitch_only = rotationFromSeedEuler({0.0, kPi / 2, 0.0});
  EXPECT_MATRIX_NEAR(pitch_only * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), 1e-15);
}

TEST(SeedEuler, AnglesRoundTripInsideTheirRanges) {
  for (int i = 0; i < 10000; ++i) {
    const SeedEuler angles{uniform(-kPi + 1e-6, kPi), uniform(-kPi / 2 + 1e-3, kPi / 2 - 1e-3),
                           uniform(-kPi + 1e-6, kPi)};
    const SeedEuler back = seedEulerFromRotation(rotationFromSeedEuler(angles));
    ASSERT_NEAR(back.yaw, angles.yaw, 1e-9) << i;
    ASSERT_NEAR(back.pitch, angles.pitch, 1e-9) << i;
    ASSERT_NEAR(back.roll, angles.roll, 1e-9) << i;
  }
}

TEST(SeedEuler, RotationRoundTripOverRandomRotations) {
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Matrix3d rotation = randomRotation();
    const SeedEuler angles = seedEulerFromRotation(rotation);
    ASSERT_LE(std::abs(angles.pitch), kPi / 2 + 1e-12);
    ASSERT_TRUE(test::matricesNear(rotationFromSeedEuler(angles), rotation, 1e-12)) << i;
  }
}

TEST(SeedEuler, RotationRoundTripNearGimbalLock) {
  // |pitch| within 1e-3 .. 1e-12 rad of 90 deg, and exactly at it.
  for (int i = 0; i < 10000; ++i) {
    const double offset = std::pow(10.0, uniform(-12, -3)) * (i % 2 ? 1 : -1);
    const double pitch = (i % 4 < 2 ? kPi / 2 : -kPi / 2) + (i % 4 < 2 ? -std::abs(offset) : std::abs(offset));
    const SeedEuler angles{uniform(-kPi, kPi), i % 50 == 0 ? (i % 4 < 2 ? kPi / 2 : -kPi / 2) : pitch,
                           uniform(-kPi, kPi)};
    const Eigen::Matrix3d rotation = rotationFromSeedEuler(angles);
    const SeedEuler back = seedEulerFromRotation(rotation);
    ASSERT_TRUE(test::matricesNear(rotationFromSeedEuler(back), rotation, 1e-9)) << i << " pitch " << angles.pitch;
  }
}

TEST(SeedEuler, GimbalLockBranchIsTheSeeds) {
  // Exactly at pitch = +90 deg: roll = 0 and all the z/x rotation goes into yaw.
  const Eigen::Matrix3d rotation = rotationFromSeedEuler({0.3, kPi / 2, 0.0});
  const SeedEuler angles = seedEulerFromRotation(rotation);
  EXPECT_DOUBLE_EQ(angles.roll, 0.0);
  EXPECT_NEAR(angles.pitch, kPi / 2, 1e-12);
  EXPECT_NEAR(angles.yaw, 0.3, 1e-12);
}

TEST(VplusEuler, AnglesRoundTripInsideTheirRanges) {
  for (int i = 0; i < 10000; ++i) {
    const VplusEuler angles{uniform(-kPi + 1e-6, kPi), uniform(1e-3, kPi - 1e-3), uniform(-kPi + 1e-6, kPi)};
    const VplusEuler back = vplusEulerFromRotation(rotationFromVplusEuler(angles));
    ASSERT_NEAR(back.yaw, angles.yaw, 1e-9) << i;
    ASSERT_NEAR(back.pitch, angles.pitch, 1e-9) << i;
    ASSERT_NEAR(back.roll, angles.roll, 1e-9) << i;
  }
}

TEST(VplusEuler, RotationRoundTripIncludingLock) {
  for (int i = 0; i < 10000; ++i) {
    Eigen::Matrix3d rotation;
    if (i % 10 == 0) {
      rotation = rotationFromVplusEuler({uniform(-kPi, kPi), i % 20 == 0 ? 0.0 : kPi, uniform(-kPi, kPi)});
    } else {
      rotation = randomRotation();
    }
    const VplusEuler angles = vplusEulerFromRotation(rotation);
    ASSERT_GE(angles.pitch, 0.0);
    ASSERT_LE(angles.pitch, kPi);
    ASSERT_TRUE(test::matricesNear(rotationFromVplusEuler(angles), rotation, 1e-12)) << i;
  }
}

TEST(VplusEuler, IsZYZ) {
  const Eigen::Matrix3d rotation = rotationFromVplusEuler({degToRad(90), degToRad(90), 0.0});
  // Ry(90) takes z to x, then Rz(90) takes x to y.
  EXPECT_MATRIX_NEAR(rotation * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitY(), 1e-15);
}

}  // namespace
}  // namespace seampilot
