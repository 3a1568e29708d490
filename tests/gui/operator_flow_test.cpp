// The whole operator flow driven by clicks and key presses on the real window (offscreen):
// open the bundled sample project, run the pipeline, pick two seams by clicks in the image view,
// find the corresponding edges, compute the trajectory points, save the values; the table and
// the saved file must hold exactly what `seampilot-cli path` gives on the same inputs.
#include <QAbstractButton>
#include <QDockWidget>
#include <QListWidget>
#include <QProcess>
#include <QPushButton>
#include <QTableWidget>
#include <QThread>
#include <QTimer>
#include <QToolButton>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>

#include "gui_test_support.h"
#include "seampilot/core/project.h"
#include "seampilot/gui/capture_selector.h"
#include "seampilot/gui/edge_picker_dock.h"
#include "seampilot/gui/image_view.h"
#include "seampilot/gui/path_3d_view.h"
#include "seampilot/gui/path_dock.h"
#include "seampilot/gui/pipeline_dock.h"

namespace seampilot::gui {
namespace {

using test::qPath;
using test::samplesDir;

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs the real seampilot-cli binary.
int runCli(const QStringList& arguments, QString* output) {
  QProcess process;
  process.start(QStringLiteral(SEAMPILOT_CLI_PATH), arguments);
  if (!process.waitForFinished(120000)) return -1;
  *output = QString::fromLocal8Bit(process.readAllStandardOutput() + process.readAllStandardError());
  return process.exitCode();
}

// Clicks on image pixel (x, y) in the view at 2x zoom, centred on it, as an operator would.
void clickPixel(ImageView* view, QPointF pixel) {
  view->actualSize();
  view->zoomBy(2.0);
  view->centerOn(pixel);
  QTest::mouseClick(view->viewport(), Qt::LeftButton, Qt::NoModifier, view->viewportPointOf(pixel));
}

class OperatorFlow : public test::GuiTest {};

TEST_F(OperatorFlow, ClicksFromSampleToSavedPathMatchTheCli) {
  auto window = makeWindow();
  const auto sample = samplesDir() / "sample.seampilot";
  ASSERT_TRUE(window->openProject(qPath(sample)));
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_TRUE(window->job().pipelineComplete()) << window->lastError().toStdString();

  // Run the pipeline with its button (F5 does the same).
  QTest::mouseClick(window->pipelineDock()->runAllButton(), Qt::LeftButton);
  EXPECT_TRUE(window->isBusy() || window->job().pipelineComplete());
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_TRUE(window->job().pipelineComplete());
  EXPECT_EQ(window->pipelineDock()->selectedRow(), static_cast<int>(window->job().pipeline.steps.size()));

  // The seed tool (key S), then two clicks on seams in the image.
  window->imageView()->setFocus();
  QTest::keyClick(window.get(), Qt::Key_S);
  EXPECT_EQ(window->imageView()->tool(), PickTool::kSeed);
  clickPixel(window->imageView(), {110, 250});
  clickPixel(window->imageView(), {154, 300});
  ASSERT_EQ(window->job().seams().size(), 2u) << window->lastError().toStdString();
  EXPECT_EQ(window->edgePickerDock()->seamList()->count(), 2);

  // The Path dock's buttons.
  window->pathDock()->setOutputFile(qPath(seampilot::test::tempDir() / "gui_path.txt"));
  QTest::mouseClick(window->pathDock()->correspondButton(), Qt::LeftButton);
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_EQ(window->job().correspondences().size(), 2u) << window->lastError().toStdString();
  QTest::mouseClick(window->pathDock()->trajectoryButton(), Qt::LeftButton);
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_EQ(window->results().size(), 2u) << window->lastError().toStdString();
  QTest::mouseClick(window->pathDock()->saveButton(), Qt::LeftButton);
  ASSERT_TRUE(std::filesystem::exists(seampilot::test::tempDir() / "gui_path.txt"));

  // The same job through seampilot-cli.
  auto project = readProject(sample);
  ASSERT_TRUE(project);
  const auto pipeline_file = seampilot::test::tempDir() / "pipeline.yml";
  ASSERT_TRUE(project->pipeline.save(pipeline_file));
  const QStringList common = {QStringLiteral("path"),
                              QStringLiteral("--rig"),
                              qPath(project->files.rig),
                              QStringLiteral("--complex"),
                              qPath(project->files.complex),
                              QStringLiteral("--pipeline"),
                              qPath(pipeline_file),
                              QStringLiteral("--handeye"),
                              qPath(project->files.handeye),
                              QStringLiteral("--flange"),
                              qPath(project->files.flange),
                              QStringLiteral("--seam"),
                              QStringLiteral("110,250"),
                              QStringLiteral("--seam"),
                              QStringLiteral("154,300"),
                              QStringLiteral("--points"),
                              QString::number(project->parameters.points),
                              QStringLiteral("--max-seeds"),
                              QString::number(project->parameters.max_seeds),
                              QStringLiteral("--follow-ends"),
                              QString::number(project->parameters.follow_ends_px)};
  QString output;
  const auto cli_txt = seampilot::test::tempDir() / "cli_path.txt";
  ASSERT_EQ(runCli(common + QStringList{QStringLiteral("--out"), qPath(cli_txt)}, &output), 0) << output.toStdString();
  const std::string cli_text = readText(cli_txt);
  ASSERT_FALSE(cli_text.empty());
  EXPECT_EQ(readText(seampilot::test::tempDir() / "gui_path.txt"), cli_text);

  // Every table cell (full doubles in Qt::UserRole) equals the CLI's JSON values.
  const auto cli_json = seampilot::test::tempDir() / "cli_path.json";
  ASSERT_EQ(runCli(common + QStringList{QStringLiteral("--out"), qPath(cli_json), QStringLiteral("--format"),
                                        QStringLiteral("json")},
                   &output),
            0)
      << output.toStdString();
  const auto json = nlohmann::json::parse(readText(cli_json));
  EXPECT_EQ(json["frame"], "world");
  QTableWidget* table = window->pathDock()->table();
  int row = 0;
  for (const auto& seam : json["seams"]) {
    for (const auto& point : seam["points"]) {
      ASSERT_LT(row, table->rowCount());
      EXPECT_EQ(table->item(row, 0)->data(Qt::UserRole).toInt(), seam["id"].get<int>());
      const char* keys[] = {"x", "y", "z", "yaw", "pitch", "roll", "residual_px", "sigma_mm"};
      for (int column = 1; column < PathDock::kColumns; ++column) {
        EXPECT_EQ(table->item(row, column)->data(Qt::UserRole).toDouble(), point[keys[column - 1]].get<double>())
            << "row " << row << " column " << keys[column - 1];
      }
      ++row;
    }
  }
  EXPECT_EQ(row, table->rowCount());
  EXPECT_EQ(row, 2 * project->parameters.points);

  // Selecting a row highlights that point in the image and the 3D view.
  table->setCurrentCell(5, 1);
  const auto highlighted = window->imageView()->highlightedPixel();
  ASSERT_TRUE(highlighted.has_value());
  const cv::Point2d expected = window->results()[0].points[5].reference_pixel;
  EXPECT_NEAR(highlighted->x(), expected.x, 1e-9);
  EXPECT_NEAR(highlighted->y(), expected.y, 1e-9);
  ASSERT_TRUE(window->path3dView()->highlighted().has_value());
  EXPECT_EQ(*window->path3dView()->highlighted(), std::make_pair(window->results()[0].seam_id, 5));
}

TEST_F(OperatorFlow, TheTwoOneClickButtonsOfTheSeed) {
  auto window = makeWindow();
  ASSERT_TRUE(window->openProject(qPath(samplesDir() / "sample.seampilot")));
  ASSERT_TRUE(test::waitIdle(*window));
  // 1: process both views with the saved pipeline (Ctrl+Shift+1).
  QTest::keyClick(window.get(), Qt::Key_1, Qt::ControlModifier | Qt::ShiftModifier);
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_TRUE(window->job().pipelineComplete());
  clickPixel(window->imageView(), {181, 265});
  ASSERT_EQ(window->job().seams().size(), 1u) << window->lastError().toStdString();
  // 2: correspondence, trajectory points and save (Ctrl+Shift+2).
  const auto out = seampilot::test::tempDir() / "one_click.json";
  window->pathDock()->setOutputFile(qPath(out));
  QTest::keyClick(window.get(), Qt::Key_2, Qt::ControlModifier | Qt::ShiftModifier);
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_EQ(window->results().size(), 1u) << window->lastError().toStdString();
  ASSERT_TRUE(std::filesystem::exists(out));
  const auto json = nlohmann::json::parse(readText(out));
  EXPECT_EQ(json["seams"][0]["points"].size(), 100u);
}

TEST_F(OperatorFlow, LongWorkRunsOffTheGuiThreadAndCanBeCancelled) {
  auto window = makeWindow();
  ASSERT_TRUE(window->openProject(qPath(samplesDir() / "sample.seampilot")));
  ASSERT_TRUE(test::waitIdle(*window));
  // A pipeline long enough to be caught running: 300 median filters.
  Pipeline slow = window->job().pipeline;
  for (int i = 0; i < 300; ++i) {
    PipelineStep step;
    step.op = "median";
    step.params = {{"ksize", 9}};
    slow.steps.insert(slow.steps.begin(), step);
  }
  window->pipelineDock()->setPipeline(slow);
  Q_EMIT window->pipelineDock()->pipelineEdited(slow, QStringLiteral("slow pipeline"));
  ASSERT_EQ(window->job().pipeline.steps.size(), slow.steps.size());
  // No timing assertions (the machines are noisy): runPipeline() must return while the work is
  // still running, and the GUI thread's event loop must keep serving events meanwhile (a timer
  // posted after the start fires while the window is still busy).
  ASSERT_TRUE(window->runPipeline());
  EXPECT_TRUE(window->isBusy()) << "runPipeline() returned only after the work had finished";
  bool timer_fired_while_busy = false;
  QTimer::singleShot(0, [&] { timer_fired_while_busy = window->isBusy(); });
  QElapsedTimer running;
  running.start();
  while (running.elapsed() < 300 && !timer_fired_while_busy) {
    QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
    QThread::msleep(5);
  }
  EXPECT_TRUE(timer_fired_while_busy) << "the event loop did not run while the work was going on";
  EXPECT_TRUE(window->isBusy()) << "the work ended before it could be cancelled";
  window->cancelWork();
  ASSERT_TRUE(test::waitIdle(*window));
  EXPECT_TRUE(window->lastError().contains(QStringLiteral("cancelled"))) << window->lastError().toStdString();
}

TEST_F(OperatorFlow, MissingCameraIsAMessageNotACrash) {
  auto window = makeWindow();
  ASSERT_TRUE(window->openProject(qPath(samplesDir() / "sample.seampilot")));
  ASSERT_TRUE(test::waitIdle(*window));
  window->captureSelector()->setSource(CaptureSource::kPsvsCamera);
  QTest::mouseClick(window->captureSelector()->captureButton(), Qt::LeftButton);
  ASSERT_TRUE(test::waitIdle(*window));
  EXPECT_TRUE(window->lastError().contains(QStringLiteral("camera"))) << window->lastError().toStdString();
  EXPECT_TRUE(window->job().pipelineComplete());  // the loaded job is untouched
}

}  // namespace
}  // namespace seampilot::gui
