#include "seampilot/core/triangulation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "random_cameras.h"
#include "seampilot/core/psvs.h"
#include "test_support.h"

// Counts every allocation in this test binary, so the per-point path can be shown not to
// allocate. Plain forwarding to malloc / aligned_alloc otherwise.
namespace {
std::atomic<long> g_allocations{0};
long allocationCount() {
  return g_allocations.load();
}
void* countedAllocation(std::size_t size, std::size_t alignment) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t rounded = (std::max<std::size_t>(size, 1) + alignment - 1) / alignment * alignment;
  void* memory = alignment <= alignof(std::max_align_t) ? std::malloc(rounded) : std::aligned_alloc(alignment, rounded);
  if (memory == nullptr) throw std::bad_alloc();
  return memory;
}
}  // namespace

void* operator new(std::size_t size) {
  return countedAllocation(size, alignof(std::max_align_t));
}
void* operator new[](std::size_t size) {
  return countedAllocation(size, alignof(std::max_align_t));
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  return countedAllocation(size, static_cast<std::size_t>(alignment));
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  return countedAllocation(size, static_cast<std::size_t>(alignment));
}
// GCC flags free() on memory from operator new; here both are this file's replacements.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void operator delete(void* memory) noexcept {
  std::free(memory);
}
void operator delete[](void* memory) noexcept {
  std::free(memory);
}
void operator delete(void* memory, std::size_t) noexcept {
  std::free(memory);
}
void operator delete[](void* memory, std::size_t) noexcept {
  std::free(memory);
}
void operator delete(void* memory, std::align_val_t) noexcept {
  std::free(memory);
}
void operator delete[](void* memory, std::align_val_t) noexcept {
  std::free(memory);
}
void operator delete(void* memory, std::size_t, std::align_val_t) noexcept {
  std::free(memory);
}
void operator delete[](void* memory, std::size_t, std::align_val_t) noexcept {
  std::free(memory);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

namespace seampilot {
namespace {

using test::gaussian;
using test::randomRig;
using test::uniform;

double reprojectionCost(const StereoTriangulator& triangulator, const Eigen::Vector3d& position,
                        const Eigen::Vector2d& left, const Eigen::Vector2d& right) {
  return triangulator.reprojectionResidual(position, left, right).squaredNorm();
}

ProjectionMatrix parallelProjection(double focal, double cx, double cy, const Eigen::Vector3d& centre) {
  Eigen::Matrix3d k;
  k << focal, 0, cx, 0, focal, cy, 0, 0, 1;
  ProjectionMatrix p;
  p << k, -k * centre;
  return p;
}

TEST(Triangulation, NoiseFreeRandomScenesRecoverPointsLinearAndRefined) {
  for (int scene = 0; scene < 50; ++scene) {
    const auto rig = randomRig();
    auto triangulator = StereoTriangulator::create(rig.left.projection(), rig.right.projection());
    ASSERT_TRUE(triangulator) << triangulator.message();
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d truth = rig.randomScenePoint();
      const Eigen::Vector2d left = rig.left.project(truth);
      const Eigen::Vector2d right = rig.right.project(truth);
      const double scale = std::max(truth.norm(), rig.left.depth(truth));

      const Eigen::Vector3d linear = triangulateLinear(rig.left.projection(), rig.right.projection(), left, right);
      EXPECT_LT((linear - truth).norm() / scale, 1e-6) << "scene " << scene << " point " << i;

      const auto refined = triangulator->triangulate(left, right);
      ASSERT_TRUE(refined) << refined.message();
      EXPECT_LT((refined->position - truth).norm() / scale, 1e-6) << "scene " << scene << " point " << i;
      EXPECT_LT(refined->residual_px, 1e-6);
      EXPECT_LT(refined->ray_gap_mm, 1e-6 * scale);
      EXPECT_NEAR(triangulator->leftDepth(refined->position), rig.left.depth(truth), 1e-6 * scale);
      EXPECT_NEAR(triangulator->rightDepth(refined->position), rig.right.depth(truth), 1e-6 * scale);
    }
  }
}

TEST(Triangulation, CentresAreTheCameraCentres) {
  const auto rig = randomRig();
  auto triangulator = StereoTriangulator::create(rig.left.projection(), rig.right.projection());
  ASSERT_TRUE(triangulator) << triangulator.message();
  EXPECT_MATRIX_NEAR(triangulator->leftCentre(), rig.left.centre(), 1e-9);
  EXPECT_MATRIX_NEAR(triangulator->rightCentre(), rig.right.centre(), 1e-9);
  // Overall scale and sign of P change nothing.
  auto rescaled = StereoTriangulator::create(-3.0 * rig.left.projection(), 0.01 * rig.right.projection());
  ASSERT_TRUE(rescaled) << rescaled.message();
  const Eigen::Vector3d truth = rig.randomScenePoint();
  const auto point = rescaled->triangulate(rig.left.project(truth), rig.right.project(truth));
  ASSERT_TRUE(point) << point.message();
  EXPECT_MATRIX_NEAR(point->position, truth, 1e-6 * truth.norm());
}

// cv::triangulatePoints is the homogeneous DLT: it minimises |A X~| / |X~| = |B X - b| / sqrt(1 + |X|^2),
// ours (the seed's B^+ b) |B X - b|. Both are exact without noise and differ only at second
// order in the noise: 10x the noise gives 100x the gap (measured 99-104 on these scenes).
// The refinement must reproject no worse than either.
TEST(Triangulation, AgreesWithOpenCvOnNoisyData) {
  constexpr int kPoints = 50;
  for (int scene = 0; scene < 20; ++scene) {
    const auto rig = randomRig();
    const ProjectionMatrix p_left = rig.left.projection();
    const ProjectionMatrix p_right = rig.right.projection();
    auto triangulator = StereoTriangulator::create(p_left, p_right);
    ASSERT_TRUE(triangulator) << triangulator.message();
    cv::Mat p_left_cv, p_right_cv;
    cv::eigen2cv(p_left, p_left_cv);
    cv::eigen2cv(p_right, p_right_cv);

    std::vector<Eigen::Vector3d> truths;
    std::vector<Eigen::Vector4d> unit_noise;
    for (int i = 0; i < kPoints; ++i) {
      truths.push_back(rig.randomScenePoint());
      unit_noise.emplace_back(gaussian(1.0), gaussian(1.0), gaussian(1.0), gaussian(1.0));
    }
    double gap_sum[2] = {0, 0};
    int level = 0;
    for (const double sigma : {0.5, 0.05}) {
      cv::Mat left_cv(2, kPoints, CV_64F), right_cv(2, kPoints, CV_64F), homogeneous;
      std::vector<Eigen::Vector2d> lefts, rights;
      for (int i = 0; i < kPoints; ++i) {
        lefts.push_back(rig.left.project(truths[i]) + sigma * unit_noise[i].head<2>());
        rights.push_back(rig.right.project(truths[i]) + sigma * unit_noise[i].tail<2>());
        for (int c = 0; c < 2; ++c) {
          left_cv.at<double>(c, i) = lefts[i][c];
          right_cv.at<double>(c, i) = rights[i][c];
        }
      }
      cv::triangulatePoints(p_left_cv, p_right_cv, left_cv, right_cv, homogeneous);
      ASSERT_EQ(homogeneous.cols, kPoints);

      double error_sum = 0.0, max_gap = 0.0;
      for (int i = 0; i < kPoints; ++i) {
        const Eigen::Vector3d cv_point = Eigen::Vector4d(homogeneous.at<double>(0, i), homogeneous.at<double>(1, i),
                                                         homogeneous.at<double>(2, i), homogeneous.at<double>(3, i))
                                             .hnormalized();
        const Eigen::Vector3d linear = triangulator->triangulateLinear(lefts[i], rights[i]);
        const auto refined = triangulator->triangulate(lefts[i], rights[i]);
        ASSERT_TRUE(refined) << refined.message();
        const double gap = (linear - cv_point).norm();
        gap_sum[level] += gap;
        max_gap = std::max(max_gap, gap);
        error_sum += (cv_point - truths[i]).norm();

        const double cv_cost = reprojectionCost(*triangulator, cv_point, lefts[i], rights[i]);
        const double linear_cost = reprojectionCost(*triangulator, linear, lefts[i], rights[i]);
        const double refined_cost = reprojectionCost(*triangulator, refined->position, lefts[i], rights[i]);
        EXPECT_LE(refined_cost, cv_cost * (1 + 1e-12)) << "scene " << scene << " point " << i;
        EXPECT_LE(refined_cost, linear_cost * (1 + 1e-12)) << "scene " << scene << " point " << i;
        EXPECT_NEAR(refined->residual_px, std::sqrt(refined_cost / 4.0), 1e-12);
      }
      // Linear vs cv: mean gap under 10 % of the mean noise-induced error (measured <= 4.6 %
      // at 0.5 px), the largest under half of it (measured <= 40 %).
      const double mean_error = error_sum / kPoints;
      EXPECT_LT(gap_sum[level] / kPoints, 0.1 * mean_error) << "scene " << scene << " sigma " << sigma;
      EXPECT_LT(max_gap, 0.5 * mean_error) << "scene " << scene << " sigma " << sigma;
      ++level;
    }
    const double gap_ratio = gap_sum[0] / gap_sum[1];
    EXPECT_GT(gap_ratio, 80.0) << "scene " << scene;
    EXPECT_LT(gap_ratio, 125.0) << "scene " << scene;
  }
}

// Optimal two-view triangulation leaves 4 - 3 = 1 degree of freedom: E[sum r^2] = sigma^2.
TEST(Triangulation, ResidualIsZeroNoiseFreeAndGrowsWithNoiseAsChiSquareOneDof) {
  const auto rig = randomRig();
  auto triangulator = StereoTriangulator::create(rig.left.projection(), rig.right.projection());
  ASSERT_TRUE(triangulator) << triangulator.message();
  double previous_mean_residual = -1.0;
  for (const double sigma : {0.0, 0.1, 0.3, 1.0}) {
    constexpr int kPoints = 2000;
    double cost_sum = 0.0;
    double residual_sum = 0.0;
    for (int i = 0; i < kPoints; ++i) {
      const Eigen::Vector3d truth = rig.randomScenePoint();
      const auto point =
          triangulator->triangulate(rig.left.project(truth) + Eigen::Vector2d(gaussian(sigma), gaussian(sigma)),
                                    rig.right.project(truth) + Eigen::Vector2d(gaussian(sigma), gaussian(sigma)));
      ASSERT_TRUE(point) << point.message();
      cost_sum += 4.0 * point->residual_px * point->residual_px;
      residual_sum += point->residual_px;
    }
    const double mean_residual = residual_sum / kPoints;
    if (sigma == 0.0) {
      EXPECT_LT(mean_residual, 1e-8);
    } else {
      // Mean of chi^2_1 over 2000 samples: standard error sqrt(2 / 2000) = 3.2 %.
      EXPECT_NEAR(cost_sum / kPoints / (sigma * sigma), 1.0, 0.12) << "sigma " << sigma;
    }
    EXPECT_GT(mean_residual, previous_mean_residual);
    previous_mean_residual = mean_residual;
  }
}

// Left camera at the origin looking down +z, right at (100, 0, 0). The left ray is the
// z axis; the right ray goes through (0, 5, 1000). Line distance: |C . n| / |n| with
// n = (-100, 5, 1000) x (0, 0, 1) = (5, 100, 0): 500 / sqrt(10025).
TEST(Triangulation, RayGapOnConstructedSkewRays) {
  const ProjectionMatrix left = parallelProjection(1000, 640, 480, Eigen::Vector3d::Zero());
  const ProjectionMatrix right = parallelProjection(1000, 640, 480, Eigen::Vector3d(100, 0, 0));
  const Eigen::Vector2d left_pixel = (left * Eigen::Vector4d(0, 0, 1000, 1)).hnormalized();
  const Eigen::Vector2d right_pixel = (right * Eigen::Vector4d(0, 5, 1000, 1)).hnormalized();
  auto triangulator = StereoTriangulator::create(left, right);
  ASSERT_TRUE(triangulator) << triangulator.message();
  const double expected_gap = 500.0 / std::sqrt(10025.0);
  EXPECT_NEAR(triangulator->rayGap(left_pixel, right_pixel), expected_gap, 1e-12);
  const auto point = triangulator->triangulate(left_pixel, right_pixel);
  ASSERT_TRUE(point) << point.message();
  EXPECT_NEAR(point->ray_gap_mm, expected_gap, 1e-12);
  // Symmetric 2.5 px vertical split: the refined point sits halfway, 2.5 px off in each view.
  EXPECT_NEAR(point->position.y(), 2.5, 1e-6);
  EXPECT_NEAR(point->position.z(), 1000.0, 1e-6);
  EXPECT_NEAR(point->residual_px, std::sqrt(2 * 2.5 * 2.5 / 4.0), 1e-6);
}

TEST(Triangulation, ZeroBaselineIsAnError) {
  const auto rig = randomRig();
  // Same centre, different orientation and intrinsics.
  const auto other = test::lookAtCamera(test::randomCameraMatrix(), rig.left.centre(), rig.scene_centre);
  const auto triangulator = StereoTriangulator::create(rig.left.projection(), other.projection());
  ASSERT_FALSE(triangulator);
  EXPECT_NE(triangulator.message().find("zero baseline"), std::string::npos) << triangulator.message();
  const Eigen::Vector3d truth = rig.randomScenePoint();
  const auto point =
      triangulate(rig.left.projection(), other.projection(), rig.left.project(truth), other.project(truth));
  ASSERT_FALSE(point);
  EXPECT_NE(point.message().find("zero baseline"), std::string::npos) << point.message();
}

TEST(Triangulation, ParallelRaysAreAnError) {
  const ProjectionMatrix left = parallelProjection(1000, 640, 480, Eigen::Vector3d::Zero());
  const ProjectionMatrix right = parallelProjection(1000, 640, 480, Eigen::Vector3d(100, 0, 0));
  // Both principal points: two rays along +z, a point at infinity.
  const auto point = triangulate(left, right, Eigen::Vector2d(640, 480), Eigen::Vector2d(640, 480));
  ASSERT_FALSE(point);
  EXPECT_NE(point.message().find("parallel"), std::string::npos) << point.message();
  // Almost parallel, below the default 1e-6 rad: 1e-7 rad is 1e-4 px at f = 1000.
  const auto almost = triangulate(left, right, Eigen::Vector2d(640 + 1e-4, 480), Eigen::Vector2d(640, 480));
  ASSERT_FALSE(almost);
  EXPECT_NE(almost.message().find("parallel"), std::string::npos) << almost.message();
  // 1 px disparity (point at 100 m) is fine.
  const auto far = triangulate(left, right, Eigen::Vector2d(641, 480), Eigen::Vector2d(640, 480));
  ASSERT_TRUE(far) << far.message();
  EXPECT_NEAR(far->position.z(), 100000.0, 1e-3);
}

TEST(Triangulation, PointBehindACameraIsAnError) {
  const ProjectionMatrix left = parallelProjection(1000, 640, 480, Eigen::Vector3d::Zero());
  const ProjectionMatrix right = parallelProjection(1000, 640, 480, Eigen::Vector3d(100, 0, 0));
  // A point behind both cameras still has pixels (negative disparity).
  const Eigen::Vector4d behind(30, 20, -800, 1);
  const auto both = triangulate(left, right, (left * behind).hnormalized(), (right * behind).hnormalized());
  ASSERT_FALSE(both);
  EXPECT_NE(both.message().find("behind the left camera"), std::string::npos) << both.message();

  // Behind the right camera only: right camera turned to face -z, placed in front of the point.
  ProjectionMatrix turned;
  Eigen::Matrix3d k;
  k << 1000, 0, 640, 0, 1000, 480, 0, 0, 1;
  const Eigen::Matrix3d half_turn = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d right_centre(100, 0, 2000);
  turned << k * half_turn, -k * half_turn * right_centre;
  // The turned camera at z = 2000 looks towards -z: z = 800 is in front of both cameras,
  // z = 2500 in front of the left one only.
  const Eigen::Vector4d seen_from_left(30, 20, 800, 1);
  const Eigen::Vector4d beyond(30, 20, 2500, 1);
  const auto in_front =
      triangulate(left, turned, (left * seen_from_left).hnormalized(), (turned * seen_from_left).hnormalized());
  ASSERT_TRUE(in_front) << in_front.message();
  EXPECT_MATRIX_NEAR(in_front->position, seen_from_left.head<3>(), 1e-6);
  const auto right_behind = triangulate(left, turned, (left * beyond).hnormalized(), (turned * beyond).hnormalized());
  ASSERT_FALSE(right_behind);
  EXPECT_NE(right_behind.message().find("behind the right camera"), std::string::npos) << right_behind.message();
}

TEST(Triangulation, NoConvergenceWithinMaxIterationsIsAnError) {
  const auto rig = randomRig();
  TriangulationOptions one_step;
  one_step.max_iterations = 1;  // one Newton step from the linear start cannot be confirmed converged
  auto hurried = StereoTriangulator::create(rig.left.projection(), rig.right.projection(), one_step);
  auto patient = StereoTriangulator::create(rig.left.projection(), rig.right.projection());
  ASSERT_TRUE(hurried && patient);
  const Eigen::Vector3d truth = rig.randomScenePoint();
  const Eigen::Vector2d left = rig.left.project(truth) + Eigen::Vector2d(0.4, -0.3);
  const Eigen::Vector2d right = rig.right.project(truth) + Eigen::Vector2d(-0.5, 0.2);
  const auto failed = hurried->triangulate(left, right);
  ASSERT_FALSE(failed);
  EXPECT_NE(failed.message().find("did not converge in 1 iterations"), std::string::npos) << failed.message();
  EXPECT_TRUE(patient->triangulate(left, right)) << "the default iteration budget converges";
  // Noise-free pixels: the linear start is already the minimum, one step confirms it.
  EXPECT_TRUE(hurried->triangulate(rig.left.project(truth), rig.right.project(truth)));
}

TEST(Triangulation, NonFiniteOrDegenerateInputIsAnError) {
  const ProjectionMatrix left = parallelProjection(1000, 640, 480, Eigen::Vector3d::Zero());
  const ProjectionMatrix right = parallelProjection(1000, 640, 480, Eigen::Vector3d(100, 0, 0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  const auto nan_pixel = triangulate(left, right, Eigen::Vector2d(nan, 480), Eigen::Vector2d(600, 480));
  ASSERT_FALSE(nan_pixel);
  EXPECT_NE(nan_pixel.message().find("non-finite pixel"), std::string::npos) << nan_pixel.message();
  const auto inf_pixel = triangulate(left, right, Eigen::Vector2d(700, 480), Eigen::Vector2d(600, inf));
  ASSERT_FALSE(inf_pixel);
  EXPECT_NE(inf_pixel.message().find("non-finite pixel"), std::string::npos) << inf_pixel.message();

  ProjectionMatrix bad_right = right;
  bad_right(1, 3) = nan;
  const auto nan_matrix = StereoTriangulator::create(left, bad_right);
  ASSERT_FALSE(nan_matrix);
  EXPECT_NE(nan_matrix.message().find("right projection matrix has a non-finite entry"), std::string::npos)
      << nan_matrix.message();

  ProjectionMatrix singular_left = left;
  singular_left.row(2).head<3>() = singular_left.row(0).head<3>();  // rank-2 block
  const auto singular = StereoTriangulator::create(singular_left, right);
  ASSERT_FALSE(singular);
  EXPECT_NE(singular.message().find("left projection matrix is degenerate"), std::string::npos) << singular.message();
}

TEST(Triangulation, BadOptionsAndBatchSizesAreContractErrors) {
  const ProjectionMatrix left = parallelProjection(1000, 640, 480, Eigen::Vector3d::Zero());
  const ProjectionMatrix right = parallelProjection(1000, 640, 480, Eigen::Vector3d(100, 0, 0));
  TriangulationOptions no_iterations;
  no_iterations.max_iterations = 0;
  EXPECT_THROW((void)StereoTriangulator::create(left, right, no_iterations), ContractError);
  TriangulationOptions negative_angle;
  negative_angle.min_ray_angle_rad = -1.0;
  EXPECT_THROW((void)StereoTriangulator::create(left, right, negative_angle), ContractError);

  auto triangulator = StereoTriangulator::create(left, right);
  ASSERT_TRUE(triangulator) << triangulator.message();
  const std::vector<Eigen::Vector2d> two(2, Eigen::Vector2d(700, 480));
  const std::vector<Eigen::Vector2d> three(3, Eigen::Vector2d(600, 480));
  EXPECT_THROW((void)triangulator->triangulateBatch(two, three), ContractError);
}

TEST(Triangulation, BatchEqualsSinglePointsAndKeepsGoingAfterAFailure) {
  const auto rig = randomRig();
  auto triangulator = StereoTriangulator::create(rig.left.projection(), rig.right.projection());
  ASSERT_TRUE(triangulator) << triangulator.message();
  std::vector<Eigen::Vector2d> lefts, rights;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d truth = rig.randomScenePoint();
    lefts.push_back(rig.left.project(truth) + Eigen::Vector2d(gaussian(0.3), gaussian(0.3)));
    rights.push_back(rig.right.project(truth) + Eigen::Vector2d(gaussian(0.3), gaussian(0.3)));
  }
  lefts[40].x() = std::numeric_limits<double>::quiet_NaN();
  const auto batch = triangulator->triangulateBatch(lefts, rights);
  ASSERT_EQ(batch.size(), lefts.size());
  for (size_t i = 0; i < lefts.size(); ++i) {
    const auto single = triangulator->triangulate(lefts[i], rights[i]);
    ASSERT_EQ(batch[i].isOk(), single.isOk()) << i;
    if (i == 40) {
      EXPECT_FALSE(batch[i]);
      continue;
    }
    ASSERT_TRUE(batch[i]) << batch[i].message();
    EXPECT_EQ(batch[i]->position, single->position);
    EXPECT_EQ(batch[i]->residual_px, single->residual_px);
  }
}

// Hot path: a 1,000-point seam through one triangulator. The per-point path must not
// allocate (counted by the operator new replacement above). Speed is measured by the
// benchmarks (tests/benchmarks), never asserted here.
TEST(Triangulation, ThousandPointSeamDoesNotAllocate) {
  const auto rig = randomRig();
  auto triangulator = StereoTriangulator::create(rig.left.projection(), rig.right.projection());
  ASSERT_TRUE(triangulator) << triangulator.message();
  constexpr int kPoints = 1000;
  std::vector<Eigen::Vector2d> lefts, rights;
  for (int i = 0; i < kPoints; ++i) {
    const double s = static_cast<double>(i) / kPoints;
    const Eigen::Vector3d truth = rig.scene_centre + Eigen::Vector3d(-100 + 200 * s, 20 * std::sin(6 * s), 10 * s);
    lefts.push_back(rig.left.project(truth) + Eigen::Vector2d(gaussian(0.3), gaussian(0.3)));
    rights.push_back(rig.right.project(truth) + Eigen::Vector2d(gaussian(0.3), gaussian(0.3)));
  }
  int succeeded = 0;
  const long allocations_before = allocationCount();
  for (int run = 0; run < 30; ++run) {
    for (int i = 0; i < kPoints; ++i) {
      const auto point = triangulator->triangulate(lefts[i], rights[i]);
      succeeded += point.isOk() && point->position.allFinite() ? 1 : 0;
    }
  }
  EXPECT_EQ(allocationCount() - allocations_before, 0);
  const long probe_before = allocationCount();
  {
    const std::vector<int> probe(10, 1);
    EXPECT_EQ(probe.size(), 10u);
  }
  EXPECT_EQ(allocationCount() - probe_before, 1) << "the allocation counter must see a vector's allocation";
  EXPECT_EQ(succeeded, 30 * kPoints);
}

// PSVS virtual cameras (seed 000 eq. 9) as projection matrices: triangulate() must equal
// PsvsModel::triangulate(), for the ordinary rig (l = m = 0) and with refraction terms.
class TriangulationPsvs : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(TriangulationPsvs, VirtualCamerasReproduceEquationNine) {
  PsvsParameters parameters;
  parameters.image_width = 1280;
  parameters.image_height = 1024;
  parameters.a_u = 1500;
  parameters.a_v = 1480;
  parameters.u_l0 = 320;
  parameters.u_r0 = 960;
  parameters.v_0 = 512;
  parameters.b = 60;
  parameters.l = GetParam().first;
  parameters.m = GetParam().second;
  const PsvsModel model(parameters);
  auto triangulator = StereoTriangulator::create(model.leftProjection(), model.rightProjection());
  ASSERT_TRUE(triangulator) << triangulator.message();

  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d truth(uniform(-60, 60), uniform(-60, 60), uniform(250, 900));
    const auto exact = model.project(truth);
    ASSERT_TRUE(exact.has_value());
    const auto psvs_exact = model.triangulate(*exact);
    ASSERT_TRUE(psvs_exact) << psvs_exact.message();
    const auto ours_exact = triangulator->triangulate(exact->left, exact->right);
    ASSERT_TRUE(ours_exact) << ours_exact.message();
    EXPECT_MATRIX_NEAR(ours_exact->position, *psvs_exact, 1e-9 * truth.norm());

    // Noisy u_l, u_r, v_r (what eq. 9 uses); v_l made consistent with eq. 9's answer. If
    // the virtual cameras are eq. 9, the four pixels fit that point exactly.
    PsvsPixelPair noisy = *exact;
    noisy.left.x() += gaussian(0.5);
    noisy.right.x() += gaussian(0.5);
    noisy.right.y() += gaussian(0.5);
    const auto psvs_noisy = model.triangulate(noisy);
    ASSERT_TRUE(psvs_noisy) << psvs_noisy.message();
    const auto reprojected = model.project(*psvs_noisy);
    ASSERT_TRUE(reprojected.has_value());
    EXPECT_NEAR(reprojected->right.y(), noisy.right.y(), 1e-9);
    noisy.left.y() = reprojected->left.y();
    const auto ours_noisy = triangulator->triangulate(noisy.left, noisy.right);
    ASSERT_TRUE(ours_noisy) << ours_noisy.message();
    EXPECT_MATRIX_NEAR(ours_noisy->position, *psvs_noisy, 1e-9 * truth.norm());
    EXPECT_LT(ours_noisy->residual_px, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(RefractionTerms, TriangulationPsvs,
                         ::testing::Values(std::make_pair(0.0, 0.0), std::make_pair(4.0, 1.5),
                                           std::make_pair(-2.0, 3.0)));

}  // namespace
}  // namespace seampilot
