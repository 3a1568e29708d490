// CalibrationDialog on the real OpenCV stereo set: the dialog shows the core's result, one bar
// per view, dropping a view recalibrates, errors are messages naming the board or the file,
// Save writes files readStereoRig reads, cancel keeps the previous state.
#include "seampilot/gui/calibration_dialog.h"

#include <gtest/gtest.h>

#include <QBarSeries>
#include <QBarSet>
#include <QChart>
#include <QChartView>
#include <QPixmap>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "gui_test_support.h"
#include "seampilot/core/rig_io.h"
#include "test_support.h"

namespace seampilot::gui {
namespace {

namespace fs = std::filesystem;
using seampilot::test::sharedDataDir;
using seampilot::test::tempDir;
using test::qPath;

constexpr int kTimeoutMs = 180000;

fs::path setDir() {
  return sharedDataDir() / "opencv-samples";
}

std::vector<std::string> files(const char* side) {
  std::vector<std::string> out;
  for (int i = 1; i <= 9; ++i)
    out.push_back((setDir() / (std::string(side) + "0" + std::to_string(i) + ".jpg")).string());
  return out;
}

BoardDetection detect(const std::string& file, const BoardSpec& board) {
  auto detection = detectBoard(cv::imread(file, cv::IMREAD_GRAYSCALE), board);
  EXPECT_TRUE(detection) << detection.message();
  return *detection;
}

// The core alone, as seampilot-cli calibrate stereo does it.
std::vector<StereoView> coreStereoViews(const BoardSpec& board) {
  std::vector<StereoView> views;
  const auto left = files("left");
  const auto right = files("right");
  for (std::size_t i = 0; i < left.size(); ++i) {
    views.push_back({fs::path(left[i]).filename().string() + " | " + fs::path(right[i]).filename().string(),
                     detect(left[i], board), detect(right[i], board)});
  }
  return views;
}

QBarSet* onlyBarSet(CalibrationDialog& dialog) {
  auto* view = dialog.findChild<QChartView*>(QStringLiteral("errorChart"));
  if (!view) return nullptr;
  const auto series = view->chart()->series();
  if (series.size() != 1) return nullptr;
  auto* bars = qobject_cast<QBarSeries*>(series.front());
  if (!bars || bars->barSets().size() != 1) return nullptr;
  return bars->barSets().front();
}

TEST(CalibrationDialog, StereoOnTheRealSetShowsTheCoreResultDropsAViewAndSaves) {
  test::application();
  ASSERT_TRUE(fs::exists(setDir() / "left01.jpg")) << setDir();
  CalibrationDialog dialog;
  dialog.resize(1400, 900);
  dialog.show();
  dialog.setImages({qPath(setDir() / "left*.jpg")}, {qPath(setDir() / "right*.jpg")});
  dialog.setBoard(QStringLiteral("chessboard:9x6:25"));
  EXPECT_EQ(dialog.mode(), CalibrationMode::kStereo);
  EXPECT_TRUE(dialog.boardProblem().isEmpty());
  ASSERT_TRUE(dialog.runAndWait(kTimeoutMs)) << dialog.lastMessage().toStdString();
  ASSERT_NE(dialog.stereoResult(), nullptr);

  const BoardSpec board = *parseBoardSpec("chessboard:9x6:25");
  const std::vector<StereoView> views = coreStereoViews(board);
  auto core = calibrateStereo(board, views);
  ASSERT_TRUE(core) << core.message();
  const StereoCalibration& shown = *dialog.stereoResult();
  EXPECT_NEAR(shown.rms_px, core->rms_px, 1e-12);
  EXPECT_NEAR(shown.average_epipolar_error_px, core->average_epipolar_error_px, 1e-12);
  EXPECT_MATRIX_NEAR(shown.rig.right_from_left.matrix(), core->rig.right_from_left.matrix(), 1e-9);
  EXPECT_TRUE(dialog.rmsText().contains(QString::number(core->rms_px, 'f', 3))) << dialog.rmsText().toStdString();
  EXPECT_LE(core->rms_px, 0.35);

  // One bar per pair, each the pair's left/right RMS together.
  ASSERT_EQ(dialog.viewNames().size(), 9);
  ASSERT_EQ(dialog.usedViewNames().size(), 9);
  QBarSet* bars = onlyBarSet(dialog);
  ASSERT_NE(bars, nullptr);
  ASSERT_EQ(bars->count(), 9);
  for (int i = 0; i < 9; ++i) {
    const StereoPairError& pair = core->pairs[static_cast<std::size_t>(i)];
    EXPECT_NEAR(bars->at(i),
                std::sqrt(0.5 * (pair.left_rms_px * pair.left_rms_px + pair.right_rms_px * pair.right_rms_px)), 1e-12);
  }
  // The real set's stereo error is well under the thresholds: no RMS or epipolar complaint.
  const CalibrationQuality quality = dialog.quality();
  EXPECT_FALSE(quality.word().isEmpty());
  for (const QString& reason : quality.reasons) {
    EXPECT_FALSE(reason.contains(QStringLiteral("RMS"))) << reason.toStdString();
    EXPECT_FALSE(reason.contains(QStringLiteral("epipolar"))) << reason.toStdString();
  }
  EXPECT_TRUE(dialog.qualityText().contains(quality.word()));

  // Screenshot: under the test's folder, and into SEAMPILOT_SCREENSHOT_DIR when set (the
  // documentation's picture is taken that way; tests never write into the source tree).
  dialog.selectView(0);
  QApplication::processEvents();
  const QPixmap shot = dialog.grab();
  EXPECT_TRUE(shot.save(qPath(tempDir() / "calibration_dialog.png")));
  if (const QByteArray extra = qgetenv("SEAMPILOT_SCREENSHOT_DIR"); !extra.isEmpty()) {
    fs::create_directories(fs::path(extra.toStdString()));
    EXPECT_TRUE(shot.save(qPath(fs::path(extra.toStdString()) / "calibration_dialog.png")));
  }

  // Save: the files of seampilot-cli calibrate stereo.
  const fs::path out = tempDir() / "rig";
  ASSERT_TRUE(dialog.save(qPath(out))) << dialog.lastMessage().toStdString();
  auto rig = readStereoRig(out);
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_MATRIX_NEAR(rig->right_from_left.matrix(), shown.rig.right_from_left.matrix(), 1e-9);
  EXPECT_NEAR(rig->left.fx, shown.rig.left.fx, 1e-9);
  for (const char* name : {"left.yml", "right.yml", "report.json", "report.txt"}) {
    EXPECT_TRUE(fs::exists(out / name)) << name;
  }

  // Drop the fourth pair: recalibrated on the other eight, equal to the core on those.
  const QString dropped = dialog.viewNames()[3];
  ASSERT_TRUE(dialog.dropViews({dropped}));
  ASSERT_TRUE(dialog.waitUntilIdle(kTimeoutMs)) << dialog.lastMessage().toStdString();
  EXPECT_EQ(dialog.usedViewNames().size(), 8);
  EXPECT_FALSE(dialog.usedViewNames().contains(dropped));
  EXPECT_EQ(dialog.viewNames().size(), 9);  // still listed, as dropped
  std::vector<StereoView> kept = views;
  kept.erase(kept.begin() + 3);
  auto core_kept = calibrateStereo(board, kept);
  ASSERT_TRUE(core_kept) << core_kept.message();
  EXPECT_NEAR(dialog.stereoResult()->rms_px, core_kept->rms_px, 1e-12);
  EXPECT_NE(dialog.stereoResult()->rms_px, core->rms_px);
  EXPECT_TRUE(dialog.rmsText().contains(QString::number(core_kept->rms_px, 'f', 3)));
  bars = onlyBarSet(dialog);
  ASSERT_NE(bars, nullptr);
  EXPECT_EQ(bars->count(), 8);
  // An unknown name is refused and changes nothing.
  EXPECT_FALSE(dialog.dropViews({QStringLiteral("nowhere.jpg")}));
  EXPECT_TRUE(dialog.lastMessage().contains(QStringLiteral("nowhere.jpg")));
  EXPECT_EQ(dialog.usedViewNames().size(), 8);
}

TEST(CalibrationDialog, IntrinsicsEqualTheCoreWithOneBarPerView) {
  test::application();
  CalibrationDialog dialog;
  dialog.setMode(CalibrationMode::kIntrinsics);
  dialog.setImages({qPath(setDir() / "left*.jpg")}, {});
  dialog.setBoard(QStringLiteral("chessboard:9x6:25"));
  ASSERT_TRUE(dialog.runAndWait(kTimeoutMs)) << dialog.lastMessage().toStdString();
  ASSERT_NE(dialog.intrinsicsResult(), nullptr);
  const BoardSpec board = *parseBoardSpec("chessboard:9x6:25");
  std::vector<CalibrationView> views;
  for (const auto& file : files("left")) views.push_back({fs::path(file).filename().string(), detect(file, board)});
  auto core = calibrateIntrinsics(board, views);
  ASSERT_TRUE(core) << core.message();
  EXPECT_NEAR(dialog.intrinsicsResult()->rms_px, core->rms_px, 1e-12);
  EXPECT_TRUE(dialog.rmsText().contains(QString::number(core->rms_px, 'f', 3)));
  QBarSet* bars = onlyBarSet(dialog);
  ASSERT_NE(bars, nullptr);
  ASSERT_EQ(bars->count(), 9);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(bars->at(i), core->per_view_rms_px[static_cast<std::size_t>(i)], 1e-12);

  const fs::path out = tempDir() / "camera";
  ASSERT_TRUE(dialog.save(qPath(out))) << dialog.lastMessage().toStdString();
  auto camera = readCameraFile(out / "camera.yml");
  ASSERT_TRUE(camera) << camera.message();
  EXPECT_NEAR(camera->fx, core->camera.fx, 1e-6);
  EXPECT_TRUE(readCameraFile(out / "camera_info.yaml"));
}

TEST(CalibrationDialog, BadInputsAreMessagesNamingTheBoardOrTheFile) {
  test::application();
  CalibrationDialog dialog;
  dialog.setImages({qPath(setDir() / "left*.jpg")}, {qPath(setDir() / "right*.jpg")});

  // A wrong board spec: shown as typed, and run refuses.
  dialog.setBoard(QStringLiteral("chessboard:9x:25"));
  EXPECT_TRUE(dialog.boardProblem().contains(QStringLiteral("chessboard:9x:25")))
      << dialog.boardProblem().toStdString();
  EXPECT_FALSE(dialog.run());
  EXPECT_TRUE(dialog.lastOperationFailed());
  EXPECT_TRUE(dialog.lastMessage().contains(QStringLiteral("board"))) << dialog.lastMessage().toStdString();
  EXPECT_FALSE(dialog.isBusy());

  // A board that is not in the images: too few views, naming the images.
  dialog.setMode(CalibrationMode::kIntrinsics);
  dialog.setBoard(QStringLiteral("chessboard:7x5:25"));
  EXPECT_TRUE(dialog.boardProblem().isEmpty());
  EXPECT_FALSE(dialog.runAndWait(kTimeoutMs));
  EXPECT_TRUE(dialog.lastOperationFailed());
  EXPECT_TRUE(dialog.lastMessage().contains(QStringLiteral("too few views"))) << dialog.lastMessage().toStdString();
  EXPECT_TRUE(dialog.lastMessage().contains(QStringLiteral("left01.jpg"))) << dialog.lastMessage().toStdString();
  EXPECT_FALSE(dialog.hasResult());
  EXPECT_EQ(dialog.viewNames().size(), 9);  // the detections are listed (board not found)
  EXPECT_FALSE(dialog.save(qPath(tempDir() / "none")));
  EXPECT_FALSE(fs::exists(tempDir() / "none"));

  // A pattern that matches nothing, a file that is not an image.
  dialog.setBoard(QStringLiteral("chessboard:9x6:25"));
  dialog.setImages({qPath(setDir() / "nothing*.jpg")}, {});
  EXPECT_FALSE(dialog.runAndWait(kTimeoutMs));
  EXPECT_TRUE(dialog.lastMessage().contains(QStringLiteral("nothing*.jpg"))) << dialog.lastMessage().toStdString();
  const fs::path not_image = tempDir() / "not_an_image.jpg";
  std::ofstream(not_image) << "text";
  dialog.setImages({qPath(not_image)}, {});
  EXPECT_FALSE(dialog.runAndWait(kTimeoutMs));
  EXPECT_TRUE(dialog.lastMessage().contains(QStringLiteral("not_an_image.jpg"))) << dialog.lastMessage().toStdString();

  // Different counts of left and right images.
  dialog.setImages({qPath(setDir() / "left*.jpg")}, {qPath(setDir() / "right01.jpg")});
  EXPECT_FALSE(dialog.runAndWait(kTimeoutMs));
  EXPECT_TRUE(dialog.lastMessage().contains(QStringLiteral("9 left images but 1 right")))
      << dialog.lastMessage().toStdString();
}

TEST(CalibrationDialog, CancelStopsTheWorkerAndKeepsNoHalfResult) {
  test::application();
  CalibrationDialog dialog;
  dialog.setImages({qPath(setDir() / "left*.jpg")}, {qPath(setDir() / "right*.jpg")});
  dialog.setBoard(QStringLiteral("chessboard:9x6:25"));
  ASSERT_TRUE(dialog.run());
  EXPECT_TRUE(dialog.isBusy());
  EXPECT_FALSE(dialog.run());  // one at a time
  dialog.cancel();
  EXPECT_FALSE(dialog.waitUntilIdle(kTimeoutMs));  // idle, but nothing calibrated
  EXPECT_FALSE(dialog.isBusy());
  EXPECT_FALSE(dialog.hasResult());
  EXPECT_TRUE(dialog.lastMessage().contains(QStringLiteral("cancelled"))) << dialog.lastMessage().toStdString();
}

// The verdict's thresholds (docs/calibration.md, GUI) on made-up results.
IntrinsicsCalibration madeUpCamera(double rms, double cells) {
  IntrinsicsCalibration c;
  c.rms_px = rms;
  c.camera.width = 640;
  c.camera.height = 480;
  c.camera.fx = c.camera.fy = 530.0;
  c.std_deviations.assign(18, 0.0);
  c.std_deviations[0] = 1.0;
  c.coverage.grid_cols = 8;
  c.coverage.grid_rows = 6;
  c.coverage.cell_fraction = cells;
  for (int i = 0; i < 10; ++i) {
    c.view_names.push_back(QStringLiteral("v%1.png").arg(i).toStdString());  // (GCC 12 -Wrestrict on "v" + ...)
    c.per_view_rms_px.push_back(rms);
  }
  return c;
}

bool anyReasonContains(const CalibrationQuality& quality, const char* text) {
  for (const QString& reason : quality.reasons) {
    if (reason.contains(QString::fromLatin1(text))) return true;
  }
  return false;
}

TEST(CalibrationQuality, ThresholdsGiveGoodMarginalAndBadWithTheReason) {
  using Level = CalibrationQuality::Level;
  EXPECT_EQ(judgeIntrinsics(madeUpCamera(0.3, 0.7)).level, Level::kGood);
  EXPECT_TRUE(judgeIntrinsics(madeUpCamera(0.3, 0.7)).reasons.isEmpty());

  const CalibrationQuality rms_marginal = judgeIntrinsics(madeUpCamera(0.7, 0.7));
  EXPECT_EQ(rms_marginal.level, Level::kMarginal);
  EXPECT_TRUE(anyReasonContains(rms_marginal, "0.700 px"));
  EXPECT_EQ(judgeIntrinsics(madeUpCamera(1.2, 0.7)).level, Level::kBad);

  const CalibrationQuality sparse = judgeIntrinsics(madeUpCamera(0.3, 0.4));
  EXPECT_EQ(sparse.level, Level::kMarginal);
  EXPECT_TRUE(anyReasonContains(sparse, "40 %"));
  EXPECT_EQ(judgeIntrinsics(madeUpCamera(0.3, 0.2)).level, Level::kBad);

  IntrinsicsCalibration outlier = madeUpCamera(0.3, 0.7);
  outlier.per_view_rms_px[4] = 0.9;
  const CalibrationQuality one_bad_view = judgeIntrinsics(outlier);
  EXPECT_EQ(one_bad_view.level, Level::kMarginal);
  EXPECT_TRUE(anyReasonContains(one_bad_view, "v4.png"));
  EXPECT_FALSE(anyReasonContains(one_bad_view, "v3.png"));

  IntrinsicsCalibration uncertain = madeUpCamera(0.3, 0.7);
  uncertain.std_deviations[0] = 8.0;  // 1.5 % of fx
  EXPECT_EQ(judgeIntrinsics(uncertain).level, Level::kMarginal);
  EXPECT_TRUE(anyReasonContains(judgeIntrinsics(uncertain), "fx"));

  StereoCalibration stereo;
  stereo.left_mono = stereo.right_mono = madeUpCamera(0.2, 0.7);
  stereo.mono_rms_px = 0.2;
  stereo.rms_px = 0.22;
  stereo.average_epipolar_error_px = 0.2;
  for (int i = 0; i < 10; ++i)
    stereo.pairs.push_back({QStringLiteral("p%1").arg(i).toStdString(), 0.22, 0.22, 0.2, 0.1, 0.5});
  EXPECT_EQ(judgeStereo(stereo).level, Level::kGood)
      << judgeStereo(stereo).reasons.join(QLatin1Char('\n')).toStdString();
  stereo.average_epipolar_error_px = 1.4;
  EXPECT_EQ(judgeStereo(stereo).level, Level::kBad);
  EXPECT_TRUE(anyReasonContains(judgeStereo(stereo), "epipolar"));
  stereo.average_epipolar_error_px = 0.2;
  stereo.rms_px = 0.4;  // 2 x the mono RMS: the core's explanation is passed on
  stereo.explanation = {"pair p7 moved"};
  const CalibrationQuality explained = judgeStereo(stereo);
  EXPECT_EQ(explained.level, Level::kMarginal);
  EXPECT_TRUE(anyReasonContains(explained, "pair p7 moved"));
}

}  // namespace
}  // namespace seampilot::gui
