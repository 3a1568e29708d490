// ChArUco boards: spec parsing, detection on rendered views (CharucoBoard::draw mapped through a
// known camera and pose, blurred, with sensor noise) against the projected ground truth,
// partial views, and mono / stereo calibration through the common calibration code.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "seampilot/core/calibration.h"
#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

PinholeCamera charucoCamera() {
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = 530.0;
  camera.fy = 532.0;
  camera.cx = 318.0;
  camera.cy = 243.0;
  camera.distortion = {-0.2, 0.06, 0.0008, -0.0005, 0.0, 0, 0, 0};
  return camera;
}

// The board centre at `where` in the camera frame, tilted by ax, ay about the board's axes and
// turned by az about its normal (degrees).
Isometry3 boardPose(const BoardSpec& board, double ax, double ay, double az, const Eigen::Vector3d& where) {
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(degToRad(az), Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(degToRad(ay), Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(degToRad(ax), Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d centre(board.gridWidthMm() / 2, board.gridHeightMm() / 2, 0);
  return makeIsometry(r, where - r * centre);
}

Isometry3 randomBoardPose(const BoardSpec& board, double max_offset_mm) {
  return boardPose(board, test::uniform(-35, 35), test::uniform(-35, 35), test::uniform(-20, 20),
                   Eigen::Vector3d(test::uniform(-max_offset_mm, max_offset_mm),
                                   test::uniform(-0.7 * max_offset_mm, 0.7 * max_offset_mm), test::uniform(330, 430)));
}

// Rendered (area-sampled), blurred by a Gaussian PSF of 0.5 px, 1 grey level of noise, 8-bit.
cv::Mat renderView(const BoardSpec& board, const PinholeCamera& camera, const Isometry3& pose, std::uint64_t seed) {
  cv::Mat image = renderCharucoBoard(board, camera, pose);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.5);
  addSensorNoise(image, 1.0, seed);
  return toGrey8(image);
}

cv::Point2f projected(const PinholeCamera& camera, const Isometry3& pose, const cv::Point3f& p) {
  const Eigen::Vector2d pixel = camera.project(pose * Eigen::Vector3d(p.x, p.y, p.z));
  return {static_cast<float>(pixel.x()), static_cast<float>(pixel.y())};
}

// RMS of detected corners against their projected ground truth; the worst in `worst`.
double cornerRms(const BoardSpec& board, const PinholeCamera& camera, const Isometry3& pose,
                 const BoardDetection& detection, double* worst = nullptr) {
  const auto object = board.objectPointsOf(detection.point_ids);
  double sum = 0.0, max_error = 0.0;
  for (size_t i = 0; i < object.size(); ++i) {
    const double e = cv::norm(detection.image_points[i] - projected(camera, pose, object[i]));
    sum += e * e;
    max_error = std::max(max_error, e);
  }
  if (worst != nullptr) *worst = max_error;
  return std::sqrt(sum / static_cast<double>(object.size()));
}

// ---- Specs ----

TEST(CharucoSpec, DefaultsAndRoundTrip) {
  auto spec = parseBoardSpec("charuco:9x6:20");
  ASSERT_TRUE(spec) << spec.message();
  EXPECT_EQ(spec->kind, BoardKind::kCharuco);
  EXPECT_EQ(spec->cols, 9);  // inner corners: 10 x 7 squares
  EXPECT_EQ(spec->rows, 6);
  EXPECT_EQ(spec->pointCount(), 54);
  EXPECT_EQ(spec->charucoMarkerCount(), 35);
  EXPECT_DOUBLE_EQ(spec->marker_mm, 15.0);  // 0.75 of the square
  EXPECT_EQ(spec->dictionary, "DICT_4X4_50");
  EXPECT_EQ(spec->toString(), "charuco:9x6:20:15:DICT_4X4_50");
  auto again = parseBoardSpec(spec->toString());
  ASSERT_TRUE(again) << again.message();
  EXPECT_EQ(again->toString(), spec->toString());
  // The default dictionary is the smallest 4x4 one holding the markers (12 x 10 squares: 60).
  EXPECT_EQ(parseBoardSpec("charuco:11x9:20").value().dictionary, "DICT_4X4_100");
  auto named = parseBoardSpec("charuco:7x5:30:22:5x5_100");
  ASSERT_TRUE(named) << named.message();
  EXPECT_EQ(named->dictionary, "DICT_5X5_100");
  EXPECT_DOUBLE_EQ(named->marker_mm, 22.0);
  auto default_marker = parseBoardSpec("charuco:7x5:30::DICT_APRILTAG_36h11");
  ASSERT_TRUE(default_marker) << default_marker.message();
  EXPECT_DOUBLE_EQ(default_marker->marker_mm, 22.5);
  EXPECT_EQ(default_marker->dictionary, "DICT_APRILTAG_36h11");
}

TEST(CharucoSpec, ErrorsNameTheValue) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"charuco:7x5", "3 to 5 ':'-separated fields needed, got 2"},
      {"charuco:7x5:30:22:DICT_4X4_50:x", "3 to 5 ':'-separated fields needed, got 6"},
      {"charuco:7x5:30:abc", "MARKER_MM 'abc' is not a positive number"},
      {"charuco:7x5:30:0", "MARKER_MM '0' is not a positive number"},
      {"charuco:7x5:30:30", "MARKER_MM 30 must be smaller than SQUARE_MM 30"},
      {"charuco:7x5:30:22:DICT_9X9_50", "unknown dictionary 'DICT_9X9_50'"},
      {"charuco:15x15:30:22:DICT_4X4_50", "dictionary 'DICT_4X4_50' holds 50 markers, the board needs 128"},
      {"charuco:50x50:30", "the board needs 1300 markers, more than DICT_4X4_1000 holds"},
      {"charuco:1x5:30", "too small"},
      {"charuco:7x5:x", "size in mm 'x'"},
  };
  for (const auto& [text, expected] : cases) {
    auto spec = parseBoardSpec(text);
    ASSERT_FALSE(spec) << text;
    EXPECT_NE(spec.message().find("board '" + text + "'"), std::string::npos) << spec.message();
    EXPECT_NE(spec.message().find(expected), std::string::npos) << text << ": " << spec.message();
  }
}

// ---- Detection ----

TEST(CharucoDetection, RenderedCornersWithinATenthOfAPixelRms) {
  const BoardSpec board = parseBoardSpec("charuco:9x6:20").value();
  const PinholeCamera camera = charucoCamera();
  double sum_squared = 0.0, worst = 0.0, sum_squared_without = 0.0;
  size_t count = 0;
  BoardDetectionOptions without_symmetry;
  without_symmetry.symmetry_refinement = false;
  for (int i = 0; i < 4; ++i) {
    const Isometry3 pose = randomBoardPose(board, 30.0);
    const cv::Mat image = renderView(board, camera, pose, 10 + i);
    auto plain = detectBoard(image, board, without_symmetry);
    ASSERT_TRUE(plain && plain->found) << i;
    sum_squared_without += std::pow(cornerRms(board, camera, pose, *plain), 2) * plain->point_ids.size();
    auto detection = detectBoard(image, board);
    ASSERT_TRUE(detection) << detection.message();
    ASSERT_TRUE(detection->found) << i;
    EXPECT_EQ(detection->markers_found, board.charucoMarkerCount()) << i;
    EXPECT_EQ(static_cast<int>(detection->point_ids.size()), board.pointCount()) << i;
    double view_worst = 0.0;
    const double rms = cornerRms(board, camera, pose, *detection, &view_worst);
    sum_squared += rms * rms * static_cast<double>(detection->point_ids.size());
    count += detection->point_ids.size();
    worst = std::max(worst, view_worst);
  }
  const double rms_without_symmetry = std::sqrt(sum_squared_without / static_cast<double>(count));
  const double rms = std::sqrt(sum_squared / static_cast<double>(count));
  std::cout << "ChArUco corners vs ground truth: RMS " << rms << " px, worst " << worst << " px over " << count
            << " corners (cornerSubPix alone: " << rms_without_symmetry << " px)\n";
  EXPECT_LE(rms, 0.1);
  EXPECT_LE(worst, 0.3);
  EXPECT_LT(rms, rms_without_symmetry);  // the point-symmetry step pays
}

TEST(CharucoDetection, OccludedAndCutOffBoardsGiveTheirVisibleCornersWithTheRightIds) {
  const BoardSpec board = parseBoardSpec("charuco:9x6:20").value();
  const PinholeCamera camera = charucoCamera();
  const Isometry3 pose = boardPose(board, 10, -15, 5, Eigen::Vector3d(0, 0, 380));
  cv::Mat image = renderView(board, camera, pose, 3);
  // An arm across the right part of the board.
  const cv::Point2f right_edge = projected(camera, pose, board.objectPoints()[board.cols - 1]);
  const cv::Rect arm(static_cast<int>(right_edge.x) - 110, 0, 70, camera.height);
  image(arm).setTo(cv::Scalar(60));
  auto detection = detectBoard(image, board);
  ASSERT_TRUE(detection) << detection.message();
  ASSERT_TRUE(detection->found);
  const auto object = board.objectPointsOf(detection->point_ids);
  // Corners well clear of the arm (more than one square, ~30 px, from it) are all found.
  int clear = 0;
  for (const auto& p : board.objectPoints()) {
    const cv::Point2f pixel = projected(camera, pose, p);
    if (pixel.x < arm.x - 30 || pixel.x > arm.x + arm.width + 30) ++clear;
  }
  int found_clear = 0;
  for (size_t i = 0; i < object.size(); ++i) {
    const cv::Point2f truth = projected(camera, pose, object[i]);
    EXPECT_LE(cv::norm(detection->image_points[i] - truth), 0.3) << "id " << detection->point_ids[i];
    EXPECT_FALSE(arm.contains(cv::Point(cvRound(truth.x), cvRound(truth.y)))) << "id " << detection->point_ids[i];
    if (truth.x < arm.x - 30 || truth.x > arm.x + arm.width + 30) ++found_clear;
  }
  EXPECT_EQ(found_clear, clear);
  EXPECT_LT(static_cast<int>(object.size()), board.pointCount());

  // Half the board off the image (centre near the left edge).
  const Isometry3 cut = boardPose(board, -5, 20, 0, Eigen::Vector3d(-200, 0, 400));
  auto partial = detectBoard(renderView(board, camera, cut, 4), board);
  ASSERT_TRUE(partial) << partial.message();
  ASSERT_TRUE(partial->found);
  EXPECT_LT(static_cast<int>(partial->point_ids.size()), board.pointCount());
  EXPECT_GE(static_cast<int>(partial->point_ids.size()), kMinPartialBoardPoints);
  EXPECT_LE(cornerRms(board, camera, cut, *partial), 0.1);
}

TEST(CharucoDetection, TooFewOrCollinearCornersAreNotFound) {
  const BoardSpec board = parseBoardSpec("charuco:9x6:20").value();
  const PinholeCamera camera = charucoCamera();
  auto blank = detectBoard(cv::Mat(480, 640, CV_8U, cv::Scalar(128)), board);
  ASSERT_TRUE(blank) << blank.message();
  EXPECT_FALSE(blank->found);
  EXPECT_EQ(blank->markers_found, 0);
  // Only the first column of squares in view: its markers, no corner between two of them.
  const Isometry3 pose = boardPose(board, 0, 0, 0, Eigen::Vector3d(0, 0, 400));
  cv::Mat image = renderView(board, camera, pose, 5);
  const cv::Point2f first = projected(camera, pose, board.objectPoints()[2 * board.cols]);
  image.colRange(cvRound(first.x) + 12, image.cols).setTo(cv::Scalar(90));
  auto sliver = detectBoard(image, board);
  ASSERT_TRUE(sliver) << sliver.message();
  EXPECT_FALSE(sliver->found) << sliver->point_ids.size() << " corners";
  EXPECT_TRUE(boardPointsCollinear({{0, 0, 0}, {20, 20, 0}, {40, 40, 0}, {80, 80, 0}}));
  EXPECT_FALSE(boardPointsCollinear({{0, 0, 0}, {20, 20, 0}, {40, 40, 0}, {80, 60, 0}}));
}

TEST(CharucoDetection, AnUnknownDictionaryInAHandMadeSpecIsAnError) {
  BoardSpec board = parseBoardSpec("charuco:9x6:20").value();
  board.dictionary = "DICT_BOGUS";
  auto detection = detectBoard(cv::Mat(480, 640, CV_8U, cv::Scalar(128)), board);
  ASSERT_FALSE(detection);
  EXPECT_NE(detection.message().find("unknown ChArUco dictionary 'DICT_BOGUS'"), std::string::npos)
      << detection.message();
}

// ---- Calibration ----

TEST(CharucoCalibration, IntrinsicsFromTwelveRenderedViewsRecoverTheCamera) {
  const BoardSpec board = parseBoardSpec("charuco:9x6:20").value();
  const PinholeCamera camera = charucoCamera();
  std::vector<CalibrationView> views;
  int partial_views = 0;
  for (int i = 0; i < 12; ++i) {
    // Every third board runs off the image at the left or right, so partial views take part.
    const Isometry3 pose = i % 3 == 0 ? boardPose(board, test::uniform(-20, 20), test::uniform(-20, 20), 0,
                                                  Eigen::Vector3d(i % 2 == 0 ? -170 : 170, test::uniform(-40, 40), 380))
                                      : randomBoardPose(board, 90.0);
    auto detection = detectBoard(renderView(board, camera, pose, 100 + i), board);
    ASSERT_TRUE(detection) << detection.message();
    if (detection->found && static_cast<int>(detection->point_ids.size()) < board.pointCount()) ++partial_views;
    views.push_back({"view" + std::to_string(i), *detection});
  }
  auto calibration = calibrateIntrinsics(board, views);
  ASSERT_TRUE(calibration) << calibration.message();
  const PinholeCamera& c = calibration->camera;
  std::cout << "ChArUco intrinsics (12 views, " << partial_views << " partial, " << calibration->skipped_views.size()
            << " skipped): RMS " << calibration->rms_px << " px; fx " << c.fx - camera.fx << ", fy " << c.fy - camera.fy
            << ", cx " << c.cx - camera.cx << ", cy " << c.cy - camera.cy << " px off; k1 "
            << c.distortion[0] - camera.distortion[0] << "\n";
  EXPECT_GE(partial_views, 1);
  EXPECT_GE(calibration->view_names.size(), 10u);
  EXPECT_LE(calibration->rms_px, 0.1);
  EXPECT_NEAR(c.fx, camera.fx, 1.0);
  EXPECT_NEAR(c.fy, camera.fy, 1.0);
  EXPECT_NEAR(c.cx, camera.cx, 1.0);
  EXPECT_NEAR(c.cy, camera.cy, 1.0);
  EXPECT_NEAR(c.distortion[0], camera.distortion[0], 0.01);
  ASSERT_EQ(calibration->point_ids.size(), calibration->view_names.size());
}

TEST(CharucoCalibration, StereoUsesTheCornersSeenInBothImages) {
  const BoardSpec board = parseBoardSpec("charuco:9x6:20").value();
  const PinholeCamera camera = charucoCamera();
  Isometry3 right_from_left = Isometry3::Identity();
  right_from_left.linear() = Eigen::AngleAxisd(degToRad(-3.0), Eigen::Vector3d::UnitY()).toRotationMatrix();
  right_from_left.translation() = Eigen::Vector3d(-120.0, 1.0, 2.0);
  std::vector<StereoView> views;
  int partial_pairs = 0;
  for (int i = 0; i < 10; ++i) {
    const Isometry3 left_from_board = randomBoardPose(board, 90.0);
    StereoView view;
    view.name = "pair" + std::to_string(i);
    view.left = detectBoard(renderView(board, camera, left_from_board, 200 + i), board).value();
    view.right = detectBoard(renderView(board, camera, right_from_left * left_from_board, 300 + i), board).value();
    if (view.left.point_ids != view.right.point_ids) ++partial_pairs;
    views.push_back(view);
  }
  // A pair whose right image holds a sliver only: too few common corners, listed and skipped.
  StereoView sliver = views[0];
  sliver.name = "sliver";
  sliver.right.point_ids = {0, 1, 2, 3, 4, 5, 6};
  sliver.right.image_points.resize(7);
  sliver.left.point_ids = {0, 1, 2, 3, 4, 5, 6, 9, 10};
  sliver.left.image_points.resize(9);
  views.push_back(sliver);
  auto calibration = calibrateStereo(board, views);
  ASSERT_TRUE(calibration) << calibration.message();
  ASSERT_EQ(calibration->skipped_pairs.size(), 1u);
  EXPECT_NE(calibration->skipped_pairs[0].find("sliver (only 7 corners seen in both images"), std::string::npos)
      << calibration->skipped_pairs[0];
  const Eigen::Vector3d t = calibration->rig.right_from_left.translation();
  const double rotation_deg =
      radToDeg(rotationDistance(calibration->rig.right_from_left.rotation(), right_from_left.rotation()));
  std::cout << "ChArUco stereo (" << partial_pairs << " of 10 pairs with different corner sets): RMS "
            << calibration->rms_px << " px, epipolar " << calibration->average_epipolar_error_px << " px, T error "
            << (t - right_from_left.translation()).norm() << " mm, R error " << rotation_deg << " deg\n";
  EXPECT_GE(partial_pairs, 1);
  EXPECT_LE(calibration->rms_px, 0.1);
  EXPECT_LE(calibration->average_epipolar_error_px, 0.1);
  EXPECT_LE((t - right_from_left.translation()).norm(), 0.5);
  EXPECT_LE(rotation_deg, 0.05);
}

TEST(CharucoCalibration, BadPartialDetectionsAreClearErrors) {
  const BoardSpec board = parseBoardSpec("charuco:9x6:20").value();
  auto view = [](std::vector<int> ids) {
    CalibrationView v;
    v.name = "bad";
    v.detection.found = true;
    v.detection.image_size = cv::Size(640, 480);
    v.detection.point_ids = ids;
    for (size_t i = 0; i < ids.size(); ++i) v.detection.image_points.emplace_back(10.0f * i, 7.0f * (i % 3));
    return v;
  };
  const std::vector<std::pair<CalibrationView, std::string>> cases = {
      {view({0, 1, 2, 9, 10, 99}), "point id 99 is not a corner of board charuco:9x6:20:15:DICT_4X4_50 (0..53)"},
      {view({0, 2, 1, 9, 10, 11}), "point ids are not ascending"},
      {view({0, 1, 9, 10, 11}), "5 corners, at least 6 are needed"},
      {view({0, 1, 2, 3, 4, 5, 6}), "all corners lie on one line"},
  };
  for (const auto& [bad, expected] : cases) {
    auto calibration = calibrateIntrinsics(board, {bad, bad, bad});
    ASSERT_FALSE(calibration) << expected;
    EXPECT_NE(calibration.message().find("view 'bad': " + expected), std::string::npos) << calibration.message();
  }
  CalibrationView mismatch = view({0, 1, 2, 9, 10, 11});
  mismatch.detection.image_points.pop_back();
  auto calibration = calibrateIntrinsics(board, {mismatch});
  ASSERT_FALSE(calibration);
  EXPECT_NE(calibration.message().find("6 point ids for 5 points"), std::string::npos) << calibration.message();
}

}  // namespace
}  // namespace seampilot
