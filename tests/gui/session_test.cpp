// The session around the workflow: undo/redo of seam and pipeline edits (keys and the undo
// stack), project save/open round trip, recovery after a simulated crash, a bad project file
// (a message, nothing changed), dock layout restored from QSettings, and a screenshot.
#include <gmock/gmock.h>

#include <QDir>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QListWidget>
#include <QMenu>
#include <QMessageBox>
#include <QPushButton>
#include <QSettings>
#include <QTableWidget>
#include <QToolButton>
#include <QUndoStack>
#include <algorithm>
#include <fstream>

#include "gui_test_support.h"
#include "seampilot/core/project.h"
#include "seampilot/gui/calibration_dialog.h"
#include "seampilot/gui/edge_picker_dock.h"
#include "seampilot/gui/image_view.h"
#include "seampilot/gui/path_3d_view.h"
#include "seampilot/gui/path_dock.h"
#include "seampilot/gui/pipeline_dock.h"
#include "seampilot/gui/robot_panel.h"

namespace seampilot::gui {
namespace {

using test::qPath;
using test::samplesDir;

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::vector<cv::Point>> seamPixels(const MainWindow& window) {
  std::vector<std::vector<cv::Point>> pixels;
  for (const Seam& seam : window.job().seams().seams()) pixels.push_back(seam.pixels);
  return pixels;
}

class Session : public test::GuiTest {
 protected:
  std::unique_ptr<MainWindow> openSample() {
    auto window = makeWindow();
    EXPECT_TRUE(window->openProject(qPath(samplesDir() / "sample.seampilot")));
    EXPECT_TRUE(test::waitIdle(*window));
    EXPECT_TRUE(window->job().pipelineComplete()) << window->lastError().toStdString();
    return window;
  }
};

TEST_F(Session, UndoRedoSeamEditsWithTheKeyboard) {
  auto window = openSample();
  ASSERT_TRUE(window->pickSeed({110, 250}));
  ASSERT_TRUE(window->pickSeed({154, 300}));
  const auto two = seamPixels(*window);
  ASSERT_EQ(two.size(), 2u);
  ASSERT_TRUE(window->eraseArea(QRect(100, 240, 12, 12)));
  const auto erased = seamPixels(*window);
  EXPECT_LT(erased[0].size(), two[0].size());
  ASSERT_TRUE(window->drawPolyline({QPoint(20, 20), QPoint(60, 40), QPoint(80, 90)}));
  EXPECT_EQ(window->job().seams().size(), 3u);
  EXPECT_EQ(window->undoStack()->count(), 4);

  window->imageView()->setFocus();  // a focused text field would take Ctrl+Z for its own text
  QTest::keyClick(window.get(), Qt::Key_Z, Qt::ControlModifier);  // undo the polyline
  EXPECT_EQ(window->undoStack()->index(), 3);
  EXPECT_EQ(window->job().seams().size(), 2u);
  EXPECT_EQ(seamPixels(*window), erased);
  QTest::keyClick(window.get(), Qt::Key_Z, Qt::ControlModifier);  // undo the erase
  EXPECT_EQ(seamPixels(*window), two);
  EXPECT_EQ(window->edgePickerDock()->seamList()->count(), 2);
  QTest::keyClick(window.get(), Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);  // redo the erase
  EXPECT_EQ(seamPixels(*window), erased);
  window->undoStack()->undo();
  window->undoStack()->undo();
  window->undoStack()->undo();
  EXPECT_TRUE(window->job().seams().empty());
  window->undoStack()->redo();
  ASSERT_EQ(window->job().seams().size(), 1u);
  EXPECT_EQ(window->job().seams().seams()[0].pixels, two[0]);
  // A failed pick is a message and no undo step.
  const int steps = window->undoStack()->count();
  EXPECT_FALSE(window->pickSeed({600, 5}));  // outside the image
  EXPECT_FALSE(window->lastError().isEmpty());
  EXPECT_EQ(window->undoStack()->count(), steps);
}

TEST_F(Session, UndoRedoPipelineEditsFromTheDock) {
  auto window = openSample();
  const Pipeline original = window->job().pipeline;
  PipelineDock* dock = window->pipelineDock();
  // Add an op through the dock's menu entry, then edit one of its parameters in the table.
  dock->selectRow(0);
  dock->addStep(QStringLiteral("median"));
  ASSERT_EQ(window->job().pipeline.steps.size(), original.steps.size() + 1);
  EXPECT_EQ(window->job().pipeline.steps[0].op, "median");
  dock->selectRow(1);
  QTableWidget* table = dock->parameterTable();
  ASSERT_GE(table->rowCount(), 1);
  table->item(0, 1)->setText(QStringLiteral("5"));  // what typing into the cell does
  EXPECT_EQ(window->job().pipeline.steps[0].param("ksize"), 5);
  table->item(0, 1)->setText(QStringLiteral("4"));  // even: refused, nothing pushed
  EXPECT_EQ(window->job().pipeline.steps[0].param("ksize"), 5);
  dock->selectRow(2);
  dock->moveSelectedStep(-1);
  EXPECT_EQ(window->job().pipeline.steps[0].op, original.steps[0].op);
  EXPECT_EQ(window->undoStack()->count(), 3);

  window->undoStack()->undo();  // the move
  EXPECT_EQ(window->job().pipeline.steps[0].op, "median");
  window->undoStack()->undo();  // the parameter
  EXPECT_EQ(window->job().pipeline.steps[0].param("ksize"), 3);
  window->undoStack()->undo();  // the add
  EXPECT_EQ(window->job().pipeline, original);
  EXPECT_EQ(dock->pipeline(), original);
  window->undoStack()->redo();
  window->undoStack()->redo();
  EXPECT_EQ(window->job().pipeline.steps[0].param("ksize"), 5);
  // The edited pipeline runs.
  ASSERT_TRUE(window->runPipeline());
  ASSERT_TRUE(test::waitIdle(*window));
  EXPECT_TRUE(window->job().pipelineComplete()) << window->lastError().toStdString();
}

TEST_F(Session, ProjectSaveAndOpenReproducesTheSession) {
  auto window = openSample();
  ASSERT_TRUE(window->pickSeed({110, 250}));
  ASSERT_TRUE(window->pickSeed({181, 265}));
  ASSERT_TRUE(window->removeSeam(window->job().seams().seams()[0].id));
  ASSERT_TRUE(window->drawLine({30, 400}, {90, 420}));
  window->pathDock()->setParameters([] {
    PathParameters parameters;
    parameters.points = 40;
    parameters.max_seeds = 30;
    parameters.follow_ends_px = 300;
    return parameters;
  }());
  ASSERT_TRUE(window->findCorrespondences());
  ASSERT_TRUE(test::waitIdle(*window));
  // The drawn line has no edge in the other view: remove it before the path.
  if (window->job().correspondences().empty()) {
    ASSERT_TRUE(window->removeSeam(window->job().seams().seams().back().id));
    ASSERT_TRUE(window->findCorrespondences());
    ASSERT_TRUE(test::waitIdle(*window));
  }
  ASSERT_TRUE(window->computeTrajectory());
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_FALSE(window->results().empty()) << window->lastError().toStdString();
  const auto file = seampilot::test::tempDir() / "session.seampilot";
  ASSERT_TRUE(window->saveProject(qPath(file)));
  EXPECT_FALSE(window->isModified());
  const std::string saved = readText(file);

  auto reopened = makeWindow();
  ASSERT_TRUE(reopened->openProject(qPath(file)));
  ASSERT_TRUE(test::waitIdle(*reopened));
  EXPECT_EQ(seamPixels(*reopened), seamPixels(*window));
  EXPECT_EQ(reopened->job().seams().seams().back().id, window->job().seams().seams().back().id);
  EXPECT_EQ(reopened->job().pipeline, window->job().pipeline);
  EXPECT_EQ(reopened->pathDock()->parameters().points, 40);
  EXPECT_EQ(reopened->pathDock()->parameters().max_seeds, 30);
  EXPECT_EQ(reopened->pathDock()->parameters().follow_ends_px, 300);
  ASSERT_EQ(reopened->pathDock()->table()->rowCount(), window->pathDock()->table()->rowCount());
  for (int row = 0; row < window->pathDock()->table()->rowCount(); ++row) {
    for (int column = 0; column < PathDock::kColumns; ++column) {
      EXPECT_EQ(reopened->pathDock()->table()->item(row, column)->data(Qt::UserRole),
                window->pathDock()->table()->item(row, column)->data(Qt::UserRole));
    }
  }
  // Saving the reopened session writes the same file.
  const auto again = seampilot::test::tempDir() / "again.seampilot";
  ASSERT_TRUE(reopened->saveProject(qPath(again)));
  EXPECT_EQ(readText(again), saved);
}

// The arc tool (its button; key C): three clicks draw an arc through them, one undo step; the project
// brings it back as an arc (the same pixels, not the polyline through its points).
TEST_F(Session, ArcToolDrawsAnArcThatComesBackFromTheProject) {
  auto window = openSample();
  const size_t before = window->job().seams().size();
  const int steps = window->undoStack()->count();
  ImageView* view = window->imageView();
  auto* arc_button = window->edgePickerDock()->findChild<QToolButton*>(QStringLiteral("toolArc"));
  ASSERT_NE(arc_button, nullptr);
  EXPECT_EQ(arc_button->shortcut(), QKeySequence(Qt::Key_C));
  QTest::mouseClick(arc_button, Qt::LeftButton);
  ASSERT_EQ(view->tool(), PickTool::kArc);
  const std::vector<cv::Point> clicks = {{200, 400}, {240, 430}, {290, 405}};
  for (const cv::Point& click : clicks) {
    // As the operator-flow test clicks: at 2x, a pixel is two screen pixels wide.
    const QPointF pixel(click.x, click.y);
    view->actualSize();
    view->zoomBy(2.0);
    view->centerOn(pixel);
    QTest::mouseClick(view->viewport(), Qt::LeftButton, Qt::NoModifier, view->viewportPointOf(pixel));
  }
  ASSERT_EQ(window->job().seams().size(), before + 1) << window->lastError().toStdString();
  EXPECT_EQ(window->undoStack()->count(), steps + 1);
  const Seam& arc = window->job().seams().seams().back();
  EXPECT_EQ(arc.origin, Seam::Origin::Drawn);
  EXPECT_EQ(arc.vertices, clicks);
  // An arc, not the two chords through its points: it leaves them by more than a pixel.
  auto distance_to_chords = [&](const cv::Point& p) {
    double best = 1e9;
    for (size_t k = 0; k + 1 < clicks.size(); ++k) {
      const cv::Point2d a(clicks[k]), ab = cv::Point2d(clicks[k + 1]) - a;
      const double t = std::clamp((cv::Point2d(p) - a).dot(ab) / ab.dot(ab), 0.0, 1.0);
      best = std::min(best, cv::norm(a + t * ab - cv::Point2d(p)));
    }
    return best;
  };
  double farthest = 0;
  for (const cv::Point& p : arc.pixels) farthest = std::max(farthest, distance_to_chords(p));
  EXPECT_GT(farthest, 2.0);

  const auto file = seampilot::test::tempDir() / "arc.seampilot";
  ASSERT_TRUE(window->saveProject(qPath(file)));
  EXPECT_THAT(readText(file), ::testing::HasSubstr("kind: arc"));
  auto reopened = makeWindow();
  ASSERT_TRUE(reopened->openProject(qPath(file)));
  ASSERT_TRUE(test::waitIdle(*reopened));
  EXPECT_EQ(seamPixels(*reopened), seamPixels(*window));
}

TEST_F(Session, BadProjectFileIsAMessageAndChangesNothing) {
  auto window = openSample();
  ASSERT_TRUE(window->pickSeed({110, 250}));
  const auto before = seamPixels(*window);
  const Pipeline pipeline = window->job().pipeline;
  const auto bad = seampilot::test::tempDir() / "bad.seampilot";
  {
    std::ofstream out(bad);
    out << "%YAML:1.0\n---\nformat: seampilot-project\nversion: 1\ncapture_mode: mono\n";
  }
  EXPECT_FALSE(window->openProject(qPath(bad)));
  EXPECT_TRUE(window->lastError().contains(QStringLiteral("capture_mode"))) << window->lastError().toStdString();
  EXPECT_TRUE(window->lastError().contains(qPath(bad)));
  const auto boxes = window->findChildren<QMessageBox*>(QStringLiteral("errorBox"));
  ASSERT_FALSE(boxes.isEmpty());
  EXPECT_TRUE(boxes.back()->text().contains(QStringLiteral("capture_mode")));
  EXPECT_EQ(seamPixels(*window), before);
  EXPECT_EQ(window->job().pipeline, pipeline);
  // A project that reads but whose image is missing: the same, after the background load.
  auto project = readProject(samplesDir() / "sample.seampilot");
  ASSERT_TRUE(project);
  project->files.complex = seampilot::test::tempDir() / "missing.png";
  const auto missing = seampilot::test::tempDir() / "missing.seampilot";
  ASSERT_TRUE(writeProject(missing, *project));
  EXPECT_TRUE(window->openProject(qPath(missing)));
  ASSERT_TRUE(test::waitIdle(*window));
  EXPECT_TRUE(window->lastError().contains(QStringLiteral("missing.png"))) << window->lastError().toStdString();
  EXPECT_EQ(seamPixels(*window), before);
  EXPECT_TRUE(window->job().pipelineComplete());
  EXPECT_EQ(window->projectFile(), qPath(samplesDir() / "sample.seampilot"));
}

TEST_F(Session, RecoveryAfterASimulatedCrash) {
  const QString recovery = qPath(seampilot::test::tempDir() / "recovery.seampilot");
  std::vector<std::vector<cv::Point>> before;
  {
    auto window = openSample();
    EXPECT_FALSE(window->recoveryAvailable());
    ASSERT_TRUE(window->pickSeed({154, 300}));
    window->setAutosaveInterval(20);
    ASSERT_TRUE(test::waitFor([&] { return window->recoveryAvailable(); }, 5000)) << "no autosave";
    before = seamPixels(*window);
    // The crash: the window goes away without closing (no closeEvent, no clean-up).
  }
  auto restarted = makeWindow();
  ASSERT_TRUE(restarted->recoveryAvailable());
  QString asked;
  restarted->offerRecovery([&](const QString& when) {
    asked = when;
    return true;
  });
  EXPECT_FALSE(asked.isEmpty());
  ASSERT_TRUE(test::waitIdle(*restarted));
  EXPECT_EQ(seamPixels(*restarted), before);
  EXPECT_TRUE(restarted->isModified());
  EXPECT_TRUE(restarted->projectFile().isEmpty());
  // A clean close removes the recovery file: nothing offered next time.
  restarted->close();
  EXPECT_FALSE(QFileInfo::exists(recovery));
  auto clean = makeWindow();
  bool offered = false;
  clean->offerRecovery([&](const QString&) { return offered = true; });
  EXPECT_FALSE(offered);
}

TEST_F(Session, OpenedProjectsAreInTheRecentMenu) {
  auto window = openSample();
  auto* recent = window->findChild<QMenu*>(QStringLiteral("menuRecent"));
  ASSERT_NE(recent, nullptr);
  ASSERT_EQ(recent->actions().size(), 1);
  EXPECT_EQ(recent->actions()[0]->toolTip(), QFileInfo(qPath(samplesDir() / "sample.seampilot")).absoluteFilePath());
  // A new window lists it too, and its entry opens it.
  auto second = makeWindow();
  auto* second_recent = second->findChild<QMenu*>(QStringLiteral("menuRecent"));
  ASSERT_EQ(second_recent->actions().size(), 1);
  second_recent->actions()[0]->trigger();
  ASSERT_TRUE(test::waitIdle(*second));
  EXPECT_TRUE(second->job().pipelineComplete());
  EXPECT_EQ(QFileInfo(second->projectFile()).fileName(), QStringLiteral("sample.seampilot"));
}

TEST_F(Session, DockLayoutIsRememberedInSettings) {
  {
    auto window = makeWindow();
    QDockWidget* histogram = window->dock(QStringLiteral("histogramDock"));
    ASSERT_NE(histogram, nullptr);
    histogram->setFloating(true);
    window->dock(QStringLiteral("logDock"))->hide();
    window->close();
  }
  auto window = makeWindow();
  EXPECT_TRUE(window->dock(QStringLiteral("histogramDock"))->isFloating());
  EXPECT_FALSE(window->dock(QStringLiteral("logDock"))->isVisible());
  for (const char* name : {"pipelineDock", "edgePickerDock", "histogramDock", "pathDock", "path3dDock", "systemDock",
                           "jogDock", "logDock"}) {
    EXPECT_NE(window->dock(QString::fromLatin1(name)), nullptr) << name;
  }
}

TEST_F(Session, EveryControlHasATooltip) {
  auto window = openSample();
  QStringList missing;
  for (QAbstractButton* button : window->findChildren<QAbstractButton*>()) {
    if (button->toolTip().isEmpty() && !button->text().isEmpty() && button->isVisibleTo(window.get()) &&
        qobject_cast<QMessageBox*>(button->window()) == nullptr &&
        button->objectName() != QStringLiteral("qt_toolbar_ext_button"))
      missing << button->text();
  }
  for (QAction* action : window->findChildren<QAction*>()) {
    if (!action->text().isEmpty() && !action->isSeparator() &&
        action->toolTip() == action->text().remove(QLatin1Char('&')) && action->menu() == nullptr &&
        !action->objectName().isEmpty())
      missing << action->objectName();
  }
  EXPECT_TRUE(missing.isEmpty()) << missing.join(QStringLiteral(", ")).toStdString();
}

TEST_F(Session, ScreenshotOfTheSampleWithAPath) {
  auto window = openSample();
  ASSERT_TRUE(window->pickSeed({110, 250}));
  ASSERT_TRUE(window->pickSeed({154, 300}));
  ASSERT_TRUE(window->pickSeed({181, 265}));
  window->pathDock()->setOutputFile(qPath(seampilot::test::tempDir() / "shot_path.txt"));
  ASSERT_TRUE(window->pathAndSave());
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_EQ(window->results().size(), 3u) << window->lastError().toStdString();
  window->pathDock()->table()->setCurrentCell(30, 1);
  window->imageView()->fitToWindow();
  QTest::qWait(50);
  const QImage shot = window->grab().toImage();
  ASSERT_FALSE(shot.isNull());
  EXPECT_GE(shot.width(), 1200);
  const auto file = seampilot::test::tempDir() / "main_window.png";
  ASSERT_TRUE(shot.save(qPath(file)));
  EXPECT_GT(std::filesystem::file_size(file), 10000u);
  const QByteArray extra = qgetenv("SEAMPILOT_SCREENSHOT_DIR");
  if (!extra.isEmpty()) {
    const QString dir = QString::fromLocal8Bit(extra);
    QDir().mkpath(dir);
    ASSERT_TRUE(shot.save(QDir(dir).filePath(QStringLiteral("main_window.png"))));
  }
}

// The user guide's pictures (docs/images/), taken step by step from the real window. Written
// under the test's folder, and into SEAMPILOT_SCREENSHOT_DIR when set.
TEST_F(Session, UserGuideScreenshots) {
  const QByteArray extra = qgetenv("SEAMPILOT_SCREENSHOT_DIR");
  QStringList written;
  auto save = [&](QWidget* widget, const QString& name) {
    QTest::qWait(30);
    const QImage shot = widget->grab().toImage();
    ASSERT_FALSE(shot.isNull()) << name.toStdString();
    const QString file = qPath(seampilot::test::tempDir() / name.toStdString());
    ASSERT_TRUE(shot.save(file)) << file.toStdString();
    written << file;
    if (!extra.isEmpty()) {
      QDir().mkpath(QString::fromLocal8Bit(extra));
      ASSERT_TRUE(shot.save(QDir(QString::fromLocal8Bit(extra)).filePath(name)));
    }
  };
  auto window = makeWindow();
  window->resize(1600, 1000);
  ASSERT_TRUE(window->openProject(qPath(samplesDir() / "sample.seampilot")));
  ASSERT_TRUE(test::waitIdle(*window));
  window->pipelineDock()->selectRow(0);
  save(window.get(), QStringLiteral("guide_1_project_opened.png"));
  window->pipelineDock()->selectRow(2);
  save(window->dock(QStringLiteral("pipelineDock")), QStringLiteral("guide_2_pipeline_dock.png"));
  window->pipelineDock()->selectRow(1);  // the smoothed grey image: a histogram worth reading
  window->dock(QStringLiteral("histogramDock"))->raise();
  save(window->dock(QStringLiteral("histogramDock")), QStringLiteral("guide_2_histogram.png"));
  window->dock(QStringLiteral("edgePickerDock"))->raise();
  window->pipelineDock()->selectRow(3);
  ASSERT_TRUE(window->pickSeed({110, 250}));
  ASSERT_TRUE(window->pickSeed({154, 300}));
  ASSERT_TRUE(window->pickSeed({181, 265}));
  // The cursor over a seam: the status bar shows the pixel, the magnifier its surroundings.
  ImageView* view = window->imageView();
  QTest::mouseMove(view->viewport(), view->viewportPointOf(QPointF(154, 300)));
  save(window.get(), QStringLiteral("guide_3_seams_picked.png"));
  save(window->dock(QStringLiteral("edgePickerDock")), QStringLiteral("guide_3_edge_picker.png"));
  ASSERT_TRUE(window->findCorrespondences());
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_TRUE(window->computeTrajectory());
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_EQ(window->results().size(), 3u);
  window->pathDock()->table()->setCurrentCell(150, 1);
  window->imageView()->fitToWindow();
  save(window.get(), QStringLiteral("guide_4_path_computed.png"));
  save(window->dock(QStringLiteral("pathDock")), QStringLiteral("guide_4_path_dock.png"));
  save(window->dock(QStringLiteral("path3dDock")), QStringLiteral("guide_5_3d_view.png"));
  window->dock(QStringLiteral("systemDock"))->raise();
  save(window->dock(QStringLiteral("systemDock")), QStringLiteral("guide_6_system.png"));
  window->dock(QStringLiteral("jogDock"))->raise();
  save(window->dock(QStringLiteral("jogDock")), QStringLiteral("guide_6_jog_pad.png"));
  for (const QString& file : written) {
    const QImage image(file);
    EXPECT_GT(image.width(), 100) << file.toStdString();
    EXPECT_GT(image.height(), 100) << file.toStdString();
  }
  EXPECT_EQ(written.size(), 10);
}

TEST_F(Session, ImageWithoutAProjectIsShownAndAnUnreadableFileIsAMessage) {
  auto window = makeWindow();
  EXPECT_TRUE(window->openImage(qPath(samplesDir() / "psvs/complex.png")));
  EXPECT_EQ(window->imageView()->image().size(), QSize(512, 512));
  EXPECT_FALSE(window->openImage(QStringLiteral("/nonexistent/image.png")));
  EXPECT_TRUE(window->lastError().contains(QStringLiteral("Cannot read")));
  EXPECT_FALSE(window->runPipeline());
}

// The technician reaches the calibration dialog from the Tools menu.
TEST_F(Session, ToolsMenuOpensTheCalibrationDialog) {
  auto window = makeWindow();
  QAction* calibrate = window->findChild<QAction*>(QStringLiteral("actionCalibrate"));
  ASSERT_NE(calibrate, nullptr);
  EXPECT_FALSE(calibrate->toolTip().isEmpty());
  calibrate->trigger();
  QApplication::processEvents();
  const auto dialogs = window->findChildren<CalibrationDialog*>();
  ASSERT_EQ(dialogs.size(), 1);
  EXPECT_TRUE(dialogs.front()->isVisible());
  dialogs.front()->close();
}

// Jogging the robot (here the in-process simulator) moves the flange drawn in the 3D view.
TEST_F(Session, TheRobotPoseIsShownInThe3dView) {
  auto window = makeWindow();
  RobotConnectionSpec spec;
  spec.kind = RobotConnectionSpec::Kind::kInProcessSimulator;
  spec.session.missed = {robot::MissedCycleKind::kZeroIncrement, 3};  // a loaded machine may miss a cycle
  window->robotPanel()->connectTo(spec);
  QElapsedTimer timer;
  timer.start();
  while (!window->robotPanel()->isConnected() && timer.elapsed() < 10000) QApplication::processEvents();
  ASSERT_TRUE(window->robotPanel()->isConnected()) << window->robotPanel()->statusText().toStdString();
  while (!window->path3dView()->robotPose() && timer.elapsed() < 10000) QApplication::processEvents();
  ASSERT_TRUE(window->path3dView()->robotPose());
  const Eigen::Vector3d before = window->path3dView()->robotPose()->translation();
  ASSERT_TRUE(window->robotPanel()->jog(robot::AlterFrame::kWorld, {5, 0, 0}, {0, 0, 0}));
  while (
      (window->robotPanel()->isBusy() || (window->path3dView()->robotPose()->translation() - before).norm() < 4.99) &&
      timer.elapsed() < 20000) {
    QApplication::processEvents();
  }
  EXPECT_NEAR((window->path3dView()->robotPose()->translation() - before).x(), 5.0, 1e-3);
  window->robotPanel()->disconnectRobot();
}

}  // namespace
}  // namespace seampilot::gui
