#include "seampilot/core/uncertainty.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "random_cameras.h"
#include "seampilot/core/triangulation.h"
#include "test_support.h"

namespace seampilot {
namespace {

using test::gaussian;
using test::uniform;

ProjectionMatrix projectionAt(double focal, double cx, double cy, const Eigen::Matrix3d& rotation,
                              const Eigen::Vector3d& centre) {
  Eigen::Matrix3d k;
  k << focal, 0, cx, 0, focal, cy, 0, 0, 1;
  ProjectionMatrix p;
  p << k * rotation, -k * rotation * centre;
  return p;
}

Eigen::Vector2d project(const ProjectionMatrix& p, const Eigen::Vector3d& point) {
  return (p * point.homogeneous()).hnormalized();
}

TEST(DepthSigma, MatchesTheDisparityFormula) {
  // Z = f b / d: dZ/dd = -Z^2 / (f b).
  EXPECT_DOUBLE_EQ(depthSigmaFromDisparity(1000.0, 1500.0, 120.0, 0.5), 1000.0 * 1000.0 * 0.5 / (1500.0 * 120.0));
  // Numerical derivative of Z(d) = f b / d at d = f b / Z.
  const double f = 1200.0, b = 80.0, z = 650.0;
  const double d = f * b / z;
  const double h = 1e-4;
  const double dz_dd = (f * b / (d + h) - f * b / (d - h)) / (2 * h);
  EXPECT_NEAR(depthSigmaFromDisparity(z, f, b, 0.3), std::abs(dz_dd) * 0.3, 1e-6);
}

TEST(DepthSigma, NonPositiveOrNonFiniteArgumentsAreContractErrors) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const double bad : {0.0, -1.0, nan}) {
    EXPECT_THROW((void)depthSigmaFromDisparity(bad, 1500, 120, 0.5), ContractError);
    EXPECT_THROW((void)depthSigmaFromDisparity(1000, bad, 120, 0.5), ContractError);
    EXPECT_THROW((void)depthSigmaFromDisparity(1000, 1500, bad, 0.5), ContractError);
    EXPECT_THROW((void)depthSigmaFromDisparity(1000, 1500, 120, bad), ContractError);
  }
}

// Rectified parallel rig: Z depends on the disparity u_l - u_r only, so sigma_d = sqrt(2) sigma_px
// and the propagated Z sigma is Z^2 sigma_d / (f b) (exact to first order; the brief asks 1 %).
TEST(TriangulationCovariance, RectifiedRigZSigmaMatchesDisparityFormula) {
  const double focal = 1400.0, baseline = 120.0, sigma_px = 0.4;
  const ProjectionMatrix left = projectionAt(focal, 640, 512, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const ProjectionMatrix right =
      projectionAt(focal, 640, 512, Eigen::Matrix3d::Identity(), Eigen::Vector3d(baseline, 0, 0));
  for (const double depth : {300.0, 700.0, 1500.0, 4000.0}) {
    for (int i = 0; i < 5; ++i) {
      const Eigen::Vector3d point(uniform(-0.2, 0.2) * depth, uniform(-0.2, 0.2) * depth, depth);
      const auto covariance =
          triangulationCovariance(left, right, project(left, point), project(right, point), sigma_px);
      ASSERT_TRUE(covariance) << covariance.message();
      const double expected = depthSigmaFromDisparity(depth, focal, baseline, std::sqrt(2.0) * sigma_px);
      const double z_sigma = sigmaAlongAxis(*covariance, Eigen::Vector3d::UnitZ());
      EXPECT_NEAR(z_sigma, expected, 0.01 * expected) << "depth " << depth;
      EXPECT_NEAR(z_sigma, expected, 1e-6 * expected) << "depth " << depth;
      EXPECT_NEAR(z_sigma, std::sqrt((*covariance)(2, 2)), 1e-12 * expected);
    }
  }
}

// Implicit-function Jacobian vs central differences of triangulate() on noisy pixels,
// where the second-derivative term of the optimality condition is not zero.
TEST(TriangulationCovariance, JacobianMatchesCentralDifferencesOfTriangulate) {
  for (int scene = 0; scene < 10; ++scene) {
    const auto rig = test::randomRig();
    const ProjectionMatrix p_left = rig.left.projection();
    const ProjectionMatrix p_right = rig.right.projection();
    const Eigen::Vector3d truth = rig.randomScenePoint();
    Eigen::Vector4d pixels;
    pixels << rig.left.project(truth) + Eigen::Vector2d(gaussian(2.0), gaussian(2.0)),
        rig.right.project(truth) + Eigen::Vector2d(gaussian(2.0), gaussian(2.0));
    const auto point = triangulate(p_left, p_right, pixels.head<2>(), pixels.tail<2>());
    ASSERT_TRUE(point) << point.message();
    const Eigen::Matrix<double, 3, 4> analytic =
        triangulationJacobian(p_left, p_right, pixels.head<2>(), pixels.tail<2>(), point->position);

    Eigen::Matrix<double, 3, 4> numeric;
    const double step = 1e-3;
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector4d plus = pixels, minus = pixels;
      plus[k] += step;
      minus[k] -= step;
      const auto up = triangulate(p_left, p_right, plus.head<2>(), plus.tail<2>());
      const auto down = triangulate(p_left, p_right, minus.head<2>(), minus.tail<2>());
      ASSERT_TRUE(up && down);
      numeric.col(k) = (up->position - down->position) / (2 * step);
    }
    EXPECT_MATRIX_NEAR(analytic, numeric, 1e-5 * numeric.cwiseAbs().maxCoeff()) << "scene " << scene;
  }
}

// 2000 noisy samples around one point: the empirical standard deviation along each
// principal axis of the propagated covariance (and along x, y, z) within 10 % of the
// propagated one (sampling error of a sigma from 2000 samples: 1.6 %), and the whitened
// cross-correlations below 0.1 (sampling error 0.022). With 20000 samples the whitened
// covariance is the identity within ~2 % on these scenes: the propagation is exact to
// first order, the rest is sampling.
void expectMonteCarloMatches(const ProjectionMatrix& p_left, const ProjectionMatrix& p_right,
                             const Eigen::Vector3d& truth, double sigma_px) {
  const Eigen::Vector2d left = project(p_left, truth);
  const Eigen::Vector2d right = project(p_right, truth);
  const auto propagated = triangulationCovariance(p_left, p_right, left, right, sigma_px);
  ASSERT_TRUE(propagated) << propagated.message();
  auto triangulator = StereoTriangulator::create(p_left, p_right);
  ASSERT_TRUE(triangulator) << triangulator.message();

  constexpr int kSamples = 2000;
  std::vector<Eigen::Vector3d> samples;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < kSamples; ++i) {
    const auto point = triangulator->triangulate(left + Eigen::Vector2d(gaussian(sigma_px), gaussian(sigma_px)),
                                                 right + Eigen::Vector2d(gaussian(sigma_px), gaussian(sigma_px)));
    ASSERT_TRUE(point) << point.message();
    samples.push_back(point->position);
    mean += point->position;
  }
  mean /= kSamples;
  Eigen::Matrix3d empirical = Eigen::Matrix3d::Zero();
  for (const auto& sample : samples) empirical += (sample - mean) * (sample - mean).transpose();
  empirical /= kSamples - 1;

  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(*propagated);
  const Eigen::Matrix3d whitening = eigen.operatorInverseSqrt();
  const Eigen::Matrix3d whitened = whitening * empirical * whitening;
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d principal = eigen.eigenvectors().col(axis);
    const double expected = std::sqrt(eigen.eigenvalues()[axis]);
    EXPECT_NEAR(sigmaAlongAxis(empirical, principal), expected, 0.1 * expected) << "principal axis " << axis;
    for (int other = axis + 1; other < 3; ++other) {
      EXPECT_LT(std::abs(whitened(axis, other)), 0.1) << "whitened " << axis << ", " << other;
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d direction = Eigen::Vector3d::Unit(axis);
    const double expected = sigmaAlongAxis(*propagated, direction);
    EXPECT_NEAR(sigmaAlongAxis(empirical, direction), expected, 0.1 * expected) << "axis " << axis;
  }
}

TEST(TriangulationCovariance, MonteCarloMatchesPropagationOnAConvergingRig) {
  const Eigen::Matrix3d toe_in_left = Eigen::AngleAxisd(0.08, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d toe_in_right = Eigen::AngleAxisd(-0.08, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const ProjectionMatrix left = projectionAt(1500, 640, 512, toe_in_left, Eigen::Vector3d(-75, 0, 0));
  const ProjectionMatrix right = projectionAt(1500, 640, 512, toe_in_right, Eigen::Vector3d(75, 0, 0));
  expectMonteCarloMatches(left, right, Eigen::Vector3d(40, -30, 900), 0.5);
}

TEST(TriangulationCovariance, MonteCarloMatchesPropagationOnRandomRigs) {
  for (int scene = 0; scene < 3; ++scene) {
    const auto rig = test::randomRig();
    SCOPED_TRACE(scene);
    expectMonteCarloMatches(rig.left.projection(), rig.right.projection(), rig.randomScenePoint(), 0.3);
  }
}

TEST(TriangulationCovariance, FailedTriangulationIsAnErrorAndBadSigmaAContractError) {
  const ProjectionMatrix left = projectionAt(1000, 640, 480, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  const ProjectionMatrix right = projectionAt(1000, 640, 480, Eigen::Matrix3d::Identity(), Eigen::Vector3d(100, 0, 0));
  const Eigen::Vector3d behind(10, 10, -500);
  const auto covariance = triangulationCovariance(left, right, project(left, behind), project(right, behind), 0.5);
  ASSERT_FALSE(covariance);
  EXPECT_NE(covariance.message().find("behind"), std::string::npos) << covariance.message();

  const Eigen::Vector3d point(10, 10, 500);
  EXPECT_THROW((void)triangulationCovariance(left, right, project(left, point), project(right, point), 0.0),
               ContractError);
  EXPECT_THROW((void)triangulationCovariance(left, right, project(left, point), project(right, point), -1.0),
               ContractError);
  // A position in the left camera's focal plane has no projection.
  EXPECT_THROW(
      (void)triangulationJacobian(left, right, project(left, point), project(right, point), Eigen::Vector3d(10, 10, 0)),
      ContractError);
}

TEST(SigmaAlongAxis, ProjectsTheCovarianceOnAUnitDirection) {
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d covariance = rotation * Eigen::Vector3d(4, 9, 16).asDiagonal() * rotation.transpose();
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d principal = rotation.col(axis);
    EXPECT_NEAR(sigmaAlongAxis(covariance, principal), std::sqrt(Eigen::Vector3d(4, 9, 16)[axis]), 1e-12);
    // Length of the axis does not matter.
    EXPECT_NEAR(sigmaAlongAxis(covariance, -7.5 * principal), std::sqrt(Eigen::Vector3d(4, 9, 16)[axis]), 1e-12);
    EXPECT_NEAR(sigmaAlongAxis(covariance, Eigen::Vector3d::Unit(axis)), std::sqrt(covariance(axis, axis)), 1e-12);
  }
  EXPECT_THROW((void)sigmaAlongAxis(covariance, Eigen::Vector3d::Zero()), ContractError);
  EXPECT_THROW((void)sigmaAlongAxis(covariance, Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 1)),
               ContractError);
  Eigen::Matrix3d bad = covariance;
  bad(0, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW((void)sigmaAlongAxis(bad, Eigen::Vector3d::UnitX()), ContractError);
}

}  // namespace
}  // namespace seampilot
