// The calibration dialog's hand-eye, DLT rig and PSVS pages on inputs synthesized by the core
// (rendered chessboard and rig images, known F_T_C / rig / PSVS parameters): the numbers shown
// and saved against the ground truth, the charts holding the core's values, re-solving saved
// hand-eye samples, and one bad input per page (a message naming the file or key, nothing
// written).
#include <gtest/gtest.h>

#include <QAction>
#include <QBarSeries>
#include <QBarSet>
#include <QChart>
#include <QChartView>
#include <QGroupBox>
#include <QLineSeries>
#include <QListWidget>
#include <QPixmap>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTest>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "gui_test_support.h"
#include "seampilot/core/calibration.h"
#include "seampilot/core/dlt_rig.h"
#include "seampilot/core/hand_eye.h"
#include "seampilot/core/psvs_calibration.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "seampilot/gui/calibration_dialog.h"
#include "seampilot/gui/capture_selector.h"
#include "seampilot/gui/dlt_page.h"
#include "seampilot/gui/hand_eye_page.h"
#include "seampilot/gui/main_window.h"
#include "seampilot/gui/psvs_page.h"
#include "seampilot/gui/robot_panel.h"
#include "test_support.h"

namespace seampilot::gui {
namespace {

namespace fs = std::filesystem;
using seampilot::test::tempDir;
using test::qPath;

constexpr int kTimeoutMs = 180000;

PinholeCamera vgaCamera() {
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 530;
  camera.cx = 320;
  camera.cy = 240;
  return camera;
}

// Clicks the page's Calibrate button and waits for calibrationFinished; its argument.
bool clickCalibrateAndWait(CalibrationPage& page) {
  auto* button = page.findChild<QPushButton*>(QStringLiteral("runPage"));
  EXPECT_NE(button, nullptr);
  if (!button) return false;
  QSignalSpy finished(&page, &CalibrationPage::calibrationFinished);
  QTest::mouseClick(button, Qt::LeftButton);
  if (!page.isBusy() && finished.isEmpty()) return false;  // refused before starting (message shown)
  if (!test::waitFor([&] { return finished.count() == 1; }, kTimeoutMs)) return false;
  EXPECT_TRUE(test::waitFor([&] { return !page.isBusy(); }, kTimeoutMs));
  return finished.at(0).at(0).toBool();
}

void screenshot(CalibrationDialog& dialog, const char* name) {
  QApplication::processEvents();
  const QPixmap shot = dialog.grab();
  EXPECT_TRUE(shot.save(qPath(tempDir() / name)));
  if (const QByteArray extra = qgetenv("SEAMPILOT_SCREENSHOT_DIR"); !extra.isEmpty()) {
    fs::create_directories(fs::path(extra.toStdString()));
    EXPECT_TRUE(shot.save(qPath(fs::path(extra.toStdString()) / name)));
  }
}

// ---- hand-eye ----

struct HandEyeScene {
  PinholeCamera camera = vgaCamera();
  BoardSpec board = parseBoardSpec("chessboard:9x6:25").value();
  Isometry3 flange_from_camera = syntheticFlangeFromCamera();
  Isometry3 world_from_board = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(700, 0, 0));
  std::vector<Isometry3> world_from_flange;
};

// The i-th camera pose seen from the board: tilted 10-32 deg about varying axes, rolled, looking
// at the board's centre from 450-560 mm.
Isometry3 variedBoardFromCamera(int i) {
  const Eigen::Vector3d centre(100, 62.5, 0);
  const Eigen::Vector3d axis = Eigen::Vector3d(std::cos(1.7 * i), std::sin(1.7 * i), 0).normalized();
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(degToRad(10.0 + 2.0 * i), axis).toRotationMatrix();
  const Eigen::Matrix3d roll =
      Eigen::AngleAxisd(degToRad(-40.0 + 7.0 * i), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d board_rotation_camera = tilt * roll;
  const Eigen::Vector3d position = centre - board_rotation_camera.col(2) * (450.0 + 10 * i);
  return makeIsometry(board_rotation_camera, position);
}

// 12 rendered board images from poses tilted 10-32 deg about varying axes, 450-560 mm away (as
// tests/cli/calibrate_cli_test.cpp), and a pose file holding only the robot poses.
HandEyeScene writeHandEyeInputs(const fs::path& dir) {
  HandEyeScene scene;
  EXPECT_TRUE(writeRosCameraInfo(dir / "camera_info.yaml", scene.camera, "tool"));
  HandEyeSampleSet set{scene.board.toString(), {}};
  for (int i = 0; i < 12; ++i) {
    const Isometry3 board_from_camera = variedBoardFromCamera(i);
    const cv::Mat image = renderChessboard(scene.board, scene.camera, board_from_camera.inverse());
    char name[32];
    std::snprintf(name, sizeof(name), "pose%02d.png", i);
    EXPECT_TRUE(cv::imwrite((dir / name).string(), toGrey8(image)));
    HandEyeSample sample;
    sample.world_from_flange = scene.world_from_board * board_from_camera * scene.flange_from_camera.inverse();
    scene.world_from_flange.push_back(sample.world_from_flange);
    set.samples.push_back(sample);
  }
  EXPECT_TRUE(writeHandEyeSamples(dir / "poses.yml", set));
  return scene;
}

TEST(CalibrationPages, HandEyeFromImagesAndPosesShowsTheMethodsSavesAndReSolvesTheSamples) {
  test::application();
  const fs::path dir = tempDir();
  const HandEyeScene scene = writeHandEyeInputs(dir);
  CalibrationDialog dialog;
  dialog.resize(1400, 900);
  dialog.show();
  dialog.setMode(CalibrationMode::kHandEye);
  HandEyePage& page = *dialog.handEyePage();
  ASSERT_EQ(dialog.currentPage(), &page);
  EXPECT_TRUE(page.isVisible());
  page.setSamplesFile(qPath(dir / "poses.yml"));
  page.setImages({qPath(dir / "pose*.png")});
  page.setCameraFile(qPath(dir / "camera_info.yaml"));

  // Before solving: the diversity of the robot poses alone, as the core scores them.
  ASSERT_TRUE(page.loadSamples()) << page.lastMessage().toStdString();
  ASSERT_NE(page.diversity(), nullptr);
  const PoseDiversity expected = assessPoseDiversity(scene.world_from_flange);
  EXPECT_EQ(page.diversity()->pose_count, 12);
  EXPECT_DOUBLE_EQ(page.diversity()->score, expected.score);
  EXPECT_TRUE(page.diversityText().contains(QString::number(expected.score, 'f', 2)))
      << page.diversityText().toStdString();
  EXPECT_FALSE(page.hasResult());

  ASSERT_TRUE(clickCalibrateAndWait(page)) << page.lastMessage().toStdString();
  const HandEyeResult* result = page.result();
  ASSERT_NE(result, nullptr);
  // Against the truth: the issue's targets (0.05 deg, 0.5 mm) on rendered images.
  const Isometry3& solved = result->refined.flange_from_camera;
  const double rotation_error = radToDeg(rotationDistance(solved.rotation(), scene.flange_from_camera.rotation()));
  const double translation_error = (solved.translation() - scene.flange_from_camera.translation()).norm();
  std::printf("[ handeye page ] rotation error %.4f deg, translation error %.3f mm, reprojection %.3f px, %s\n",
              rotation_error, translation_error, result->refined.reprojection_rms_px,
              page.quality().word().toStdString().c_str());
  EXPECT_LE(rotation_error, 0.05);
  EXPECT_LE(translation_error, 0.5);
  EXPECT_TRUE(result->refined_at_least_as_good);
  EXPECT_TRUE(result->skipped.empty());

  // The five methods and the refinement side by side, numbers as the core gives them.
  auto* table = page.findChild<QTableWidget*>(QStringLiteral("handEyeMethods"));
  ASSERT_NE(table, nullptr);
  ASSERT_EQ(table->rowCount(), 6);
  ASSERT_EQ(result->methods.size(), 5u);
  for (int r = 0; r < 6; ++r) {
    const HandEyeEstimate& e = r < 5 ? result->methods[static_cast<std::size_t>(r)] : result->refined;
    EXPECT_EQ(table->item(r, 0)->text().toStdString(), e.method);
    ASSERT_NE(table->item(r, 2), nullptr) << e.method << " " << e.failure;
    EXPECT_EQ(table->item(r, 2)->text(), QString::number(e.reprojection_rms_px, 'f', 4));
    EXPECT_EQ(table->item(r, 3)->text(), QString::number(e.rotation_residual_deg, 'f', 4));
    EXPECT_EQ(table->item(r, 4)->text(), QString::number(e.translation_residual_mm, 'f', 3));
  }
  EXPECT_EQ(table->item(5, 0)->text(), QStringLiteral("refined"));

  // Per-pose residuals: translation bars (mm) and the rotation line (deg).
  auto* chart_view = page.findChild<QChartView*>(QStringLiteral("handEyeResidualChart"));
  ASSERT_NE(chart_view, nullptr);
  const auto series = chart_view->chart()->series();
  ASSERT_EQ(series.size(), 2);
  auto* bars = qobject_cast<QBarSeries*>(series[0]);
  auto* line = qobject_cast<QLineSeries*>(series[1]);
  ASSERT_TRUE(bars && line);
  ASSERT_EQ(bars->barSets().size(), 1);
  ASSERT_EQ(bars->barSets().front()->count(), 12);
  ASSERT_EQ(line->count(), 12);
  ASSERT_EQ(result->per_pose.size(), 12u);
  for (int i = 0; i < 12; ++i) {
    EXPECT_DOUBLE_EQ(bars->barSets().front()->at(i), result->per_pose[static_cast<std::size_t>(i)].translation_mm);
    EXPECT_DOUBLE_EQ(line->at(i).y(), result->per_pose[static_cast<std::size_t>(i)].rotation_deg);
  }
  EXPECT_EQ(page.quality().level, judgeHandEye(*result).level);
  EXPECT_TRUE(page.qualityText().contains(page.quality().word()));
  EXPECT_FALSE(page.reportText().isEmpty());
  screenshot(dialog, "calibration_handeye.png");

  // Save: handeye.yml, the reports and the samples with their detections and images.
  const fs::path out = dir / "he";
  ASSERT_TRUE(page.save(qPath(out))) << page.lastMessage().toStdString();
  auto written = readHandEye(out / "handeye.yml");
  ASSERT_TRUE(written) << written.message();
  EXPECT_MATRIX_NEAR(written->matrix(), solved.matrix(), 1e-9);
  EXPECT_TRUE(fs::exists(out / "report.json"));
  EXPECT_TRUE(fs::exists(out / "report.txt"));
  auto saved = readHandEyeSamples(out / "samples" / "samples.yml");
  ASSERT_TRUE(saved) << saved.message();
  ASSERT_EQ(saved->samples.size(), 12u);
  for (const auto& sample : saved->samples) {
    EXPECT_EQ(sample.image_points.size(), static_cast<std::size_t>(scene.board.pointCount()));
    EXPECT_TRUE(fs::exists(out / "samples" / sample.image)) << sample.image;
  }

  // Later, without the robot and without the original images: the saved samples re-solve.
  for (int i = 0; i < 12; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "pose%02d.png", i);
    fs::remove(dir / name);
  }
  CalibrationDialog later;
  later.setMode(CalibrationMode::kHandEye);
  later.handEyePage()->setSamplesFile(qPath(out / "samples" / "samples.yml"));
  later.handEyePage()->setCameraFile(qPath(dir / "camera_info.yaml"));
  ASSERT_TRUE(later.runAndWait(kTimeoutMs)) << later.handEyePage()->lastMessage().toStdString();
  ASSERT_NE(later.handEyePage()->result(), nullptr);
  EXPECT_MATRIX_NEAR(later.handEyePage()->result()->refined.flange_from_camera.matrix(), solved.matrix(), 1e-6);
}

TEST(CalibrationPages, HandEyeWarnsAboutParallelAxesAndNamesAMissingFile) {
  test::application();
  const fs::path dir = tempDir();
  // Six poses turning about the flange's z axis only: the diversity warnings, before a solve.
  HandEyeSampleSet set{"chessboard:9x6:25", {}};
  for (int i = 0; i < 6; ++i) {
    HandEyeSample sample;
    sample.world_from_flange = makeIsometry(
        Eigen::AngleAxisd(degToRad(8.0 * i), Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(i, 0, 0));
    set.samples.push_back(sample);
  }
  ASSERT_TRUE(writeHandEyeSamples(dir / "parallel.yml", set));
  CalibrationDialog dialog;
  dialog.setMode(CalibrationMode::kHandEye);
  HandEyePage& page = *dialog.handEyePage();
  page.setSamplesFile(qPath(dir / "parallel.yml"));
  ASSERT_TRUE(page.loadSamples());
  EXPECT_TRUE(page.diversityText().contains(QStringLiteral("nearly parallel"))) << page.diversityText().toStdString();
  EXPECT_TRUE(page.diversityText().contains(QStringLiteral("6 poses"))) << page.diversityText().toStdString();
  EXPECT_LT(page.diversity()->score, 0.3);

  // A camera file that is not there: the message names it, nothing is solved or written.
  ASSERT_TRUE(writeRosCameraInfo(dir / "camera_info.yaml", vgaCamera(), "tool"));
  page.setCameraFile(qPath(dir / "missing_camera.yml"));
  EXPECT_FALSE(clickCalibrateAndWait(page));
  EXPECT_TRUE(page.lastOperationFailed());
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("missing_camera.yml"))) << page.lastMessage().toStdString();
  EXPECT_FALSE(page.hasResult());
  EXPECT_FALSE(page.save(qPath(dir / "out")));
  EXPECT_FALSE(fs::exists(dir / "out"));
  // A samples file that is not there: refused when loading and when solving, naming it.
  page.setSamplesFile(qPath(dir / "no_such_samples.yml"));
  EXPECT_FALSE(page.loadSamples());
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("no_such_samples.yml"))) << page.lastMessage().toStdString();
  page.setCameraFile(qPath(dir / "camera_info.yaml"));
  EXPECT_FALSE(clickCalibrateAndWait(page));
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("no_such_samples.yml"))) << page.lastMessage().toStdString();
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// Collecting in the dialog: the robot and camera sources are a synthesized scene (the board
// rendered for the current flange pose), the score updates at each capture, the collection
// solves and saves as a loaded samples file.
TEST(CalibrationPages, HandEyeCollectsSamplesFromTheRobotScoresThemAtOnceAndSolves) {
  test::application();
  const fs::path dir = tempDir();
  HandEyeScene scene;
  ASSERT_TRUE(writeRosCameraInfo(dir / "camera_info.yaml", scene.camera, "tool"));
  std::optional<Isometry3> robot_pose;  // what the robot reports now
  bool board_in_view = true;
  const auto grab = [&]() -> cv::Mat {
    if (!robot_pose) return {};
    const Isometry3 board_from_camera = scene.world_from_board.inverse() * *robot_pose * scene.flange_from_camera;
    const cv::Mat image = toGrey8(renderChessboard(scene.board, scene.camera, board_from_camera.inverse()));
    return board_in_view ? image : cv::Mat(image.size(), CV_8UC1, cv::Scalar(128));
  };
  const auto flange_pose_for = [&](const Isometry3& board_from_camera) {
    return Isometry3(scene.world_from_board * board_from_camera * scene.flange_from_camera.inverse());
  };

  CalibrationDialog dialog;
  dialog.resize(1400, 1000);
  dialog.show();
  dialog.setMode(CalibrationMode::kHandEye);
  HandEyePage& page = *dialog.handEyePage();
  // No sources: the group is disabled and says why.
  ASSERT_NE(page.collectGroup(), nullptr);
  EXPECT_FALSE(page.collectGroup()->isEnabled());
  EXPECT_TRUE(page.collectGroup()->toolTip().contains(QStringLiteral("Connect the robot")))
      << page.collectGroup()->toolTip().toStdString();
  EXPECT_FALSE(page.captureSample());

  page.setSampleSources([&] { return robot_pose; }, grab);
  EXPECT_TRUE(page.collectGroup()->isEnabled());
  const fs::path collect = dir / "collected";
  page.setCollectFolder(qPath(collect));
  page.setCameraFile(qPath(dir / "camera_info.yaml"));
  auto* capture = page.findChild<QPushButton*>(QStringLiteral("captureSample"));
  auto* remove = page.findChild<QPushButton*>(QStringLiteral("removeLastSample"));
  auto* list = page.findChild<QListWidget*>(QStringLiteral("collectedSamples"));
  ASSERT_TRUE(capture && remove && list);

  // Refused, nothing added: no board named, no robot pose, the board not in view.
  robot_pose = flange_pose_for(variedBoardFromCamera(0));
  EXPECT_FALSE(page.captureSample());
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("Board field"))) << page.lastMessage().toStdString();
  page.setBoard(QString::fromStdString(scene.board.toString()));
  robot_pose.reset();
  EXPECT_FALSE(page.captureSample());
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("no robot pose"))) << page.lastMessage().toStdString();
  robot_pose = flange_pose_for(variedBoardFromCamera(0));
  board_in_view = false;
  EXPECT_FALSE(page.captureSample());
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("not found"))) << page.lastMessage().toStdString();
  board_in_view = true;
  EXPECT_EQ(page.collectedCount(), 0);
  EXPECT_FALSE(fs::exists(collect / "samples.yml"));

  // Two near-identical poses (0.5 deg, 1 mm apart): warned at once, before any solve.
  std::vector<Isometry3> poses;
  QTest::mouseClick(capture, Qt::LeftButton);
  ASSERT_EQ(page.collectedCount(), 1) << page.lastMessage().toStdString();
  poses.push_back(*robot_pose);
  const Isometry3 nudge = makeIsometry(Eigen::AngleAxisd(degToRad(0.5), Eigen::Vector3d::UnitX()).toRotationMatrix(),
                                       Eigen::Vector3d(1, 0, 0));
  robot_pose = *robot_pose * nudge;
  QTest::mouseClick(capture, Qt::LeftButton);
  ASSERT_EQ(page.collectedCount(), 2) << page.lastMessage().toStdString();
  ASSERT_NE(page.diversity(), nullptr);
  EXPECT_EQ(page.diversity()->pose_count, 2);
  EXPECT_EQ(page.diversity()->degenerate_pairs, 1);
  EXPECT_TRUE(page.diversityText().contains(QStringLiteral("too little rotation")))
      << page.diversityText().toStdString();
  EXPECT_TRUE(page.diversityText().contains(QStringLiteral("no rotation information")))
      << page.diversityText().toStdString();
  EXPECT_EQ(list->count(), 2);
  EXPECT_FALSE(page.hasResult());

  // Remove last: the near-identical one goes, with its image.
  ASSERT_TRUE(fs::exists(collect / "sample_001.png"));
  QTest::mouseClick(remove, Qt::LeftButton);
  EXPECT_EQ(page.collectedCount(), 1);
  EXPECT_EQ(list->count(), 1);
  EXPECT_FALSE(fs::exists(collect / "sample_001.png"));

  // Varied poses: the warnings clear; the score is the core's for the poses collected.
  for (int i = 1; i < 12; ++i) {
    robot_pose = flange_pose_for(variedBoardFromCamera(i));
    QTest::mouseClick(capture, Qt::LeftButton);
    ASSERT_EQ(page.collectedCount(), i + 1) << page.lastMessage().toStdString();
    poses.push_back(*robot_pose);
    const PoseDiversity expected = assessPoseDiversity(poses);
    EXPECT_DOUBLE_EQ(page.diversity()->score, expected.score);
    EXPECT_TRUE(page.diversityText().contains(QString::number(expected.score, 'f', 2)));
  }
  EXPECT_EQ(list->count(), 12);
  EXPECT_TRUE(page.diversity()->warnings.empty()) << page.diversityText().toStdString();
  EXPECT_FALSE(page.diversityText().contains(QStringLiteral("⚠"))) << page.diversityText().toStdString();
  std::printf("[ handeye collect ] 12 samples, pose diversity %.3f\n", page.diversity()->score);
  auto on_disk = readHandEyeSamples(collect / "samples.yml");
  ASSERT_TRUE(on_disk) << on_disk.message();
  ASSERT_EQ(on_disk->samples.size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_MATRIX_NEAR(on_disk->samples[i].world_from_flange.matrix(), poses[i].matrix(), 1e-9);
    EXPECT_TRUE(fs::exists(collect / on_disk->samples[i].image)) << on_disk->samples[i].image;
  }
  screenshot(dialog, "calibration_handeye_collect.png");

  // Solve on the collected samples: against the truth with the loaded-samples test's targets.
  ASSERT_TRUE(clickCalibrateAndWait(page)) << page.lastMessage().toStdString();
  const HandEyeResult* result = page.result();
  ASSERT_NE(result, nullptr);
  const Isometry3& solved = result->refined.flange_from_camera;
  const double rotation_error = radToDeg(rotationDistance(solved.rotation(), scene.flange_from_camera.rotation()));
  const double translation_error = (solved.translation() - scene.flange_from_camera.translation()).norm();
  std::printf("[ handeye collect ] rotation error %.4f deg, translation error %.3f mm, reprojection %.3f px\n",
              rotation_error, translation_error, result->refined.reprojection_rms_px);
  EXPECT_LE(rotation_error, 0.05);
  EXPECT_LE(translation_error, 0.5);
  EXPECT_EQ(result->per_pose.size(), 12u);
  EXPECT_TRUE(result->skipped.empty());

  // Save writes the collected samples with their images.
  const fs::path out = dir / "he";
  ASSERT_TRUE(page.save(qPath(out))) << page.lastMessage().toStdString();
  auto saved = readHandEyeSamples(out / "samples" / "samples.yml");
  ASSERT_TRUE(saved) << saved.message();
  ASSERT_EQ(saved->samples.size(), 12u);
  for (const auto& sample : saved->samples) {
    EXPECT_EQ(sample.image_points.size(), static_cast<std::size_t>(scene.board.pointCount()));
    EXPECT_TRUE(fs::exists(out / "samples" / sample.image)) << sample.image;
  }
  auto written = readHandEye(out / "handeye.yml");
  ASSERT_TRUE(written) << written.message();
  EXPECT_MATRIX_NEAR(written->matrix(), solved.matrix(), 1e-9);
}

// The main window hands the dialog the Jog pad's pose and the capture selector's camera: a
// camera source enables Collect (robot not connected: a capture is refused, saying so); a
// stored source leaves it disabled.
class CalibrationFromMainWindow : public test::GuiTest {};

TEST_F(CalibrationFromMainWindow, TheHandEyeCollectGroupFollowsTheCaptureSource) {
  auto window = makeWindow();
  QAction* calibrate = window->findChild<QAction*>(QStringLiteral("actionCalibrate"));
  ASSERT_NE(calibrate, nullptr);
  window->captureSelector()->setSource(CaptureSource::kStoredPair);
  calibrate->trigger();
  QApplication::processEvents();
  auto dialogs = window->findChildren<CalibrationDialog*>();
  ASSERT_EQ(dialogs.size(), 1);
  EXPECT_FALSE(dialogs.front()->handEyePage()->collectGroup()->isEnabled());
  delete dialogs.front();

  window->captureSelector()->setSource(CaptureSource::kTwoCameras);
  calibrate->trigger();
  QApplication::processEvents();
  dialogs = window->findChildren<CalibrationDialog*>();
  ASSERT_EQ(dialogs.size(), 1);
  HandEyePage& page = *dialogs.front()->handEyePage();
  EXPECT_TRUE(page.collectGroup()->isEnabled());
  ASSERT_FALSE(window->robotPanel()->isConnected());
  page.setCollectFolder(qPath(tempDir() / "collected"));
  page.setBoard(QStringLiteral("chessboard:9x6:25"));
  EXPECT_FALSE(page.captureSample());
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("no robot pose"))) << page.lastMessage().toStdString();
  EXPECT_EQ(page.collectedCount(), 0);
  EXPECT_FALSE(fs::exists(tempDir() / "collected" / "samples.yml"));
  delete dialogs.front();
}

// ---- DLT rig ----

struct DltScene {
  DltRigLayout layout = defaultDltRigLayout();
  PinholeCamera camera = vgaCamera();
  Isometry3 left = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(60, 0, 0));
  Isometry3 right = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-60, 0, 0));
};

// The default 30-target rig rendered for a 640 x 480, f = 530 px pair with a 120 mm baseline
// and 1 grey level of noise; guesses a few pixels off (as tests/cli/calibrate_cli_test.cpp).
DltScene writeDltInputs(const fs::path& dir) {
  DltScene scene;
  for (const auto& t : scene.layout.targets) {
    scene.layout.left_guess_px.push_back(scene.camera.project(scene.left * t) + Eigen::Vector2d(2, 1));
    scene.layout.right_guess_px.push_back(scene.camera.project(scene.right * t) + Eigen::Vector2d(-1, 2));
  }
  EXPECT_TRUE(writeDltRigLayout(dir / "rig.yml", scene.layout));
  DltRigRenderOptions render;
  render.noise_sigma = 1.0;
  EXPECT_TRUE(
      cv::imwrite((dir / "left.png").string(), toGrey8(renderDltRig(scene.layout, scene.camera, scene.left, render))));
  render.noise_seed = 2;
  EXPECT_TRUE(cv::imwrite((dir / "right.png").string(),
                          toGrey8(renderDltRig(scene.layout, scene.camera, scene.right, render))));
  return scene;
}

TEST(CalibrationPages, DltRigNumbersTheTargetsChartsTheErrorAgainstDistanceAndSaves) {
  test::application();
  const fs::path dir = tempDir();
  const DltScene scene = writeDltInputs(dir);
  CalibrationDialog dialog;
  dialog.resize(1400, 900);
  dialog.show();
  dialog.setMode(CalibrationMode::kDlt);
  DltPage& page = *dialog.dltPage();
  page.setLayoutFile(qPath(dir / "rig.yml"));
  page.setImages(qPath(dir / "left.png"), qPath(dir / "right.png"));
  page.setTargetRadius(5.3);
  ASSERT_TRUE(clickCalibrateAndWait(page)) << page.lastMessage().toStdString();
  const DltRigCalibration* c = page.result();
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->used_targets.size(), 30u);
  // The numbered detections against the true projections.
  double worst = 0.0;
  for (int camera = 0; camera < 2; ++camera) {
    const auto& numbered = page.numbered(camera);
    ASSERT_EQ(numbered.size(), 30u);
    for (std::size_t i = 0; i < 30; ++i) {
      ASSERT_TRUE(numbered[i].has_value()) << "camera " << camera << " target " << i + 1;
      const Eigen::Vector2d truth =
          scene.camera.project((camera == 0 ? scene.left : scene.right) * scene.layout.targets[i]);
      worst = std::max(worst, (*numbered[i] - truth).norm());
    }
  }
  EXPECT_LE(worst, 0.2);
  EXPECT_LE(c->left.rms_reprojection_px, 0.15);
  EXPECT_LE(c->right.rms_reprojection_px, 0.15);
  EXPECT_TRUE(page.rmsText().contains(QString::number(c->left.rms_reprojection_px, 'f', 3)))
      << page.rmsText().toStdString();
  EXPECT_TRUE(page.rmsText().contains(QString::number(c->right.rms_reprojection_px, 'f', 3)));
  EXPECT_FALSE(page.overlayPicture().isNull());

  // The chart: bound, predicted and measured against distance, 500-1500 mm, from the core.
  auto* chart_view = page.findChild<QChartView*>(QStringLiteral("dltAccuracyChart"));
  ASSERT_NE(chart_view, nullptr);
  const auto series = chart_view->chart()->series();
  ASSERT_EQ(series.size(), 4);
  auto* bound = qobject_cast<QLineSeries*>(series[0]);
  auto* predicted = qobject_cast<QLineSeries*>(series[1]);
  ASSERT_TRUE(bound && predicted);
  ASSERT_EQ(bound->count(), static_cast<int>(c->bins.size()));
  ASSERT_EQ(c->bins.size(), 11u);
  EXPECT_DOUBLE_EQ(bound->at(0).x(), 500.0);
  EXPECT_DOUBLE_EQ(bound->at(10).x(), 1500.0);
  for (std::size_t i = 0; i < c->bins.size(); ++i) {
    const DltDistanceBin& bin = c->bins[i];
    EXPECT_DOUBLE_EQ(bound->at(static_cast<int>(i)).y(), bin.bound_mm);
    EXPECT_DOUBLE_EQ(predicted->at(static_cast<int>(i)).y(), bin.predicted_rms_mm);
    // Z^2 sigma_d / (f B) with the true f and B and the estimated pixel noise (sigma_d = sqrt 2 sigma).
    EXPECT_NEAR(bin.bound_mm, bin.distance_mm * bin.distance_mm * std::sqrt(2.0) * c->sigma_pixel / (530.0 * 120.0),
                0.02 * bin.bound_mm + 1e-3);
  }
  for (const DltDistanceBin& bin : c->bins) {
    if (bin.distance_mm == 500.0 || bin.distance_mm == 1000.0 || bin.distance_mm == 1500.0) {
      std::printf("[ dlt page ] %4.0f mm: bound %.2f predicted %.2f measured %.2f mm (%d targets)\n", bin.distance_mm,
                  bin.bound_mm, bin.predicted_rms_mm, bin.measured_rms_mm, bin.measured_count);
      EXPECT_LE(bin.predicted_rms_mm, 1.5 * bin.bound_mm) << bin.distance_mm;
    }
  }
  EXPECT_EQ(page.quality().level, judgeDltRig(*c).level);
  EXPECT_TRUE(page.qualityText().contains(page.quality().word()));
  screenshot(dialog, "calibration_dlt.png");

  const fs::path out = dir / "dlt";
  ASSERT_TRUE(page.save(qPath(out))) << page.lastMessage().toStdString();
  cv::FileStorage fs((out / "dlt.yml").string(), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat p_left;
  fs["P_left"] >> p_left;
  ASSERT_EQ(p_left.rows, 3);
  ASSERT_EQ(p_left.cols, 4);
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 4; ++col) EXPECT_NEAR(p_left.at<double>(r, col), c->left.projection(r, col), 1e-12);
  }
  EXPECT_FALSE(cv::imread((out / "accuracy.png").string()).empty());
  EXPECT_TRUE(fs::exists(out / "report.json"));
  EXPECT_TRUE(fs::exists(out / "report.txt"));
}

TEST(CalibrationPages, DltRigWithoutGuessesOrImageIsAMessageAndWritesNothing) {
  test::application();
  const fs::path dir = tempDir();
  writeDltInputs(dir);
  ASSERT_TRUE(writeDltRigLayout(dir / "bare.yml", defaultDltRigLayout()));
  CalibrationDialog dialog;
  dialog.setMode(CalibrationMode::kDlt);
  DltPage& page = *dialog.dltPage();
  page.setLayoutFile(qPath(dir / "bare.yml"));
  page.setImages(qPath(dir / "left.png"), qPath(dir / "right.png"));
  EXPECT_FALSE(clickCalibrateAndWait(page));
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("left_guess_px"))) << page.lastMessage().toStdString();
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("bare.yml"))) << page.lastMessage().toStdString();
  EXPECT_FALSE(page.hasResult());
  EXPECT_FALSE(page.save(qPath(dir / "out")));
  EXPECT_FALSE(fs::exists(dir / "out"));
  page.setLayoutFile(qPath(dir / "rig.yml"));
  page.setImages(qPath(dir / "left.png"), qPath(dir / "no_right.png"));
  EXPECT_FALSE(clickCalibrateAndWait(page));
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("no_right.png"))) << page.lastMessage().toStdString();
  EXPECT_FALSE(fs::exists(dir / "out"));
}

// ---- PSVS ----

struct PsvsScene {
  PsvsParameters truth = makeSyntheticPsvs(2.5, 1.5);
  BoardSpec board = parseBoardSpec("chessboard:9x6:6").value();
  QString depths;
};

// The scenario of tests/core/psvs_calibration_test.cpp: 9 poses at 330-420 mm tilted up to
// 35 deg, each rendered in both virtual views with 1 grey level of noise, as L0..L8 / R0..R8.
PsvsScene writePsvsInputs(const fs::path& dir) {
  PsvsScene scene;
  const double angles[][3] = {{0, 0, 0},   {35, 0, 5},    {-35, 5, -5},   {0, 35, 10}, {5, -35, 0},
                              {25, 25, 0}, {-25, -25, 8}, {-25, 25, -10}, {25, -25, 4}};
  const Eigen::Vector3d centre(scene.board.gridWidthMm() / 2, scene.board.gridHeightMm() / 2, 0);
  QStringList depths;
  int index = 0;
  for (const auto& a : angles) {
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(degToRad(a[2]), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(degToRad(a[1]), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(degToRad(a[0]), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d where(3.0 * (index % 3 - 1), 2.0 * (index % 2), 330.0 + 11.0 * index);
    const Isometry3 camera_from_board = makeIsometry(r, where - r * centre);
    depths << QString::number(camera_from_board.translation().z(), 'f', 6);
    BoardRenderOptions render;
    render.supersample = 3;
    for (PsvsView view : {PsvsView::kLeft, PsvsView::kRight}) {
      cv::Mat image = renderChessboard(scene.board, psvsVirtualCamera(scene.truth, view),
                                       psvsViewFromCamera(scene.truth, view) * camera_from_board, render);
      addSensorNoise(image, 1.0, static_cast<std::uint64_t>(2 * index + (view == PsvsView::kLeft ? 0 : 1)));
      const std::string name = std::string(view == PsvsView::kLeft ? "L" : "R") + std::to_string(index) + ".png";
      EXPECT_TRUE(cv::imwrite((dir / name).string(), toGrey8(image)));
    }
    ++index;
  }
  scene.depths = depths.join(QStringLiteral(", "));
  return scene;
}

TEST(CalibrationPages, PsvsRecoversTheEightParametersWithUncertaintiesAndSaves) {
  test::application();
  const fs::path dir = tempDir();
  const PsvsScene scene = writePsvsInputs(dir);
  CalibrationDialog dialog;
  dialog.resize(1400, 900);
  dialog.show();
  dialog.setMode(CalibrationMode::kPsvs);
  PsvsPage& page = *dialog.psvsPage();
  page.setViews({qPath(dir / "L*.png")}, {qPath(dir / "R*.png")});
  page.setDistances(scene.depths);
  page.setBoard(QString::fromStdString(scene.board.toString()));
  ASSERT_TRUE(clickCalibrateAndWait(page)) << page.lastMessage().toStdString();
  const PsvsCalibration* c = page.result();
  ASSERT_NE(c, nullptr);
  const PsvsParameters& p = c->parameters;
  const PsvsParameters& t = scene.truth;
  std::printf("[ psvs page ] a_u %+.3f a_v %+.3f u_l0 %+.3f u_r0 %+.3f v_0 %+.3f px, b %+.3f l %+.3f m %+.3f mm\n",
              p.a_u - t.a_u, p.a_v - t.a_v, p.u_l0 - t.u_l0, p.u_r0 - t.u_r0, p.v_0 - t.v_0, p.b - t.b, p.l - t.l,
              p.m - t.m);
  // The tolerances of core/psvs_calibration_test.cpp (about twice the measured errors).
  EXPECT_NEAR(p.a_u, t.a_u, 3.0);
  EXPECT_NEAR(p.a_v, t.a_v, 3.0);
  EXPECT_NEAR(p.u_l0, t.u_l0, 1.5);
  EXPECT_NEAR(p.u_r0, t.u_r0, 1.5);
  EXPECT_NEAR(p.v_0, t.v_0, 1.5);
  EXPECT_NEAR(p.b, t.b, 2.5);
  EXPECT_NEAR(p.l, t.l, 0.3);
  EXPECT_NEAR(p.m, t.m, 2.0);
  ASSERT_EQ(c->poses.size(), 9u);

  // The table shows the values and the one-sigma uncertainties.
  const std::array<double, 8> sigma = page.uncertainties();
  EXPECT_DOUBLE_EQ(sigma[0], 0.5 * std::hypot(c->left_view.std_deviations[0], c->right_view.std_deviations[0]));
  EXPECT_DOUBLE_EQ(sigma[2], c->left_view.std_deviations[2]);
  EXPECT_DOUBLE_EQ(sigma[3], c->right_view.std_deviations[2]);
  for (double s : sigma) EXPECT_TRUE(std::isfinite(s) && s > 0.0) << s;
  EXPECT_LE(std::abs(p.a_u - t.a_u), 3.0 * sigma[0]);  // Zhang's sigma covers the a_u error
  std::printf("[ psvs page ] sigma a_u %.2f a_v %.2f u_l0 %.2f u_r0 %.2f v_0 %.2f px, b %.3f l %.3f m %.3f mm\n",
              sigma[0], sigma[1], sigma[2], sigma[3], sigma[4], sigma[5], sigma[6], sigma[7]);
  auto* table = page.findChild<QTableWidget*>(QStringLiteral("psvsParameters"));
  ASSERT_NE(table, nullptr);
  ASSERT_EQ(table->rowCount(), 8);
  const double values[] = {p.a_u, p.a_v, p.u_l0, p.u_r0, p.v_0, p.b, p.l, p.m};
  for (int r = 0; r < 8; ++r) {
    EXPECT_EQ(table->item(r, 1)->text(), QString::number(values[r], 'f', r < 5 ? 2 : 3)) << r;
    EXPECT_EQ(table->item(r, 2)->text(), QString::number(sigma[static_cast<std::size_t>(r)], 'f', r < 5 ? 2 : 3)) << r;
  }
  // Residual chart: three bar sets (b, l, m equations), one bar per pose, the core's values.
  auto* chart_view = page.findChild<QChartView*>(QStringLiteral("psvsResidualChart"));
  ASSERT_NE(chart_view, nullptr);
  ASSERT_EQ(chart_view->chart()->series().size(), 1);
  auto* bars = qobject_cast<QBarSeries*>(chart_view->chart()->series().front());
  ASSERT_NE(bars, nullptr);
  ASSERT_EQ(bars->barSets().size(), 3);
  for (int i = 0; i < 9; ++i) {
    EXPECT_DOUBLE_EQ(bars->barSets()[0]->at(i), c->poses[static_cast<std::size_t>(i)].b_equation_mm);
    EXPECT_DOUBLE_EQ(bars->barSets()[2]->at(i), c->poses[static_cast<std::size_t>(i)].m_equation_mm);
  }
  EXPECT_EQ(page.quality().level, judgePsvs(*c).level);
  EXPECT_TRUE(page.qualityText().contains(page.quality().word()));
  screenshot(dialog, "calibration_psvs.png");

  const fs::path out = dir / "psvs";
  ASSERT_TRUE(page.save(qPath(out))) << page.lastMessage().toStdString();
  auto rig = readPsvsRig(out / "psvs.yml");
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_NEAR(rig->b, p.b, 1e-9);
  EXPECT_NEAR(rig->l, p.l, 1e-9);
  EXPECT_NEAR(rig->m, p.m, 1e-9);
  EXPECT_NEAR(rig->u_l0, p.u_l0, 1e-9);
  EXPECT_NEAR(rig->a_u, p.a_u, 1e-9);
  EXPECT_TRUE(fs::exists(out / "report.json"));
  EXPECT_TRUE(fs::exists(out / "report.txt"));
}

TEST(CalibrationPages, PsvsWithTooFewDepthsIsAMessageAndWritesNothing) {
  test::application();
  const fs::path dir = tempDir();
  writePsvsInputs(dir);
  CalibrationDialog dialog;
  dialog.setMode(CalibrationMode::kPsvs);
  PsvsPage& page = *dialog.psvsPage();
  page.setViews({qPath(dir / "L*.png")}, {qPath(dir / "R*.png")});
  page.setBoard(QStringLiteral("chessboard:9x6:6"));
  page.setDistances(QStringLiteral("350, 360"));
  EXPECT_FALSE(clickCalibrateAndWait(page));
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("depths: 2 values for 9 board poses")))
      << page.lastMessage().toStdString();
  EXPECT_FALSE(page.hasResult());
  EXPECT_FALSE(page.save(qPath(dir / "out")));
  EXPECT_FALSE(fs::exists(dir / "out"));
  // Refused before starting: a depth that is not a number, a board that does not parse.
  page.setDistances(QStringLiteral("350, abc"));
  EXPECT_FALSE(page.run());
  EXPECT_TRUE(page.lastMessage().contains(QStringLiteral("'abc'"))) << page.lastMessage().toStdString();
  page.setDistances(QStringLiteral("350"));
  page.setBoard(QStringLiteral("chessboard:9x:6"));
  EXPECT_FALSE(page.run());
  EXPECT_TRUE(page.lastMessage().startsWith(QStringLiteral("board:"))) << page.lastMessage().toStdString();
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace seampilot::gui
