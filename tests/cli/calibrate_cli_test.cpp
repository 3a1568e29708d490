// seampilot-cli calibrate, run in process: the files each subcommand writes, its reports and
// its errors (real OpenCV stereo set; synthesized hand-eye samples, DLT rig and PSVS views).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "cli/cli_runner.h"
#include "seampilot/core/calibration.h"
#include "seampilot/core/dlt_rig.h"
#include "seampilot/core/hand_eye.h"
#include "seampilot/core/psvs_calibration.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

using test::runCli;

std::string samplesDir() {
  return (test::sharedDataDir() / "opencv-samples").string();
}

nlohmann::json readJson(const std::filesystem::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

TEST(CalibrateCli, StereoOnTheRealSetWritesTheRigAndReports) {
  const auto out = test::tempDir() / "rig";
  const auto run = runCli({"calibrate", "stereo", "--left", samplesDir() + "/left*.jpg", "--right",
                           samplesDir() + "/right*.jpg", "--board", "chessboard:9x6:25", "--out", out.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("average epipolar error"), std::string::npos);
  auto rig = readStereoRig(out);
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_NEAR(rig->baseline(), 3.33 * 25, 1.5);
  const auto report = readJson(out / "report.json");
  EXPECT_LE(report["rms_px"].get<double>(), 0.35);
  EXPECT_LE(report["average_epipolar_error_px"].get<double>(), 0.25);
  EXPECT_EQ(report["pairs"].size(), 9u);
  EXPECT_TRUE(std::filesystem::exists(out / "report.txt"));
  EXPECT_TRUE(std::filesystem::exists(out / "left.yml"));
}

TEST(CalibrateCli, StereoListsAndSkipsPairsWithoutTheBoard) {
  const auto dir = test::tempDir();
  // A blank image in place of right03: that pair is skipped and named.
  for (int i = 1; i <= 5; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%02d.png", i);
    const cv::Mat left =
        cv::imread(samplesDir() + "/left" + std::string(name).substr(0, 2) + ".jpg", cv::IMREAD_GRAYSCALE);
    cv::Mat right = cv::imread(samplesDir() + "/right" + std::string(name).substr(0, 2) + ".jpg", cv::IMREAD_GRAYSCALE);
    if (i == 3) right = cv::Mat(right.size(), CV_8U, cv::Scalar(128));
    ASSERT_TRUE(cv::imwrite((dir / std::string("l").append(name)).string(), left));
    ASSERT_TRUE(cv::imwrite((dir / std::string("r").append(name)).string(), right));
  }
  const auto run = runCli({"calibrate", "stereo", "--left", (dir / "l*.png").string(), "--right",
                           (dir / "r*.png").string(), "--board", "chessboard:9x6:1", "--out", (dir / "out").string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("l03.png | r03.png (board not found in the right image)"), std::string::npos) << run.out;
  const auto report = readJson(dir / "out" / "report.json");
  EXPECT_EQ(report["pairs"].size(), 4u);
  ASSERT_EQ(report["skipped_pairs"].size(), 1u);
}

TEST(CalibrateCli, IntrinsicsWritesOpenCvAndRosFiles) {
  const auto out = test::tempDir() / "cam";
  const auto run = runCli({"calibrate", "intrinsics", "--images", samplesDir() + "/left0[1-6].jpg", "--board",
                           "chessboard:9x6:25", "--out", out.string(), "--drop", "left02.jpg"});
  ASSERT_EQ(run.code, 0) << run.err;
  auto camera = readOpenCvCameraFile(out / "camera.yml");
  ASSERT_TRUE(camera) << camera.message();
  EXPECT_EQ(camera->per_view_reprojection_errors_px.size(), 5u);
  EXPECT_LE(camera->avg_reprojection_error_px, 0.30);
  auto ros = readRosCameraInfo(out / "camera_info.yaml");
  ASSERT_TRUE(ros) << ros.message();
  EXPECT_NEAR(ros->fx, camera->camera.fx, 1e-9);
  const auto report = readJson(out / "report.json");
  EXPECT_EQ(report["kind"], "intrinsics");
  EXPECT_TRUE(report.contains("coverage"));
  EXPECT_TRUE(report["std_deviations"].contains("fx"));
}

TEST(CalibrateCli, BadArgumentsAreUsageOrClearErrors) {
  const auto out = (test::tempDir() / "x").string();
  auto board = runCli({"calibrate", "intrinsics", "--images", samplesDir() + "/left01.jpg", "--board",
                       "chessboard:9x:25", "--out", out});
  EXPECT_EQ(board.code, 2);
  EXPECT_NE(board.err.find("chessboard:9x:25"), std::string::npos) << board.err;
  auto nothing = runCli({"calibrate", "intrinsics", "--images", samplesDir() + "/nope*.jpg", "--board",
                         "chessboard:9x6:25", "--out", out});
  EXPECT_EQ(nothing.code, 1);
  EXPECT_NE(nothing.err.find("nope*.jpg' matches no file"), std::string::npos) << nothing.err;
  auto counts = runCli({"calibrate", "stereo", "--left", samplesDir() + "/left0[1-3].jpg", "--right",
                        samplesDir() + "/right0[1-2].jpg", "--board", "chessboard:9x6:25", "--out", out});
  EXPECT_EQ(counts.code, 1);
  EXPECT_NE(counts.err.find("--left gives 3 images but --right 2"), std::string::npos) << counts.err;
  auto few = runCli({"calibrate", "intrinsics", "--images", samplesDir() + "/left01.jpg", "--board",
                     "chessboard:9x6:25", "--out", out});
  EXPECT_EQ(few.code, 1);
  EXPECT_NE(few.err.find("too few views"), std::string::npos) << few.err;
  auto none = runCli({"calibrate"});
  EXPECT_EQ(none.code, 2);
}

TEST(CalibrateCli, HandEyeFromAPoseFileAndReSolvedFromTheSavedSamples) {
  const auto dir = test::tempDir();
  // Camera file and samples with detections (no images: the robot poses and corners only).
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 530;
  camera.cx = 320;
  camera.cy = 240;
  ASSERT_TRUE(writeRosCameraInfo(dir / "camera_info.yaml", camera, "tool"));
  const BoardSpec board = parseBoardSpec("chessboard:9x6:25").value();
  const Isometry3 flange_from_camera = syntheticFlangeFromCamera();
  const Isometry3 world_from_board = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(700, 0, 0));
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 0.1);
  HandEyeSampleSet set{board.toString(), {}};
  const Eigen::Vector3d centre(100, 62.5, 0);
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d axis = Eigen::Vector3d(std::cos(1.7 * i), std::sin(1.7 * i), 0).normalized();
    const Eigen::Matrix3d tilt = Eigen::AngleAxisd(degToRad(10.0 + 2.0 * i), axis).toRotationMatrix();
    const Eigen::Matrix3d roll =
        Eigen::AngleAxisd(degToRad(-40.0 + 7.0 * i), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d board_rotation_camera = tilt * roll;  // camera z along board +z
    const Eigen::Vector3d position = centre - board_rotation_camera.col(2) * (450.0 + 10 * i);
    const Isometry3 board_from_camera = makeIsometry(board_rotation_camera, position);
    HandEyeSample sample;
    for (const auto& p : board.objectPointsEigen()) {
      const Eigen::Vector2d pixel = camera.project(board_from_camera.inverse() * p);
      sample.image_points.emplace_back(static_cast<float>(pixel.x() + noise(rng)),
                                       static_cast<float>(pixel.y() + noise(rng)));
    }
    sample.world_from_flange = world_from_board * board_from_camera * flange_from_camera.inverse();
    set.samples.push_back(sample);
  }
  ASSERT_TRUE(writeHandEyeSamples(dir / "poses.yml", set));
  const auto out = dir / "he";
  const auto run = runCli({"calibrate", "handeye", "--poses", (dir / "poses.yml").string(), "--camera",
                           (dir / "camera_info.yaml").string(), "--out", out.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("Tsai"), std::string::npos);
  EXPECT_NE(run.out.find("Daniilidis"), std::string::npos);
  auto first = readHandEye(out / "handeye.yml");
  ASSERT_TRUE(first) << first.message();
  EXPECT_LE(radToDeg(rotationDistance(first->rotation(), flange_from_camera.rotation())), 0.1);
  EXPECT_LE((first->translation() - flange_from_camera.translation()).norm(), 1.0);
  const auto report = readJson(out / "report.json");
  EXPECT_EQ(report["methods"].size(), 5u);
  EXPECT_TRUE(report["refined_at_least_as_good_as_best"].get<bool>());
  EXPECT_TRUE(report["pose_diversity"].contains("score"));
  const auto diversity = runCli({"calibrate", "handeye", "--poses", (dir / "poses.yml").string(), "--diversity-only"});
  ASSERT_EQ(diversity.code, 0) << diversity.err;
  EXPECT_NE(diversity.out.find("pose diversity"), std::string::npos) << diversity.out;
  const auto no_camera =
      runCli({"calibrate", "handeye", "--poses", (dir / "poses.yml").string(), "--out", out.string()});
  EXPECT_EQ(no_camera.code, 2);
  EXPECT_NE(no_camera.err.find("--camera is required"), std::string::npos) << no_camera.err;
  // Re-solve later from what was saved, without the robot.
  const auto again_dir = dir / "again";
  const auto again = runCli({"calibrate", "handeye", "--poses", (out / "samples" / "samples.yml").string(), "--camera",
                             (dir / "camera_info.yaml").string(), "--out", again_dir.string()});
  ASSERT_EQ(again.code, 0) << again.err;
  auto second = readHandEye(again_dir / "handeye.yml");
  ASSERT_TRUE(second);
  EXPECT_MATRIX_NEAR(second->matrix(), first->matrix(), 1e-6);
}

TEST(CalibrateCli, DltFromRenderedRigImages) {
  const auto dir = test::tempDir();
  DltRigLayout layout = defaultDltRigLayout();
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 530;
  camera.cx = 320;
  camera.cy = 240;
  const Isometry3 left = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(60, 0, 0));
  const Isometry3 right = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-60, 0, 0));
  for (const auto& t : layout.targets) {
    layout.left_guess_px.push_back(camera.project(left * t) + Eigen::Vector2d(2, 1));
    layout.right_guess_px.push_back(camera.project(right * t) + Eigen::Vector2d(-1, 2));
  }
  ASSERT_TRUE(writeDltRigLayout(dir / "rig.yml", layout));
  DltRigRenderOptions render;
  render.noise_sigma = 1.0;
  ASSERT_TRUE(cv::imwrite((dir / "left.png").string(), toGrey8(renderDltRig(layout, camera, left, render))));
  render.noise_seed = 2;
  ASSERT_TRUE(cv::imwrite((dir / "right.png").string(), toGrey8(renderDltRig(layout, camera, right, render))));
  const auto out = dir / "dlt";
  const auto run =
      runCli({"calibrate", "dlt", "--rig", (dir / "rig.yml").string(), "--left", (dir / "left.png").string(), "--right",
              (dir / "right.png").string(), "--target-radius", "5.3", "--out", out.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  const auto report = readJson(out / "report.json");
  EXPECT_EQ(report["used_targets"].size(), 30u);
  EXPECT_LE(report["left"]["rms_reprojection_px"].get<double>(), 0.15);
  EXPECT_EQ(report["error_vs_distance"].size(), 11u);
  EXPECT_FALSE(cv::imread((out / "accuracy.png").string()).empty());
  cv::FileStorage fs((out / "dlt.yml").string(), cv::FileStorage::READ);
  cv::Mat p;
  fs["P_left"] >> p;
  EXPECT_EQ(p.rows, 3);
  EXPECT_EQ(p.cols, 4);
  // Without guesses the targets cannot be numbered.
  DltRigLayout bare = defaultDltRigLayout();
  ASSERT_TRUE(writeDltRigLayout(dir / "bare.yml", bare));
  const auto bad =
      runCli({"calibrate", "dlt", "--rig", (dir / "bare.yml").string(), "--left", (dir / "left.png").string(),
              "--right", (dir / "right.png").string(), "--out", out.string()});
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("left_guess_px"), std::string::npos) << bad.err;
}

TEST(CalibrateCli, PsvsFromCoveredPathViews) {
  const auto dir = test::tempDir();
  const PsvsParameters truth = makeSyntheticPsvs(2.0, 1.0);
  const BoardSpec board = parseBoardSpec("chessboard:9x6:6").value();
  const double angles[][2] = {{0, 0}, {35, 0}, {-35, 5}, {0, 35}, {5, -35}};
  std::string distances;
  std::vector<double> depths;
  const Eigen::Vector3d centre(24, 15, 0);
  for (int i = 0; i < 5; ++i) {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(degToRad(angles[i][1]), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(degToRad(angles[i][0]), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Isometry3 camera_from_board = makeIsometry(r, Eigen::Vector3d(0, 0, 350.0 + 10 * i) - r * centre);
    if (i > 0) distances += ",";
    distances += std::to_string(camera_from_board.translation().z());
    depths.push_back(camera_from_board.translation().z());
    BoardRenderOptions render;
    render.supersample = 2;
    for (PsvsView view : {PsvsView::kLeft, PsvsView::kRight}) {
      const cv::Mat image = renderChessboard(board, psvsVirtualCamera(truth, view),
                                             psvsViewFromCamera(truth, view) * camera_from_board, render);
      const std::string name = std::string(view == PsvsView::kLeft ? "L" : "R") + std::to_string(i) + ".png";
      ASSERT_TRUE(cv::imwrite((dir / name).string(), toGrey8(image)));
    }
  }
  const auto out = dir / "psvs";
  const auto run =
      runCli({"calibrate", "psvs", "--left-view", (dir / "L*.png").string(), "--right-view", (dir / "R*.png").string(),
              "--distances", distances, "--board", board.toString(), "--out", out.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  auto rig = readPsvsRig(out / "psvs.yml");
  ASSERT_TRUE(rig) << rig.message();
  // The command is calibratePsvs on the detections of those files (its accuracy is measured in
  // core/psvs_calibration_test.cpp with more poses); only a sanity bound against the truth here.
  std::vector<PsvsBoardPose> poses;
  for (int i = 0; i < 5; ++i) {
    const std::string index = std::to_string(i);
    poses.push_back(
        {index, detectBoard(cv::imread((dir / ("L" + index + ".png")).string(), cv::IMREAD_GRAYSCALE), board).value(),
         detectBoard(cv::imread((dir / ("R" + index + ".png")).string(), cv::IMREAD_GRAYSCALE), board).value(),
         depths[static_cast<size_t>(i)]});
  }
  auto direct = calibratePsvs(board, poses);
  ASSERT_TRUE(direct) << direct.message();
  EXPECT_NEAR(rig->b, direct->parameters.b, 1e-4);
  EXPECT_NEAR(rig->l, direct->parameters.l, 1e-4);
  EXPECT_NEAR(rig->m, direct->parameters.m, 1e-4);
  EXPECT_NEAR(rig->u_l0, direct->parameters.u_l0, 1e-4);
  EXPECT_NEAR(rig->b, truth.b, 0.1 * truth.b);
  EXPECT_EQ(readJson(out / "report.json")["kind"], "psvs");
  const auto wrong =
      runCli({"calibrate", "psvs", "--left-view", (dir / "L*.png").string(), "--right-view", (dir / "R*.png").string(),
              "--distances", "350,360", "--board", board.toString(), "--out", out.string()});
  EXPECT_EQ(wrong.code, 1);
  EXPECT_NE(wrong.err.find("--distances gives 2 values for 5"), std::string::npos) << wrong.err;
}

TEST(CalibrateCli, IntrinsicsFromRenderedCharucoViews) {
  // Eight synthesized ChArUco views (two running off the image), written as PNG files.
  const BoardSpec board = parseBoardSpec("charuco:9x6:20").value();
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 530.0;
  camera.fy = 532.0;
  camera.cx = 318.0;
  camera.cy = 243.0;
  camera.distortion = {-0.2, 0.06, 0.0008, -0.0005, 0.0, 0, 0, 0};
  const auto dir = test::tempDir();
  const Eigen::Vector3d centre(board.gridWidthMm() / 2, board.gridHeightMm() / 2, 0);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(degToRad(test::uniform(-20, 20)), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(degToRad(test::uniform(-35, 35)), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(degToRad(test::uniform(-35, 35)), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const double x = i == 0 ? -170 : i == 1 ? 170 : test::uniform(-60, 60);
    const Eigen::Vector3d where(x, test::uniform(-40, 40), test::uniform(340, 420));
    cv::Mat image = renderCharucoBoard(board, camera, makeIsometry(r, where - r * centre));
    addSensorNoise(image, 1.0, 40 + i);
    ASSERT_TRUE(cv::imwrite((dir / ("view" + std::to_string(i) + ".png")).string(), toGrey8(image)));
  }
  const auto out = dir / "cam";
  const auto run = runCli({"calibrate", "intrinsics", "--images", (dir / "view*.png").string(), "--board",
                           "charuco:9x6:20", "--out", out.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("charuco:9x6:20:15:DICT_4X4_50"), std::string::npos) << run.out;
  auto file = readOpenCvCameraFile(out / "camera.yml");
  ASSERT_TRUE(file) << file.message();
  EXPECT_EQ(file->per_view_reprojection_errors_px.size(), 8u);
  EXPECT_LE(file->avg_reprojection_error_px, 0.1);
  EXPECT_NEAR(file->camera.fx, camera.fx, 2.0);
  EXPECT_NEAR(file->camera.fy, camera.fy, 2.0);
  EXPECT_NEAR(file->camera.cx, camera.cx, 2.0);
  EXPECT_NEAR(file->camera.cy, camera.cy, 2.0);
  const auto report = readJson(out / "report.json");
  EXPECT_EQ(report["board"], "charuco:9x6:20:15:DICT_4X4_50");
  auto bad = runCli({"calibrate", "intrinsics", "--images", (dir / "view*.png").string(), "--board",
                     "charuco:9x6:20:15:DICT_9X9_1", "--out", out.string()});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown dictionary 'DICT_9X9_1'"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace seampilot
