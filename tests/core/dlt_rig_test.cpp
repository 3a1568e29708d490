// DLT rig (seed 001 §3.2-3.4): LoG target detection, the layout file, DLT per camera and the
// 3D error against distance, on a synthesized 30-target rig seen by a 640 x 480 pair with
// f = 530 px and a 120 mm baseline.
#include "seampilot/core/dlt_rig.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <random>

#include "seampilot/core/scene_synth.h"
#include "seampilot/core/triangulation.h"
#include "test_support.h"

namespace seampilot {
namespace {

constexpr double kFocal = 530.0;
constexpr double kBaseline = 120.0;

PinholeCamera rigCamera(double cx) {
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = kFocal;
  camera.fy = kFocal + 1.5;
  camera.cx = cx;
  camera.cy = 241.0;
  return camera;
}

struct Pair {
  PinholeCamera left = rigCamera(318.0), right = rigCamera(323.0);
  // Left camera 60 mm left of the rig origin, right camera 60 mm right and toed in 1 degree.
  Isometry3 left_from_rig = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(kBaseline / 2, 0, 0));
  Isometry3 right_from_rig =
      makeIsometry(Eigen::AngleAxisd(degToRad(-1.0), Eigen::Vector3d::UnitY()).toRotationMatrix(),
                   Eigen::Vector3d::Zero()) *
      makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-kBaseline / 2, 0, 0));
};

std::vector<std::optional<Eigen::Vector2d>> project(const DltRigLayout& layout, const PinholeCamera& camera,
                                                    const Isometry3& camera_from_rig, double noise,
                                                    std::mt19937_64& rng) {
  std::normal_distribution<double> gauss(0.0, noise);
  std::vector<std::optional<Eigen::Vector2d>> pixels;
  for (const auto& target : layout.targets) {
    Eigen::Vector2d pixel = camera.project(camera_from_rig * target);
    if (noise > 0) pixel += Eigen::Vector2d(gauss(rng), gauss(rng));
    pixels.emplace_back(pixel);
  }
  return pixels;
}

TEST(LogKernel, IsZeroSumAndIgnoresLinearBrightness) {
  const cv::Mat kernel = logKernel(3.0);
  EXPECT_EQ(kernel.rows, 25);
  EXPECT_NEAR(cv::sum(kernel)[0], 0.0, 1e-12);
  // Eq. 16 at the centre: -1 / (pi sigma^4), up to the zero-sum shift.
  EXPECT_LT(kernel.at<double>(12, 12), 0.0);
  cv::Mat ramp(100, 100, CV_32F);
  for (int v = 0; v < 100; ++v)
    for (int u = 0; u < 100; ++u) ramp.at<float>(v, u) = static_cast<float>(50 + 0.7 * u + 0.3 * v);
  auto none = detectLogTargets(ramp, {});
  ASSERT_TRUE(none) << none.message();
  EXPECT_TRUE(none->empty());
}

TEST(LogTargets, FindsEveryTargetWithinFiveHundredthsOfAPixelDespiteARampAndNoise) {
  const DltRigLayout layout = defaultDltRigLayout();
  ASSERT_EQ(layout.targets.size(), 30u);
  const Pair pair;
  DltRigRenderOptions render;
  render.ramp_per_px = 0.15;  // +-48 grey levels across the image
  render.noise_sigma = 2.0;
  const cv::Mat image = renderDltRig(layout, pair.left, pair.left_from_rig, render);
  LogTargetOptions options;
  options.target_radius_px = 5.3;
  auto detections = detectLogTargets(toGrey8(image), options);
  ASSERT_TRUE(detections) << detections.message();
  std::mt19937_64 rng(1);
  const auto truth = project(layout, pair.left, pair.left_from_rig, 0.0, rng);
  std::vector<Eigen::Vector2d> guesses;
  for (const auto& t : truth) guesses.push_back(*t + Eigen::Vector2d(3, -2));  // a rough guess
  const auto matched = matchTargets(*detections, guesses, 8.0);
  double sum = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    ASSERT_TRUE(matched[i].has_value()) << "target " << i;
    sum += (*matched[i] - *truth[i]).squaredNorm();
  }
  const double rms = std::sqrt(sum / static_cast<double>(truth.size()));
  EXPECT_LE(rms, 0.05);
  EXPECT_EQ(detections->size(), 30u);
  std::printf("[ dlt ] LoG + template matching: RMS %.4f px against the true projections\n", rms);
}

// The target: 0.1 px noise; reprojection RMS <= 0.15 px; 3D RMS at 500 / 1000 / 1500
// mm within 1.5 x Z^2 sigma_d / (f B) with sigma_d = sqrt(2) 0.1 px.
TEST(DltRig, TenthOfAPixelMeetsTheReprojectionAndDistanceTargets) {
  const DltRigLayout layout = defaultDltRigLayout();
  const Pair pair;
  std::mt19937_64& rng = test::rng();
  auto calibration = calibrateDltRig(layout, project(layout, pair.left, pair.left_from_rig, 0.1, rng),
                                     project(layout, pair.right, pair.right_from_rig, 0.1, rng));
  ASSERT_TRUE(calibration) << calibration.message();
  EXPECT_LE(calibration->left.rms_reprojection_px, 0.15);
  EXPECT_LE(calibration->right.rms_reprojection_px, 0.15);
  EXPECT_EQ(calibration->used_targets.size(), 30u);
  EXPECT_NEAR(calibration->baseline_mm, kBaseline, 2.0);
  auto triangulator = StereoTriangulator::create(calibration->left.projection, calibration->right.projection);
  ASSERT_TRUE(triangulator);
  std::normal_distribution<double> noise(0.0, 0.1);
  const double sigma_d = std::sqrt(2.0) * 0.1;
  for (double distance : {500.0, 1000.0, 1500.0}) {
    double sum = 0.0;
    int count = 0;
    for (int draw = 0; draw < 20; ++draw) {
      for (int j = 0; j < 5; ++j) {
        for (int i = 0; i < 7; ++i) {
          const Eigen::Vector3d in_left((-0.3 + 0.1 * i) * distance, (-0.2 + 0.1 * j) * distance, distance);
          const Eigen::Vector3d rig_point = pair.left_from_rig.inverse() * in_left;
          const Eigen::Vector2d l = pair.left.project(in_left) + Eigen::Vector2d(noise(rng), noise(rng));
          const Eigen::Vector2d r =
              pair.right.project(pair.right_from_rig * rig_point) + Eigen::Vector2d(noise(rng), noise(rng));
          auto point = triangulator->triangulate(l, r);
          ASSERT_TRUE(point) << point.message();
          sum += (point->position - rig_point).squaredNorm();
          ++count;
        }
      }
    }
    const double rms = std::sqrt(sum / count);
    const double bound = distance * distance * sigma_d / (kFocal * kBaseline);
    EXPECT_LE(rms, 1.5 * bound) << distance << " mm";
    std::printf("[ dlt ] %4.0f mm: 3D RMS %.3f mm, bound Z^2 sd/(fB) %.3f mm (ratio %.2f)\n", distance, rms, bound,
                rms / bound);
  }
  // The report's own prediction agrees with the bound's order of magnitude.
  ASSERT_EQ(calibration->bins.size(), 11u);
  EXPECT_NEAR(calibration->bins.back().distance_mm, 1500.0, 1e-9);
  EXPECT_LT(calibration->bins.back().predicted_rms_mm, 2.0 * calibration->bins.back().bound_mm);
  EXPECT_GT(calibration->bins.back().predicted_rms_mm, 0.5 * calibration->bins.back().bound_mm);
}

TEST(DltRig, FromRenderedImagesWithReportAndPlot) {
  const DltRigLayout layout = defaultDltRigLayout();
  const Pair pair;
  DltRigRenderOptions render;
  render.ramp_per_px = -0.1;
  render.noise_sigma = 2.0;
  LogTargetOptions options;
  options.target_radius_px = 5.3;
  std::vector<std::optional<Eigen::Vector2d>> pixels[2];
  std::mt19937_64 rng(3);
  for (int c = 0; c < 2; ++c) {
    const PinholeCamera& camera = c == 0 ? pair.left : pair.right;
    const Isometry3& pose = c == 0 ? pair.left_from_rig : pair.right_from_rig;
    render.noise_seed = static_cast<std::uint64_t>(c + 5);
    auto detections = detectLogTargets(toGrey8(renderDltRig(layout, camera, pose, render)), options);
    ASSERT_TRUE(detections) << detections.message();
    std::vector<Eigen::Vector2d> guesses;
    for (const auto& t : project(layout, camera, pose, 0.0, rng)) guesses.push_back(*t + Eigen::Vector2d(-2, 2));
    pixels[c] = matchTargets(*detections, guesses, 8.0);
  }
  auto calibration = calibrateDltRig(layout, pixels[0], pixels[1]);
  ASSERT_TRUE(calibration) << calibration.message();
  EXPECT_LE(calibration->left.rms_reprojection_px, 0.15);
  EXPECT_LE(calibration->right.rms_reprojection_px, 0.15);
  const auto dir = test::tempDir();
  ASSERT_TRUE(writeDltAccuracyPlot(dir / "accuracy.png", *calibration));
  const cv::Mat plot = cv::imread((dir / "accuracy.png").string());
  EXPECT_EQ(plot.cols, 720);
  const std::string text = dltReportText(*calibration);
  EXPECT_NE(text.find("1500 mm"), std::string::npos);
  EXPECT_NE(dltReportJson(*calibration).find("error_vs_distance"), std::string::npos);
  std::printf("[ dlt ] from images: reprojection RMS %.4f / %.4f px\n", calibration->left.rms_reprojection_px,
              calibration->right.rms_reprojection_px);
}

TEST(DltRig, CoplanarCollinearAndTooFewTargetsAreClearErrors) {
  const Pair pair;
  std::mt19937_64 rng(1);
  DltRigLayout planar;
  for (int i = 0; i < 12; ++i) {
    planar.targets.emplace_back(-200 + 40 * i, (i % 3) * 60.0 - 60, 1000.0);
    planar.target_diameters_mm.push_back(20);
  }
  auto coplanar = calibrateDltRig(planar, project(planar, pair.left, pair.left_from_rig, 0.1, rng),
                                  project(planar, pair.right, pair.right_from_rig, 0.1, rng));
  ASSERT_FALSE(coplanar);
  EXPECT_NE(coplanar.message().find("left camera"), std::string::npos) << coplanar.message();
  EXPECT_NE(coplanar.message().find("coplanar"), std::string::npos) << coplanar.message();

  DltRigLayout line;
  for (int i = 0; i < 10; ++i) {
    line.targets.emplace_back(-200 + 40 * i, 0, 800 + 50 * i);
    line.target_diameters_mm.push_back(20);
  }
  auto collinear = calibrateDltRig(line, project(line, pair.left, pair.left_from_rig, 0.1, rng),
                                   project(line, pair.right, pair.right_from_rig, 0.1, rng));
  ASSERT_FALSE(collinear);
  EXPECT_NE(collinear.message().find("collinear"), std::string::npos) << collinear.message();

  const DltRigLayout layout = defaultDltRigLayout();
  auto left = project(layout, pair.left, pair.left_from_rig, 0.1, rng);
  for (size_t i = 5; i < left.size(); ++i) left[i].reset();
  auto few = calibrateDltRig(layout, left, project(layout, pair.right, pair.right_from_rig, 0.1, rng));
  ASSERT_FALSE(few);
  EXPECT_NE(few.message().find("left camera"), std::string::npos) << few.message();
  EXPECT_NE(few.message().find("6"), std::string::npos) << few.message();

  auto sizes = calibrateDltRig(layout, std::vector<std::optional<Eigen::Vector2d>>(3), left);
  ASSERT_FALSE(sizes);
  EXPECT_NE(sizes.message().find("the layout has 30"), std::string::npos) << sizes.message();
}

TEST(DltRigLayout, FileRoundTripAndErrors) {
  DltRigLayout layout = defaultDltRigLayout();
  layout.left_guess_px.assign(layout.targets.size(), Eigen::Vector2d(100, 120));
  layout.left_guess_px[3] = Eigen::Vector2d::Constant(std::nan(""));
  const auto dir = test::tempDir();
  ASSERT_TRUE(writeDltRigLayout(dir / "rig.yml", layout));
  auto read = readDltRigLayout(dir / "rig.yml");
  ASSERT_TRUE(read) << read.message();
  ASSERT_EQ(read->targets.size(), 30u);
  EXPECT_MATRIX_NEAR(read->targets[7], layout.targets[7], 1e-9);
  EXPECT_NEAR(read->target_diameters_mm[29], layout.target_diameters_mm[29], 1e-12);
  ASSERT_EQ(read->left_guess_px.size(), 30u);
  EXPECT_FALSE(read->left_guess_px[3].allFinite());
  EXPECT_TRUE(read->right_guess_px.empty());
  {
    cv::FileStorage fs((dir / "bad.yml").string(), cv::FileStorage::WRITE);
    fs << "target_count" << 8 << "targets" << cv::Mat::zeros(7, 3, CV_64F);
  }
  auto bad = readDltRigLayout(dir / "bad.yml");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("bad.yml"), std::string::npos) << bad.message();
  EXPECT_NE(bad.message().find("'targets'"), std::string::npos) << bad.message();
}

}  // namespace
}  // namespace seampilot
