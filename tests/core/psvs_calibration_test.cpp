// PSVS parameter estimation (psvs_calibration.h) on synthesized covered-path views of a
// chessboard through the synthetic PSVS (512 x 512, a_u = a_v = 1000 px, b = 80 mm).
#include "seampilot/core/psvs_calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

struct PsvsScenario {
  PsvsParameters truth = makeSyntheticPsvs(2.5, 1.5);
  BoardSpec board = parseBoardSpec("chessboard:9x6:6").value();
  std::vector<PsvsBoardPose> poses;
  std::vector<Isometry3> camera_from_board;
};

// Board poses at 330-420 mm, tilted up to 35 degrees (Zhang needs the tilt to pin a_u down in
// this narrow view); each rendered in both virtual views.
const PsvsScenario& scenario() {
  static const PsvsScenario s = [] {
    PsvsScenario result;
    const double angles[][3] = {{0, 0, 0},   {35, 0, 5},    {-35, 5, -5},   {0, 35, 10}, {5, -35, 0},
                                {25, 25, 0}, {-25, -25, 8}, {-25, 25, -10}, {25, -25, 4}};
    const Eigen::Vector3d centre(result.board.gridWidthMm() / 2, result.board.gridHeightMm() / 2, 0);
    int index = 0;
    for (const auto& a : angles) {
      const Eigen::Matrix3d r = (Eigen::AngleAxisd(degToRad(a[2]), Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(degToRad(a[1]), Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(degToRad(a[0]), Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
      const Eigen::Vector3d where(3.0 * (index % 3 - 1), 2.0 * (index % 2), 330.0 + 11.0 * index);
      const Isometry3 camera_from_board = makeIsometry(r, where - r * centre);
      PsvsBoardPose pose;
      pose.name = "pose" + std::to_string(index);
      pose.board_depth_mm = camera_from_board.translation().z();
      BoardRenderOptions render;
      render.supersample = 3;
      for (PsvsView view : {PsvsView::kLeft, PsvsView::kRight}) {
        cv::Mat image = renderChessboard(result.board, psvsVirtualCamera(result.truth, view),
                                         psvsViewFromCamera(result.truth, view) * camera_from_board, render);
        addSensorNoise(image, 1.0, static_cast<std::uint64_t>(2 * index + (view == PsvsView::kLeft ? 0 : 1)));
        auto detection = detectBoard(toGrey8(image), result.board);
        (view == PsvsView::kLeft ? pose.left_view : pose.right_view) = detection.value();
      }
      result.poses.push_back(pose);
      result.camera_from_board.push_back(camera_from_board);
      ++index;
    }
    return result;
  }();
  return s;
}

TEST(PsvsCalibration, RecoversAllEightParametersFromSynthesizedViews) {
  const PsvsScenario& s = scenario();
  for (const auto& pose : s.poses) {
    ASSERT_TRUE(pose.left_view.found) << pose.name;
    ASSERT_TRUE(pose.right_view.found) << pose.name;
  }
  auto calibration = calibratePsvs(s.board, s.poses);
  ASSERT_TRUE(calibration) << calibration.message();
  const PsvsParameters& p = calibration->parameters;
  const PsvsParameters& t = s.truth;
  // Measured accuracy (docs/calibration.md; the issue sets no target): this run gives a_u +1.6,
  // a_v +1.2, principal points within 0.7 px, b +1.3, l +0.05, m -0.9 mm. The tolerances are
  // about twice that. b and m follow a_u: a 0.16 % scale error moves the depths by 0.6 mm.
  EXPECT_NEAR(p.a_u, t.a_u, 3.0);
  EXPECT_NEAR(p.a_v, t.a_v, 3.0);
  EXPECT_NEAR(p.u_l0, t.u_l0, 1.5);
  EXPECT_NEAR(p.u_r0, t.u_r0, 1.5);
  EXPECT_NEAR(p.v_0, t.v_0, 1.5);
  EXPECT_NEAR(p.b, t.b, 2.5);
  EXPECT_NEAR(p.l, t.l, 0.3);
  EXPECT_NEAR(p.m, t.m, 2.0);
  EXPECT_TRUE(calibration->warnings.empty()) << calibration->warnings.front();
  // What matters downstream: points triangulated with the estimate against the truth.
  const PsvsModel truth_model(t), estimate(p);
  double sum = 0.0;
  int count = 0;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      const Eigen::Vector3d point(8.0 * i, 8.0 * j, 380.0);
      const auto pixels = truth_model.project(point);
      ASSERT_TRUE(pixels.has_value());
      auto measured = estimate.triangulate(*pixels);
      ASSERT_TRUE(measured) << measured.message();
      sum += (*measured - point).squaredNorm();
      ++count;
    }
  }
  const double rms = std::sqrt(sum / count);
  EXPECT_LE(rms, 1.0);
  std::printf(
      "[ psvs ] a_u %+.3f a_v %+.3f u_l0 %+.3f u_r0 %+.3f v_0 %+.3f px, b %+.4f l %+.4f m %+.4f mm; "
      "3D RMS at 380 mm %.3f mm\n",
      p.a_u - t.a_u, p.a_v - t.a_v, p.u_l0 - t.u_l0, p.u_r0 - t.u_r0, p.v_0 - t.v_0, p.b - t.b, p.l - t.l, p.m - t.m,
      rms);
}

TEST(PsvsCalibration, ADepthErrorMovesBByMinusTwiceIt) {
  const PsvsScenario& s = scenario();
  auto exact = calibratePsvs(s.board, s.poses);
  ASSERT_TRUE(exact) << exact.message();
  auto shifted_poses = s.poses;
  for (auto& pose : shifted_poses) pose.board_depth_mm += 1.0;
  auto shifted = calibratePsvs(s.board, shifted_poses);
  ASSERT_TRUE(shifted) << shifted.message();
  EXPECT_NEAR(shifted->parameters.b - exact->parameters.b, -2.0, 1e-6);
  EXPECT_NEAR(shifted->parameters.l - exact->parameters.l, 0.0, 1e-6);  // l comes from t_L.z - t_R.z
  EXPECT_NEAR(shifted->parameters.m - exact->parameters.m, 2.0, 1e-6);
}

TEST(PsvsCalibration, DegenerateInputsAreClearErrors) {
  const PsvsScenario& s = scenario();
  auto few = std::vector<PsvsBoardPose>(s.poses.begin(), s.poses.begin() + 3);
  few[1].right_view.found = false;
  auto too_few = calibratePsvs(s.board, few);
  ASSERT_FALSE(too_few);
  EXPECT_NE(too_few.message().find("too few poses"), std::string::npos) << too_few.message();
  EXPECT_NE(too_few.message().find("pose1"), std::string::npos) << too_few.message();
  auto bad_depth = s.poses;
  bad_depth[2].board_depth_mm = -5;
  auto depth = calibratePsvs(s.board, bad_depth);
  ASSERT_FALSE(depth);
  EXPECT_NE(depth.message().find("pose2"), std::string::npos) << depth.message();
}

}  // namespace
}  // namespace seampilot
