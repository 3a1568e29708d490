// Camera and stereo calibration: the real OpenCV stereo chessboard set (targets of issue 6),
// synthetic boards with known cameras, the files, and the degenerate inputs.
#include "seampilot/core/calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "opencv_stereo_set.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

using test::sharedDataDir;
using test::tempDir;

// ---- Board specs ----

TEST(BoardSpec, ParsesEveryKind) {
  auto chess = parseBoardSpec("chessboard:9x6:25");
  ASSERT_TRUE(chess) << chess.message();
  EXPECT_EQ(chess->kind, BoardKind::kChessboard);
  EXPECT_EQ(chess->cols, 9);
  EXPECT_EQ(chess->rows, 6);
  EXPECT_DOUBLE_EQ(chess->square_mm, 25.0);
  EXPECT_EQ(chess->toString(), "chessboard:9x6:25");
  EXPECT_DOUBLE_EQ(chess->gridWidthMm(), 200.0);
  const auto points = chess->objectPoints();
  ASSERT_EQ(points.size(), 54u);
  EXPECT_FLOAT_EQ(points[10].x, 25.0f);
  EXPECT_FLOAT_EQ(points[10].y, 25.0f);

  auto circles = parseBoardSpec("circles:4x11:20.5");
  ASSERT_TRUE(circles) << circles.message();
  EXPECT_EQ(circles->kind, BoardKind::kCircles);
  auto acircles = parseBoardSpec("acircles:4x11:20");
  ASSERT_TRUE(acircles) << acircles.message();
  EXPECT_FLOAT_EQ(acircles->objectPoints()[4].x, 20.0f);  // second row shifted by one spacing
  auto charuco = parseBoardSpec("charuco:7x5:30:22");
  ASSERT_TRUE(charuco) << charuco.message();
  EXPECT_DOUBLE_EQ(charuco->marker_mm, 22.0);
}

TEST(BoardSpec, ErrorsNameTheValue) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "empty board type"},
      {"checkers:9x6:25", "unknown board type 'checkers'"},
      {"chessboard:9x6", "3 ':'-separated fields"},
      {"chessboard:96:25", "size '96' is not COLSxROWS"},
      {"chessboard:9x:25", "ROWS '' is not a positive integer"},
      {"chessboard:ax6:25", "COLS 'a' is not a positive integer"},
      {"chessboard:9x6:-3", "size in mm '-3'"},
      {"chessboard:9x6:abc", "size in mm 'abc'"},
      {"chessboard:1x6:25", "too small"},
      {"chessboard:6x6:25", "square chessboard"},
      {"charuco:7x5", "3 to 5 ':'-separated fields"},
      {"charuco:7x5:30:40", "MARKER_MM 40 must be smaller"},
  };
  for (const auto& [text, expected] : cases) {
    auto spec = parseBoardSpec(text);
    ASSERT_FALSE(spec) << text;
    EXPECT_NE(spec.message().find("board '" + text + "'"), std::string::npos) << spec.message();
    EXPECT_NE(spec.message().find(expected), std::string::npos) << text << ": " << spec.message();
  }
}

// ---- Synthetic boards ----

PinholeCamera syntheticCamera() {
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 530.0;
  camera.fy = 532.0;
  camera.cx = 318.0;
  camera.cy = 243.0;
  camera.distortion = {-0.25, 0.08, 0.0008, -0.0005, 0.0, 0, 0, 0};
  return camera;
}

// A board 30 x 20 squares of 20 mm seen from varied directions at 350-450 mm.
std::vector<Isometry3> syntheticBoardPoses(int count, const BoardSpec& board) {
  std::vector<Isometry3> poses;
  for (int i = 0; i < count; ++i) {
    const double ax = degToRad(test::uniform(-30, 30));
    const double ay = degToRad(test::uniform(-30, 30));
    const double az = degToRad(test::uniform(-15, 15));
    const Eigen::Matrix3d r =
        (Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ay, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(ax, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    const Eigen::Vector3d centre(board.gridWidthMm() / 2, board.gridHeightMm() / 2, 0);
    const Eigen::Vector3d where(test::uniform(-60, 60), test::uniform(-40, 40), test::uniform(350, 450));
    poses.push_back(makeIsometry(r, where - r * centre));
  }
  return poses;
}

std::vector<cv::Point2f> projectBoard(const PinholeCamera& camera, const Isometry3& camera_from_board,
                                      const BoardSpec& board) {
  std::vector<cv::Point2f> points;
  for (const auto& p : board.objectPointsEigen()) {
    const Eigen::Vector2d pixel = camera.project(camera_from_board * p);
    points.emplace_back(static_cast<float>(pixel.x()), static_cast<float>(pixel.y()));
  }
  return points;
}

TEST(BoardDetection, RenderedChessboardCornersWithinFiveHundredthsOfAPixel) {
  const BoardSpec board = parseBoardSpec("chessboard:9x6:20").value();
  const PinholeCamera camera = syntheticCamera();
  double sum_squared = 0.0;
  int count = 0;
  for (const Isometry3& pose : syntheticBoardPoses(3, board)) {
    cv::Mat image = renderChessboard(board, camera, pose);
    addSensorNoise(image, 1.0, 7);
    auto detection = detectBoard(toGrey8(image), board);
    ASSERT_TRUE(detection) << detection.message();
    ASSERT_TRUE(detection->found);
    const auto truth = projectBoard(camera, pose, board);
    for (size_t i = 0; i < truth.size(); ++i) {
      sum_squared += std::pow(cv::norm(detection->image_points[i] - truth[i]), 2);
      ++count;
    }
  }
  EXPECT_LE(std::sqrt(sum_squared / count), 0.05);
}

TEST(BoardDetection, NumbersTheCornersByTheBoardNotByTheImage) {
  // The board turned upside down in the image: corner 0 is still the one next to the dark
  // corner square, so a second camera seeing it the other way up numbers the corners alike.
  const BoardSpec board = parseBoardSpec("chessboard:9x6:20").value();
  const PinholeCamera camera = syntheticCamera();
  const Eigen::Vector3d centre(board.gridWidthMm() / 2, board.gridHeightMm() / 2, 0);
  for (double roll_deg : {0.0, 180.0, 100.0}) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(degToRad(roll_deg), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                              Eigen::AngleAxisd(degToRad(15.0), Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Isometry3 pose = makeIsometry(r, Eigen::Vector3d(0, 0, 420) - r * centre);
    auto detection = detectBoard(toGrey8(renderChessboard(board, camera, pose)), board);
    ASSERT_TRUE(detection) << detection.message();
    ASSERT_TRUE(detection->found) << roll_deg;
    const auto truth = projectBoard(camera, pose, board);
    EXPECT_LE(cv::norm(detection->image_points.front() - truth.front()), 0.2) << roll_deg;
    EXPECT_LE(cv::norm(detection->image_points.back() - truth.back()), 0.2) << roll_deg;
  }
}

TEST(BoardDetection, EmptyImageIsAnErrorAndAMissingBoardIsNotFound) {
  const BoardSpec board = parseBoardSpec("chessboard:9x6:20").value();
  auto empty = detectBoard(cv::Mat(), board);
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.message().find("empty image"), std::string::npos);
  auto blank = detectBoard(cv::Mat(480, 640, CV_8U, cv::Scalar(128)), board);
  ASSERT_TRUE(blank) << blank.message();
  EXPECT_FALSE(blank->found);
  auto charuco = detectBoard(cv::Mat(480, 640, CV_8U, cv::Scalar(128)), parseBoardSpec("charuco:7x5:30:22").value());
  ASSERT_TRUE(charuco) << charuco.message();
  EXPECT_FALSE(charuco->found);
}

TEST(BoardDetection, SymmetricCircleGridInRowMajorOrder) {
  const BoardSpec board = parseBoardSpec("circles:4x5:20").value();
  cv::Mat image(480, 640, CV_8U, cv::Scalar(230));
  std::vector<cv::Point2f> truth;
  constexpr int kShift = 4;  // cv::circle's fractional bits
  for (int j = 0; j < board.rows; ++j) {
    for (int i = 0; i < board.cols; ++i) {
      const cv::Point2f centre(150.3f + 70.0f * i, 90.6f + 65.0f * j);
      truth.push_back(centre);
      cv::circle(image, cv::Point(cvRound(centre.x * (1 << kShift)), cvRound(centre.y * (1 << kShift))), 18 << kShift,
                 cv::Scalar(30), cv::FILLED, cv::LINE_AA, kShift);
    }
  }
  auto detection = detectBoard(image, board);
  ASSERT_TRUE(detection) << detection.message();
  ASSERT_TRUE(detection->found);
  ASSERT_EQ(detection->image_points.size(), truth.size());
  for (size_t k = 0; k < truth.size(); ++k) EXPECT_LE(cv::norm(detection->image_points[k] - truth[k]), 0.1) << k;
}

std::vector<CalibrationView> noisyViews(const PinholeCamera& camera, const BoardSpec& board,
                                        const std::vector<Isometry3>& poses, double sigma_px) {
  std::vector<CalibrationView> views;
  for (size_t i = 0; i < poses.size(); ++i) {
    CalibrationView view;
    view.name = "view" + std::to_string(i);
    view.detection.found = true;
    view.detection.image_size = cv::Size(camera.width, camera.height);
    view.detection.image_points = projectBoard(camera, poses[i], board);
    for (auto& p : view.detection.image_points) {
      p.x += static_cast<float>(test::gaussian(sigma_px));
      p.y += static_cast<float>(test::gaussian(sigma_px));
    }
    views.push_back(view);
  }
  return views;
}

TEST(Intrinsics, RecoversASyntheticCameraWithStandardDeviationsAndCoverage) {
  const BoardSpec board = parseBoardSpec("chessboard:9x6:20").value();
  const PinholeCamera truth = syntheticCamera();
  auto views = noisyViews(truth, board, syntheticBoardPoses(12, board), 0.1);
  auto calibration = calibrateIntrinsics(board, views);
  ASSERT_TRUE(calibration) << calibration.message();
  EXPECT_NEAR(calibration->rms_px, 0.1 * std::sqrt(2.0), 0.015);  // 0.1 px per coordinate
  ASSERT_EQ(calibration->std_deviations.size(), 18u);
  // Within 4 standard deviations (and the deviations are sensible: < 2 px for f).
  EXPECT_LT(calibration->std_deviations[0], 2.0);
  EXPECT_NEAR(calibration->camera.fx, truth.fx, 4 * calibration->std_deviations[0]);
  EXPECT_NEAR(calibration->camera.fy, truth.fy, 4 * calibration->std_deviations[1]);
  EXPECT_NEAR(calibration->camera.cx, truth.cx, 4 * calibration->std_deviations[2]);
  EXPECT_NEAR(calibration->camera.cy, truth.cy, 4 * calibration->std_deviations[3]);
  EXPECT_NEAR(calibration->camera.distortion[0], truth.distortion[0], 4 * calibration->std_deviations[4]);
  ASSERT_EQ(calibration->per_view_rms_px.size(), 12u);
  for (double e : calibration->per_view_rms_px) EXPECT_LT(e, 0.2);
  EXPECT_GT(calibration->coverage.cell_fraction, 0.2);
  EXPECT_GT(calibration->coverage.area_fraction, 0.1);
  EXPECT_LE(calibration->coverage.area_fraction, 1.0);

  // Dropping a view recalibrates on the others.
  auto dropped = recalibrateWithout(board, views, {"view3"});
  ASSERT_TRUE(dropped) << dropped.message();
  EXPECT_EQ(dropped->view_names.size(), 11u);
  EXPECT_EQ(std::count(dropped->view_names.begin(), dropped->view_names.end(), "view3"), 0);
  auto unknown = recalibrateWithout(board, views, {"nope"});
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.message().find("'nope'"), std::string::npos);
}

TEST(Intrinsics, DegenerateInputsAreClearErrors) {
  const BoardSpec board = parseBoardSpec("chessboard:9x6:20").value();
  auto views = noisyViews(syntheticCamera(), board, syntheticBoardPoses(4, board), 0.1);
  // Too few views: two found, two not.
  auto few = views;
  few[0].detection.found = false;
  few[1].detection.found = false;
  auto too_few = calibrateIntrinsics(board, few);
  ASSERT_FALSE(too_few);
  EXPECT_NE(too_few.message().find("too few views"), std::string::npos) << too_few.message();
  EXPECT_NE(too_few.message().find("view0"), std::string::npos) << too_few.message();
  // Board not found anywhere.
  for (auto& v : few) v.detection.found = false;
  auto none = calibrateIntrinsics(board, few);
  ASSERT_FALSE(none);
  EXPECT_NE(none.message().find("found in 0 of 4"), std::string::npos) << none.message();
  // Mismatched image sizes.
  auto mixed = views;
  mixed[2].detection.image_size = cv::Size(800, 600);
  auto sizes = calibrateIntrinsics(board, mixed);
  ASSERT_FALSE(sizes);
  EXPECT_NE(sizes.message().find("'view2' is 800x600"), std::string::npos) << sizes.message();
  // Wrong point count.
  auto short_view = views;
  short_view[1].detection.image_points.pop_back();
  auto count = calibrateIntrinsics(board, short_view);
  ASSERT_FALSE(count);
  EXPECT_NE(count.message().find("53 points"), std::string::npos) << count.message();
}

// ---- Files ----

TEST(CameraFiles, OpenCvSampleAndRosCameraInfoRoundTrip) {
  const BoardSpec board = parseBoardSpec("chessboard:9x6:20").value();
  auto calibration =
      calibrateIntrinsics(board, noisyViews(syntheticCamera(), board, syntheticBoardPoses(6, board), 0.1));
  ASSERT_TRUE(calibration) << calibration.message();
  const auto dir = tempDir();
  ASSERT_TRUE(writeOpenCvCameraFile(dir / "camera.yml", *calibration));
  auto read = readOpenCvCameraFile(dir / "camera.yml");
  ASSERT_TRUE(read) << read.message();
  EXPECT_NEAR(read->camera.fx, calibration->camera.fx, 1e-9);
  EXPECT_NEAR(read->camera.distortion[1], calibration->camera.distortion[1], 1e-12);
  EXPECT_EQ(read->camera.width, 640);
  EXPECT_NEAR(read->avg_reprojection_error_px, calibration->rms_px, 1e-12);
  ASSERT_EQ(read->per_view_reprojection_errors_px.size(), 6u);
  // OpenCV's own reader sees the sample's keys.
  cv::FileStorage fs((dir / "camera.yml").string(), cv::FileStorage::READ);
  cv::Mat k;
  fs["camera_matrix"] >> k;
  EXPECT_NEAR(k.at<double>(0, 0), calibration->camera.fx, 1e-9);

  ASSERT_TRUE(writeRosCameraInfo(dir / "camera_info.yaml", calibration->camera, "left"));
  auto ros = readRosCameraInfo(dir / "camera_info.yaml");
  ASSERT_TRUE(ros) << ros.message();
  EXPECT_NEAR(ros->cy, calibration->camera.cy, 1e-9);
  EXPECT_NEAR(ros->distortion[4], calibration->camera.distortion[4], 1e-12);
  auto either = readCameraFile(dir / "camera_info.yaml");
  ASSERT_TRUE(either);
  auto either_cv = readCameraFile(dir / "camera.yml");
  ASSERT_TRUE(either_cv);
  EXPECT_NEAR(either_cv->fx, calibration->camera.fx, 1e-9);
}

TEST(CameraFiles, ReadErrorsNameFileAndKey) {
  const auto dir = tempDir();
  {
    std::ofstream out(dir / "bad.yml");
    out << "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n";
  }
  auto missing = readOpenCvCameraFile(dir / "bad.yml");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.message().find("bad.yml"), std::string::npos) << missing.message();
  EXPECT_NE(missing.message().find("camera_matrix"), std::string::npos) << missing.message();
  {
    std::ofstream out(dir / "ros.yaml");
    out << "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0]\n";
  }
  auto ros = readRosCameraInfo(dir / "ros.yaml");
  ASSERT_FALSE(ros);
  EXPECT_NE(ros.message().find("ros.yaml"), std::string::npos) << ros.message();
  EXPECT_NE(ros.message().find("camera_matrix.data"), std::string::npos) << ros.message();
  {
    std::ofstream out(dir / "ros2.yaml");
    out << "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 320, 0, "
           "500, 240, 0, 0, 1]\n";
  }
  auto no_distortion = readRosCameraInfo(dir / "ros2.yaml");
  ASSERT_FALSE(no_distortion);
  EXPECT_NE(no_distortion.message().find("'distortion_coefficients'"), std::string::npos) << no_distortion.message();
  auto absent = readCameraFile(dir / "absent.yml");
  ASSERT_FALSE(absent);
  EXPECT_NE(absent.message().find("absent.yml"), std::string::npos);
}

// The YAML fuzz regressions (inputs that hung OpenCV's parser or threw std::length_error out
// of it) read as ROS camera_info: each is refused with a message naming the file.
TEST(CameraFiles, RosCameraInfoRefusesTheYamlParserRegressions) {
  int checked = 0;
  for (const char* folder : {"rig_yaml", "stereo_rig", "dlt_layout", "pipeline"}) {
    for (const auto& entry :
         std::filesystem::directory_iterator(test::sourceDir() / "tests/fuzz/regressions" / folder)) {
      auto camera = readRosCameraInfo(entry.path());
      ASSERT_FALSE(camera) << entry.path();
      EXPECT_NE(camera.message().find(entry.path().filename().string()), std::string::npos) << camera.message();
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
}

// ---- Stereo explanation on synthetic detections ----

TEST(Stereo, ExplainsAHighStereoErrorByTheUnsynchronisedPair) {
  const BoardSpec board = parseBoardSpec("chessboard:9x6:20").value();
  const PinholeCamera left = syntheticCamera();
  PinholeCamera right = syntheticCamera();
  right.cx = 325.0;
  const Isometry3 right_from_left = makeIsometry(
      Eigen::AngleAxisd(degToRad(-3.0), Eigen::Vector3d::UnitY()).toRotationMatrix(), Eigen::Vector3d(-100, 1, 2));
  const auto poses = syntheticBoardPoses(10, board);
  auto left_views = noisyViews(left, board, poses, 0.1);
  std::vector<Isometry3> right_poses;
  for (const auto& p : poses) right_poses.push_back(right_from_left * p);
  // Pair 4's right image was taken after the board moved by 3 mm and 1 degree.
  right_poses[4] =
      right_poses[4] * makeIsometry(Eigen::AngleAxisd(degToRad(1.0), Eigen::Vector3d::UnitX()).toRotationMatrix(),
                                    Eigen::Vector3d(3, 0, 0));
  auto right_views = noisyViews(right, board, right_poses, 0.1);
  std::vector<StereoView> views;
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back({"pair" + std::to_string(i), left_views[i].detection, right_views[i].detection});
  auto stereo = calibrateStereo(board, views);
  ASSERT_TRUE(stereo) << stereo.message();
  EXPECT_GT(stereo->rms_px, 1.25 * stereo->mono_rms_px);
  std::string all;
  for (const auto& line : stereo->explanation) all += line + "\n";
  EXPECT_NE(all.find("too high"), std::string::npos) << all;
  EXPECT_NE(all.find("pair 'pair4'"), std::string::npos) << all;
  EXPECT_EQ(all.find("pair 'pair3'"), std::string::npos) << all;

  // Without the bad pair, the stereo error is consistent and the baseline right.
  views.erase(views.begin() + 4);
  auto clean = calibrateStereo(board, views);
  ASSERT_TRUE(clean) << clean.message();
  EXPECT_LT(clean->rms_px, 1.25 * clean->mono_rms_px);
  EXPECT_NEAR(clean->rig.baseline(), right_from_left.translation().norm(), 0.5);
  EXPECT_NE(clean->explanation.front().find("consistent"), std::string::npos);
}

TEST(Stereo, DegenerateInputsAreClearErrors) {
  const BoardSpec board = parseBoardSpec("chessboard:9x6:20").value();
  const auto poses = syntheticBoardPoses(3, board);
  auto views_l = noisyViews(syntheticCamera(), board, poses, 0.1);
  std::vector<StereoView> views;
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back({std::string("pair").append(std::to_string(i)), views_l[i].detection, views_l[i].detection});
  views[1].right.found = false;
  auto few = calibrateStereo(board, views);
  ASSERT_FALSE(few);
  EXPECT_NE(few.message().find("too few pairs"), std::string::npos) << few.message();
  EXPECT_NE(few.message().find("pair1 (board not found in the right image)"), std::string::npos) << few.message();
  views[1].right.found = true;
  views[2].right.image_size = cv::Size(320, 240);
  auto sizes = calibrateStereo(board, views);
  ASSERT_FALSE(sizes);
  EXPECT_NE(sizes.message().find("320x240"), std::string::npos) << sizes.message();
}

// ---- The real OpenCV stereo set ----

using RealSet = test::OpenCvStereoSet;
const RealSet& realSet() {
  return test::openCvStereoSet();  // square units: the size is not recorded
}

TEST(RealStereoSet, AllNinePairsDetected) {
  const RealSet& set = realSet();
  ASSERT_EQ(set.views.size(), 9u) << "images missing in " << (sharedDataDir() / "opencv-samples");
  ASSERT_TRUE(set.stereo) << set.stereo.message();
  EXPECT_EQ(set.stereo->pairs.size(), 9u);
  EXPECT_TRUE(set.stereo->skipped_pairs.empty());
}

TEST(RealStereoSet, MonoStereoAndEpipolarErrorsMeetTheTargets) {
  const RealSet& set = realSet();
  ASSERT_TRUE(set.stereo) << set.stereo.message();
  const StereoCalibration& c = *set.stereo;
  EXPECT_LE(c.left_mono.rms_px, 0.30);
  EXPECT_LE(c.right_mono.rms_px, 0.30);
  EXPECT_LE(c.rms_px, 0.35);
  EXPECT_LE(c.average_epipolar_error_px, 0.25);
  // The rig: f ~ 534 px, baseline ~ 3.3 squares along -x.
  EXPECT_NEAR(c.rig.left.fx, 534.0, 5.0);
  EXPECT_NEAR(c.rig.baseline(), 3.33, 0.05);
  EXPECT_LT(c.rig.right_from_left.translation().x(), 0.0);
  EXPECT_NE(c.explanation.front().find("consistent"), std::string::npos) << c.explanation.front();
  std::printf("[ real set ] mono RMS %.4f / %.4f px, stereo RMS %.4f px, average epipolar error %.4f px\n",
              c.left_mono.rms_px, c.right_mono.rms_px, c.rms_px, c.average_epipolar_error_px);
}

TEST(RealStereoSet, TriangulatedCornersArePlanarAndEquallySpaced) {
  const RealSet& set = realSet();
  ASSERT_TRUE(set.stereo) << set.stereo.message();
  const StereoCalibration& c = *set.stereo;
  const double board_size = std::max(set.board.gridWidthMm(), set.board.gridHeightMm());  // 8 squares
  double worst_plane = 0.0, worst_spread = 0.0;
  for (size_t i = 0; i < c.pairs.size(); ++i) {
    const auto points = triangulateCorners(c.rig, c.left_mono.image_points[i], c.right_mono.image_points[i]);
    Eigen::MatrixXd centred(3, static_cast<int>(points.size()));
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : points) {
      ASSERT_TRUE(p.allFinite());
      mean += p;
    }
    mean /= static_cast<double>(points.size());
    for (size_t k = 0; k < points.size(); ++k) centred.col(static_cast<int>(k)) = points[k] - mean;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinU);
    const double plane_rms = svd.singularValues()(2) / std::sqrt(static_cast<double>(points.size()));
    // Neighbouring corners: spread = standard deviation / mean of the 4-neighbour distances.
    std::vector<double> distances;
    for (int r = 0; r < set.board.rows; ++r) {
      for (int col = 0; col < set.board.cols; ++col) {
        const int k = r * set.board.cols + col;
        if (col + 1 < set.board.cols) distances.push_back((points[k + 1] - points[k]).norm());
        if (r + 1 < set.board.rows) distances.push_back((points[k + set.board.cols] - points[k]).norm());
      }
    }
    double sum = 0, sum_sq = 0;
    for (double d : distances) sum += d;
    const double mean_distance = sum / static_cast<double>(distances.size());
    for (double d : distances) sum_sq += (d - mean_distance) * (d - mean_distance);
    const double spread = std::sqrt(sum_sq / static_cast<double>(distances.size())) / mean_distance;
    EXPECT_LE(plane_rms, 0.002 * board_size) << c.pairs[i].name;
    EXPECT_LE(spread, 0.01) << c.pairs[i].name;
    worst_plane = std::max(worst_plane, plane_rms / board_size);
    worst_spread = std::max(worst_spread, spread);
  }
  std::printf("[ real set ] worst plane RMS %.4f %% of the board, worst spacing spread %.4f %%\n", 100 * worst_plane,
              100 * worst_spread);
}

TEST(RealStereoSet, FilesAreReadBackByTheRigReader) {
  const RealSet& set = realSet();
  ASSERT_TRUE(set.stereo) << set.stereo.message();
  const auto dir = tempDir() / "rig";
  ASSERT_TRUE(writeStereoCalibration(dir, *set.stereo));
  auto rig = readStereoRig(dir);
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_NEAR(rig->left.fx, set.stereo->rig.left.fx, 1e-6);
  EXPECT_NEAR(rig->baseline(), set.stereo->rig.baseline(), 1e-9);
  ASSERT_TRUE(rig->rectification.has_value());
  std::ifstream json_file(dir / "report.json");
  const auto report = nlohmann::json::parse(json_file);
  EXPECT_EQ(report["kind"], "stereo");
  EXPECT_EQ(report["pairs"].size(), 9u);
  EXPECT_NEAR(report["average_epipolar_error_px"].get<double>(), set.stereo->average_epipolar_error_px, 1e-12);
  EXPECT_TRUE(std::filesystem::exists(dir / "report.txt"));
  auto left = readOpenCvCameraFile(dir / "left.yml");
  ASSERT_TRUE(left) << left.message();
}

}  // namespace
}  // namespace seampilot
