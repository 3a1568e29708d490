#include "seampilot/gui/main_window.h"

#include <QCloseEvent>
#include <QDateTime>
#include <QDir>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QFileDialog>
#include <QFileInfo>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QProgressBar>
#include <QPushButton>
#include <QScrollArea>
#include <QSettings>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTimer>
#include <QToolBar>
#include <QUndoStack>
#include <QUrl>
#include <QtConcurrent/QtConcurrent>
#include <opencv2/imgcodecs.hpp>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/image_file.h"
#include "seampilot/core/path_io.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/gui/calibration_dialog.h"
#include "seampilot/gui/capture_selector.h"
#include "seampilot/gui/edge_picker_dock.h"
#include "seampilot/gui/hand_eye_page.h"
#include "seampilot/gui/histogram_view.h"
#include "seampilot/gui/image_view.h"
#include "seampilot/gui/live_pilot_panel.h"
#include "seampilot/gui/log_view.h"
#include "seampilot/gui/magnifier.h"
#include "seampilot/gui/path_3d_view.h"
#include "seampilot/gui/path_dock.h"
#include "seampilot/gui/pipeline_dock.h"
#include "seampilot/gui/qt_utils.h"
#include "seampilot/gui/robot_panel.h"
#include "seampilot/gui/system_panel.h"
#include "ui_main_window.h"

// Resources of a static library must be registered by hand (outside any namespace).
static void initSeamPilotResources() {
  Q_INIT_RESOURCE(seampilot);
}

namespace seampilot::gui {
namespace {

QString qs(const std::string& text) {
  return QString::fromStdString(text);
}

std::filesystem::path fsPath(const QString& file) {
  return std::filesystem::path(file.toStdString());
}

QString pixelValue(const cv::Mat& image, QPoint pixel) {
  if (image.empty() || pixel.x() < 0 || pixel.y() < 0 || pixel.x() >= image.cols || pixel.y() >= image.rows) return {};
  if (image.type() == CV_8UC1) return QString::number(image.at<std::uint8_t>(pixel.y(), pixel.x()));
  if (image.type() == CV_8UC3) {
    const cv::Vec3b bgr = image.at<cv::Vec3b>(pixel.y(), pixel.x());
    return QStringLiteral("R %1 G %2 B %3").arg(bgr[2]).arg(bgr[1]).arg(bgr[0]);
  }
  return {};
}

bool samePsvs(const PsvsParameters& a, const PsvsParameters& b) {
  return a.image_width == b.image_width && a.image_height == b.image_height && a.a_u == b.a_u && a.a_v == b.a_v &&
         a.u_l0 == b.u_l0 && a.u_r0 == b.u_r0 && a.v_0 == b.v_0 && a.b == b.b && a.l == b.l && a.m == b.m;
}

constexpr int kDefaultAutosaveMs = 30000;
constexpr int kMaxRecent = 8;

// A project's session rebuilt on a worker: inputs, pipeline, then the seams (opening a
// project and restoring the recovery file both do this).
Status rebuildJobFromProject(const Project& loaded, SeamJob& job, const JobProgress& progress) {
  SeamJob fresh;
  if (Status status = loadProjectInputs(loaded, fresh); !status) return status;
  fresh.pipeline = loaded.pipeline;
  if (Status status = fresh.runPipeline(progress); !status) return status;
  if (Status status = restoreProjectSeams(loaded.seams, fresh); !status) return status;
  job = std::move(fresh);
  return Status::ok();
}

}  // namespace

struct MainWindow::WorkState {
  std::atomic<bool> cancel{false};
  std::atomic<std::size_t> done{0}, count{0};
  SeamJob job;
  Status status;
  QString what;
  std::function<void()> on_success;
  QElapsedTimer timer;
};

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent), ui_(std::make_unique<Ui::MainWindow>()) {
  initSeamPilotResources();
  ui_->setupUi(this);
  setWindowIcon(QIcon(QStringLiteral(":/icons/seampilot.svg")));
  undo_ = new QUndoStack(this);
  image_view_ = new ImageView(this);
  image_view_->setObjectName(QStringLiteral("imageView"));
  ui_->centralLayout->addWidget(image_view_);
  buildDocks();
  connectActions();

  cursor_label_ = new QLabel(this);
  cursor_label_->setToolTip(tr("The pixel under the cursor and its value"));
  cursor_label_->setMinimumWidth(200);
  progress_ = new QProgressBar(this);
  progress_->setMaximumWidth(180);
  progress_->setToolTip(tr("Progress of the work running in the background"));
  progress_->setVisible(false);
  cancel_ = new QPushButton(tr("Cancel"), this);
  cancel_->setToolTip(tr("Stop the work running in the background (Shift+Esc)"));
  cancel_->setVisible(false);
  connect(cancel_, &QPushButton::clicked, this, &MainWindow::cancelWork);
  statusBar()->addPermanentWidget(cursor_label_);
  statusBar()->addPermanentWidget(progress_);
  statusBar()->addPermanentWidget(cancel_);
  progress_timer_ = new QTimer(this);
  progress_timer_->setInterval(50);
  connect(progress_timer_, &QTimer::timeout, this, &MainWindow::updateProgress);
  autosave_timer_ = new QTimer(this);
  autosave_timer_->setInterval(kDefaultAutosaveMs);
  connect(autosave_timer_, &QTimer::timeout, this, [this] {
    if (modified_ && !autosaved_ && !isBusy()) autosaveNow();
  });
  autosave_timer_->start();

  recovery_file_ = QDir(QStandardPaths::writableLocation(QStandardPaths::AppLocalDataLocation))
                       .filePath(QStringLiteral("recovery.seampilot"));
  default_state_ = saveState();
  QSettings settings;
  restoreGeometry(settings.value(QStringLiteral("mainWindow/geometry")).toByteArray());
  restoreState(settings.value(QStringLiteral("mainWindow/state")).toByteArray());
  refreshRecentMenu();
  setAcceptDrops(true);
  pipeline_dock_->setPipeline(job_.pipeline);
  refreshTitle();
  statusBar()->showMessage(tr("Open a project (File ▸ Open project…) or drop an image or a .seampilot file here"));
}

MainWindow::~MainWindow() {
  // Work still running holds only its own copy of the job: cancel it and wait.
  if (work_) work_->cancel = true;
  if (watcher_) watcher_->waitForFinished();
  // The undo stack is a child, destroyed by ~QWidget after this destructor: it then emits
  // cleanChanged, whose slot would call into a MainWindow that no longer exists (UBSan).
  undo_->disconnect(this);
}

QDockWidget* MainWindow::addDock(const QString& title, const QString& name, QWidget* widget, Qt::DockWidgetArea area) {
  auto* dock = new QDockWidget(title, this);
  dock->setObjectName(name);
  dock->setWidget(widget);
  addDockWidget(area, dock);
  QAction* toggle = dock->toggleViewAction();
  toggle->setToolTip(tr("Show or hide the %1 dock").arg(title));
  ui_->menuView->addAction(toggle);
  return dock;
}

void MainWindow::buildDocks() {
  pipeline_dock_ = new PipelineDock(this);
  edge_picker_ = new EdgePickerDock(this);
  histogram_ = new HistogramView(this);
  path_dock_ = new PathDock(this);
  log_ = new LogView(this);
  path_3d_ = new Path3dView(this);
  path_3d_->setToolTip(tr("The path in 3D: drag to orbit, wheel to zoom, right drag to pan, double-click to fit"));
  system_panel_ = new SystemPanel(this);
  capture_ = new CaptureSelector(this);
  ui_->menuView->addSeparator();
  QDockWidget* pipeline =
      addDock(tr("Processing pipeline"), QStringLiteral("pipelineDock"), pipeline_dock_, Qt::LeftDockWidgetArea);
  QDockWidget* picker =
      addDock(tr("Edge picker"), QStringLiteral("edgePickerDock"), edge_picker_, Qt::LeftDockWidgetArea);
  QDockWidget* histogram =
      addDock(tr("Histogram"), QStringLiteral("histogramDock"), histogram_, Qt::LeftDockWidgetArea);
  QDockWidget* path = addDock(tr("Path"), QStringLiteral("pathDock"), path_dock_, Qt::RightDockWidgetArea);
  QDockWidget* view3d = addDock(tr("3D view"), QStringLiteral("path3dDock"), path_3d_, Qt::RightDockWidgetArea);
  // Tall panels scroll rather than force the window's minimum height.
  auto scrolled = [this](QWidget* widget) {
    auto* area = new QScrollArea(this);
    area->setWidget(widget);
    area->setWidgetResizable(true);
    area->setFrameShape(QFrame::NoFrame);
    return area;
  };
  QDockWidget* system =
      addDock(tr("System"), QStringLiteral("systemDock"), scrolled(system_panel_), Qt::RightDockWidgetArea);
  robot_panel_ = new RobotPanel(this);
  QDockWidget* jog_dock =
      addDock(tr("Jog pad"), QStringLiteral("jogDock"), scrolled(robot_panel_), Qt::RightDockWidgetArea);
  QDockWidget* log = addDock(tr("Log"), QStringLiteral("logDock"), log_, Qt::BottomDockWidgetArea);
  tabifyDockWidget(picker, histogram);
  picker->raise();
  tabifyDockWidget(view3d, system);
  tabifyDockWidget(system, jog_dock);
  tabifyDockWidget(jog_dock, addDock(tr("Live pilot"), QStringLiteral("livePilotDock"),
                                     new LivePilotPanel(system_panel_, this), Qt::RightDockWidgetArea));
  view3d->raise();
  resizeDocks({path, view3d}, {420, 380}, Qt::Vertical);
  resizeDocks({pipeline, picker}, {330, 470}, Qt::Vertical);
  resizeDocks({log}, {110}, Qt::Vertical);
  auto* capture_bar = new QToolBar(tr("Capture"), this);
  capture_bar->setObjectName(QStringLiteral("captureToolBar"));
  capture_bar->addWidget(capture_);
  addToolBar(Qt::TopToolBarArea, capture_bar);
  ui_->workflowToolBar->setObjectName(QStringLiteral("workflowToolBar"));
  ui_->workflowToolBar->setToolButtonStyle(Qt::ToolButtonTextOnly);
}

void MainWindow::connectActions() {
  QAction* undo = undo_->createUndoAction(this, tr("&Undo"));
  undo->setShortcut(QKeySequence::Undo);
  undo->setObjectName(QStringLiteral("actionUndo"));
  undo->setToolTip(tr("Undo the last seam or pipeline edit (Ctrl+Z)"));
  QAction* redo = undo_->createRedoAction(this, tr("&Redo"));
  // Both usual redo keys, whatever the platform theme maps QKeySequence::Redo to.
  redo->setShortcuts({QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_Z), QKeySequence(Qt::CTRL | Qt::Key_Y)});
  redo->setObjectName(QStringLiteral("actionRedo"));
  redo->setToolTip(tr("Redo the edit undone last (Ctrl+Shift+Z)"));
  ui_->menuEdit->insertAction(ui_->actionClearSeams, undo);
  ui_->menuEdit->insertAction(ui_->actionClearSeams, redo);
  ui_->menuEdit->insertSeparator(ui_->actionClearSeams);
  addAction(undo);
  addAction(redo);

  connect(ui_->actionOpenProject, &QAction::triggered, this, [this] {
    const QString file = QFileDialog::getOpenFileName(this, tr("Open project"), QFileInfo(project_file_).path(),
                                                      tr("SeamPilot project (*.seampilot)"));
    if (!file.isEmpty()) openProject(file);
  });
  auto save_as = [this] {
    const QString file =
        QFileDialog::getSaveFileName(this, tr("Save project"), project_file_, tr("SeamPilot project (*.seampilot)"));
    if (!file.isEmpty())
      saveProject(file.endsWith(QStringLiteral(".seampilot")) ? file : file + QStringLiteral(".seampilot"));
  };
  connect(ui_->actionSaveProject, &QAction::triggered, this, [this, save_as] {
    if (project_file_.isEmpty())
      save_as();
    else
      saveProject(project_file_);
  });
  connect(ui_->actionSaveProjectAs, &QAction::triggered, this, save_as);
  connect(ui_->actionOpenImage, &QAction::triggered, this, [this] {
    const QString file = QFileDialog::getOpenFileName(this, tr("Open image"), QString(),
                                                      tr("Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff)"));
    if (!file.isEmpty()) openImage(file);
  });
  connect(ui_->actionSaveImage, &QAction::triggered, this, [this] {
    const QString file = QFileDialog::getSaveFileName(this, tr("Save image"), QString(), tr("PNG image (*.png)"));
    if (!file.isEmpty()) saveImage(file);
  });
  connect(ui_->actionQuit, &QAction::triggered, this, &QWidget::close);
  connect(ui_->actionClearSeams, &QAction::triggered, this, &MainWindow::clearSeams);
  connect(ui_->actionFit, &QAction::triggered, image_view_, &ImageView::fitToWindow);
  connect(ui_->actionActualSize, &QAction::triggered, image_view_, &ImageView::actualSize);
  connect(ui_->actionZoomIn, &QAction::triggered, this, [this] { image_view_->zoomBy(1.25); });
  connect(ui_->actionZoomOut, &QAction::triggered, this, [this] { image_view_->zoomBy(0.8); });
  connect(ui_->actionResetLayout, &QAction::triggered, this, [this] { restoreState(default_state_); });
  connect(ui_->actionRunAll, &QAction::triggered, this, &MainWindow::runPipeline);
  connect(ui_->actionRunStep, &QAction::triggered, this,
          [this] { runPipelineStep(std::max(0, pipeline_dock_->selectedRow() - 1)); });
  connect(ui_->actionCorrespond, &QAction::triggered, this, &MainWindow::findCorrespondences);
  connect(ui_->actionTrajectory, &QAction::triggered, this, &MainWindow::computeTrajectory);
  connect(ui_->actionSaveValues, &QAction::triggered, this, &MainWindow::saveValues);
  connect(ui_->actionProcessViews, &QAction::triggered, this, &MainWindow::processBothViews);
  connect(ui_->actionPathAndSave, &QAction::triggered, this, &MainWindow::pathAndSave);
  connect(ui_->actionCancel, &QAction::triggered, this, &MainWindow::cancelWork);
  connect(ui_->actionAbout, &QAction::triggered, this, [this] {
    QMessageBox::about(this, tr("About SeamPilot"),
                       tr("SeamPilot %1: from stereo or PSVS images of weld seams to PUMA 761 robot paths.")
                           .arg(QStringLiteral("0.1.0")));
  });

  // Tools: the technician's calibration (the dialog works on its own thread and files).
  QMenu* tools = new QMenu(tr("&Tools"), this);
  tools->setObjectName(QStringLiteral("menuTools"));
  menuBar()->insertMenu(ui_->menuHelp->menuAction(), tools);
  QAction* calibrate = tools->addAction(tr("&Calibrate cameras..."));
  calibrate->setObjectName(QStringLiteral("actionCalibrate"));
  calibrate->setToolTip(tr("Camera intrinsics or a stereo rig from chessboard images, with per-view errors"));
  connect(calibrate, &QAction::triggered, this, [this] {
    auto* dialog = new CalibrationDialog(this);
    dialog->setAttribute(Qt::WA_DeleteOnClose);
    // Hand-eye samples collected in the dialog: the Jog pad's last pose, the selector's camera.
    const CaptureSource source = capture_->source();
    if (source == CaptureSource::kTwoCameras || source == CaptureSource::kPsvsCamera ||
        source == CaptureSource::kMovedCamera) {
      dialog->handEyePage()->setSampleSources(
          [this]() -> std::optional<Isometry3> {
            return robot_panel_->isConnected() ? robot_panel_->currentPose() : std::nullopt;
          },
          // Called off the GUI thread: the device is read here, when the dialog opens.
          [device = capture_->firstDevice()]() -> cv::Mat {
            auto frame = captureFrame(device);
            return frame ? *frame : cv::Mat();
          });
    }
    dialog->show();
  });

  // Image view and picking.
  connect(image_view_, &ImageView::seedClicked, this, &MainWindow::pickSeed);
  connect(image_view_, &ImageView::areaSelected, this, &MainWindow::pickArea);
  connect(image_view_, &ImageView::lineDrawn, this, &MainWindow::drawLine);
  connect(image_view_, &ImageView::polylineDrawn, this, &MainWindow::drawPolyline);
  connect(image_view_, &ImageView::arcDrawn, this, &MainWindow::drawArc);
  connect(image_view_, &ImageView::eraseSelected, this, &MainWindow::eraseArea);
  connect(image_view_, &ImageView::cursorMoved, this, &MainWindow::onCursor);
  connect(image_view_, &ImageView::filesDropped, this, &MainWindow::openFiles);
  connect(edge_picker_, &EdgePickerDock::toolChanged, image_view_, &ImageView::setTool);
  connect(edge_picker_, &EdgePickerDock::removeRequested, this, &MainWindow::removeSeam);
  connect(edge_picker_, &EdgePickerDock::recolorRequested, this, &MainWindow::recolorSeam);
  connect(edge_picker_, &EdgePickerDock::clearRequested, this, &MainWindow::clearSeams);

  // Pipeline dock.
  connect(pipeline_dock_, &PipelineDock::pipelineEdited, this, [this](const Pipeline& after, const QString& text) {
    if (isBusy()) {
      report(tr("%1: wait for the running work to end").arg(text));
      pipeline_dock_->setPipeline(job_.pipeline);
      return;
    }
    undo_->push(new PipelineEditCommand(text, job_.pipeline, after, [this](const Pipeline& p) { applyPipeline(p); }));
  });
  connect(pipeline_dock_, &PipelineDock::rowSelected, this, [this](int) { showCurrentImage(); });
  connect(pipeline_dock_, &PipelineDock::runStepRequested, this, &MainWindow::runPipelineStep);
  connect(pipeline_dock_, &PipelineDock::runAllRequested, this, &MainWindow::runPipeline);
  connect(pipeline_dock_, &PipelineDock::loadRequested, this, [this] {
    const QString file =
        QFileDialog::getOpenFileName(this, tr("Load pipeline"), QString(), tr("Pipeline (*.yml *.yaml)"));
    if (!file.isEmpty()) loadPipelineFile(file);
  });
  connect(pipeline_dock_, &PipelineDock::saveRequested, this, [this] {
    const QString file = QFileDialog::getSaveFileName(this, tr("Save pipeline"), QStringLiteral("pipeline.yml"),
                                                      tr("Pipeline (*.yml *.yaml)"));
    if (!file.isEmpty()) savePipelineFile(file);
  });

  // Path dock and the 3D view.
  connect(path_dock_, &PathDock::correspondRequested, this, &MainWindow::findCorrespondences);
  connect(path_dock_, &PathDock::trajectoryRequested, this, &MainWindow::computeTrajectory);
  connect(path_dock_, &PathDock::saveRequested, this, &MainWindow::saveValues);
  connect(path_dock_, &PathDock::pointSelected, this, &MainWindow::onPointSelected);
  connect(path_dock_, &PathDock::parametersChanged, this, [this] { setModified(true); });
  connect(path_3d_, &Path3dView::pointClicked, this, [this](int seam_id, int index) {
    path_dock_->selectPoint(seam_id, index);
    onPointSelected(seam_id, index);
  });
  connect(system_panel_, &SystemPanel::rigChanged, this, &MainWindow::onRigChanged);
  // The robot's current flange pose is the W_T_F of the next capture.
  connect(robot_panel_, &RobotPanel::poseChanged, system_panel_, &SystemPanel::setWorldFromFlange);
  // The flange in the 3D view, where it means something: with no path, or world-frame paths
  // (camera-frame paths have no robot in their space).
  connect(robot_panel_, &RobotPanel::poseChanged, this, [this](const Isometry3& world_from_flange) {
    const bool world = results_.empty() || results_.front().frame == "world";
    if (world) {
      path_3d_->setRobotPose(world_from_flange);
    } else {
      path_3d_->clearRobotPose();
    }
  });
  connect(capture_, &CaptureSelector::captureRequested, this, &MainWindow::onCapture);
  connect(undo_, &QUndoStack::cleanChanged, this, [this](bool) { refreshTitle(); });
}

// ---- background work ----

bool MainWindow::isBusy() const {
  return work_ != nullptr;
}

bool MainWindow::startWork(const QString& what, Work work, std::function<void()> on_success) {
  if (isBusy()) {
    report(tr("%1: busy with %2; wait for it or cancel it").arg(what, work_->what));
    return false;
  }
  auto state = std::make_shared<WorkState>();
  state->job = job_;
  state->what = what;
  state->on_success = std::move(on_success);
  state->timer.start();
  work_ = state;
  setBusy(true);
  log_->add(LogView::Level::kInfo, tr("%1…").arg(what));
  if (watcher_) watcher_.release()->deleteLater();
  watcher_ = std::make_unique<QFutureWatcher<void>>();
  connect(watcher_.get(), &QFutureWatcher<void>::finished, this, &MainWindow::onWorkDone);
  watcher_->setFuture(QtConcurrent::run([state, work = std::move(work)] {
    JobProgress progress;
    progress.cancel = &state->cancel;
    progress.progress = [raw = state.get()](std::size_t done, std::size_t count) {
      raw->done = done;
      raw->count = count;
    };
    try {
      state->status = work(state->job, progress);
    } catch (const std::exception& e) {
      state->status = Status::error(std::string("internal error: ") + e.what());
    }
  }));
  progress_timer_->start();
  return true;
}

void MainWindow::onWorkDone() {
  const std::shared_ptr<WorkState> state = work_;
  if (!state) return;
  work_.reset();
  progress_timer_->stop();
  setBusy(false);
  const qint64 ms = state->timer.elapsed();
  if (!state->status) {
    report(tr("%1: %2").arg(state->what, qs(state->status.message())));
    Q_EMIT workFinished(false, state->what);
    return;
  }
  job_ = std::move(state->job);
  log_->add(LogView::Level::kInfo, tr("%1: done in %2 ms").arg(state->what).arg(ms));
  statusBar()->showMessage(tr("%1: done in %2 ms").arg(state->what).arg(ms), 5000);
  if (state->on_success) state->on_success();
  Q_EMIT workFinished(true, state->what);
}

void MainWindow::updateProgress() {
  if (!work_) return;
  const std::size_t count = work_->count;
  progress_->setMaximum(count == 0 ? 0 : static_cast<int>(count));  // 0: busy indicator
  progress_->setValue(static_cast<int>(work_->done));
}

void MainWindow::setBusy(bool busy) {
  progress_->setVisible(busy);
  progress_->setRange(0, 0);
  cancel_->setVisible(busy);
  pipeline_dock_->setBusy(busy);
  path_dock_->setBusy(busy);
  for (QAction* action : {ui_->actionRunAll, ui_->actionRunStep, ui_->actionCorrespond, ui_->actionTrajectory,
                          ui_->actionProcessViews, ui_->actionPathAndSave, ui_->actionOpenProject})
    action->setEnabled(!busy);
  if (QAction* undo = action(QStringLiteral("actionUndo"))) undo->setEnabled(!busy && undo_->canUndo());
  if (QAction* redo = action(QStringLiteral("actionRedo"))) redo->setEnabled(!busy && undo_->canRedo());
  ui_->actionCancel->setEnabled(busy);
}

void MainWindow::cancelWork() {
  if (!work_) return;
  work_->cancel = true;
  log_->add(LogView::Level::kWarning, tr("%1: cancelling").arg(work_->what));
}

// ---- workflow ----

bool MainWindow::runPipeline() {
  if (!job_.hasInputs()) {
    report(tr("Run pipeline: open a project or capture images first"));
    return false;
  }
  return startWork(
      tr("Pipeline (%1 steps)").arg(job_.pipeline.steps.size()),
      [](SeamJob& job, const JobProgress& progress) { return job.runPipeline(progress); },
      [this] {
        results_.clear();
        pipeline_dock_->setOutputsAvailable(static_cast<int>(job_.outputs().reference.size()));
        pipeline_dock_->selectRow(static_cast<int>(job_.pipeline.steps.size()));
        showCurrentImage();
        refreshSeams();
        refreshResults();
        setModified(true);
      });
}

bool MainWindow::runPipelineStep(int step_index) {
  if (!job_.hasInputs()) {
    report(tr("Run step: open a project or capture images first"));
    return false;
  }
  if (step_index < 0 || step_index >= static_cast<int>(job_.pipeline.steps.size())) return false;
  const int available = static_cast<int>(job_.outputs().reference.size());
  if (step_index + 1 > std::max(available, 1)) {
    report(tr("Run step %1: run the steps before it first").arg(step_index + 1));
    return false;
  }
  const auto index = static_cast<std::size_t>(step_index);
  return startWork(
      tr("Pipeline step %1 (%2)").arg(step_index + 1).arg(qs(job_.pipeline.steps[index].op)),
      [index](SeamJob& job, const JobProgress& progress) { return job.runPipelineStep(index, progress); },
      [this, step_index] {
        results_.clear();
        pipeline_dock_->setOutputsAvailable(static_cast<int>(job_.outputs().reference.size()));
        pipeline_dock_->selectRow(step_index + 1);
        showCurrentImage();
        refreshResults();
      });
}

bool MainWindow::findCorrespondences() {
  if (!job_.pipelineComplete()) {
    report(tr("Corresponding edges: run the whole pipeline first"));
    return false;
  }
  if (job_.seams().empty()) {
    report(tr("Corresponding edges: pick at least one seam first"));
    return false;
  }
  const PathParameters parameters = path_dock_->parameters();
  return startWork(
      tr("Corresponding edges (%1 seams)").arg(job_.seams().size()),
      [parameters](SeamJob& job, const JobProgress& progress) { return job.correspond(parameters, progress); },
      [this] {
        results_.clear();
        refreshSeams();
        refreshResults();
        for (std::size_t i = 0; i < job_.correspondences().size(); ++i) {
          const SeamCorrespondence& c = job_.correspondences()[i];
          log_->add(LogView::Level::kInfo, tr("seam %1: %2 matched points, %3 seeds, offset %4 px, %5 dropped")
                                               .arg(job_.correspondenceSeamIds()[i])
                                               .arg(c.pointCount())
                                               .arg(c.seed_count)
                                               .arg(c.seed_offset, 0, 'f', 1)
                                               .arg(c.dropped_points));
        }
      });
}

bool MainWindow::computeTrajectory() {
  if (job_.correspondences().empty()) {
    report(tr("Trajectory points: find the corresponding edges first"));
    return false;
  }
  const PathParameters parameters = path_dock_->parameters();
  return startWork(
      tr("Trajectory points (%1 per seam)").arg(parameters.points),
      [parameters](SeamJob& job, const JobProgress&) { return job.computePaths(parameters); },
      [this] {
        results_ = job_.paths();
        for (const SeamPath& path : results_) {
          log_->add(LogView::Level::kInfo, tr("seam %1: %2 points, %3 mm, frame %4")
                                               .arg(path.seam_id)
                                               .arg(path.points.size())
                                               .arg(path.length_mm, 0, 'f', 2)
                                               .arg(qs(path.frame)));
        }
        refreshResults();
        setModified(true);
      });
}

bool MainWindow::saveValues() {
  if (results_.empty()) {
    report(tr("Save values: compute the trajectory points first"));
    return false;
  }
  QString file = path_dock_->outputFile();
  if (file.isEmpty()) {
    report(tr("Save values: choose the values file in the Path dock"));
    return false;
  }
  const QString suffix = QFileInfo(file).suffix().toLower();
  auto format = pathFormatFromString(suffix.isEmpty() ? std::string("txt") : suffix.toStdString());
  if (!format) {
    report(tr("Save values: %1").arg(qs(format.message())));
    return false;
  }
  QDir().mkpath(QFileInfo(file).absolutePath());
  if (Status status = writePathFile(fsPath(file), results_, *format); !status) {
    report(tr("Save values: %1").arg(qs(status.message())));
    return false;
  }
  std::size_t points = 0;
  for (const SeamPath& path : results_) points += path.points.size();
  info(tr("Saved %1 points of %2 seams to %3").arg(points).arg(results_.size()).arg(file));
  return true;
}

bool MainWindow::processBothViews() {
  return runPipeline();
}

bool MainWindow::pathAndSave() {
  if (!job_.pipelineComplete() || job_.seams().empty()) {
    report(tr("Path and save: process both views and pick the seams first"));
    return false;
  }
  const PathParameters parameters = path_dock_->parameters();
  return startWork(
      tr("Path and save"),
      [parameters](SeamJob& job, const JobProgress& progress) {
        if (Status status = job.correspond(parameters, progress); !status) return status;
        return job.computePaths(parameters);
      },
      [this] {
        results_ = job_.paths();
        refreshSeams();
        refreshResults();
        setModified(true);
        saveValues();
      });
}

// ---- seams ----

SeamState MainWindow::seamState() const {
  return {job_.seams().snapshot(), picks_};
}

void MainWindow::applySeamState(const SeamState& state) {
  job_.seams().restore(state.seams);
  picks_ = state.picks;
  job_.clearResults();
  results_.clear();
  refreshSeams();
  refreshResults();
  setModified(true);
}

bool MainWindow::editSeams(const QString& text, const std::function<Status(SeamSet&)>& edit,
                           std::optional<SeamPick> pick) {
  if (isBusy()) {
    report(tr("%1: wait for the running work to end").arg(text));
    return false;
  }
  if (!job_.hasInputs()) {
    report(tr("%1: open a project or capture images first").arg(text));
    return false;
  }
  const SeamState before = seamState();
  const std::size_t count_before = job_.seams().size();
  if (Status status = edit(job_.seams()); !status) {
    report(tr("%1: %2").arg(text, qs(status.message())));
    return false;
  }
  if (job_.seams().snapshot() == before.seams) return true;  // nothing changed (erase of nothing)
  if (pick && job_.seams().size() > count_before) picks_[job_.seams().seams().back().id] = *pick;
  undo_->push(new SeamEditCommand(text, before, seamState(), [this](const SeamState& s) { applySeamState(s); }));
  job_.clearResults();
  results_.clear();
  refreshSeams();
  refreshResults();
  setModified(true);
  log_->add(LogView::Level::kInfo, text);
  return true;
}

bool MainWindow::pickSeed(QPoint pixel) {
  if (!job_.pipelineComplete()) {
    report(tr("Seed at (%1, %2): run the pipeline first").arg(pixel.x()).arg(pixel.y()));
    return false;
  }
  SeamPick pick;
  pick.kind = SeamPick::Kind::kSeed;
  pick.point = {static_cast<double>(pixel.x()), static_cast<double>(pixel.y())};
  pick.click_radius = edge_picker_->clickRadius();
  const cv::Mat edges = job_.outputs().reference_edges;
  // The view shows reference-view pixels: no input-to-view mapping here.
  return editSeams(
      tr("Seed seam at (%1, %2)").arg(pixel.x()).arg(pixel.y()),
      [&](SeamSet& seams) { return seams.addBySeed(edges, cv::Point(pixel.x(), pixel.y()), pick.click_radius); },
      job_.inputs().psvs() ? std::optional<SeamPick>(pick) : std::nullopt);
}

bool MainWindow::pickArea(const QRect& area) {
  if (!job_.pipelineComplete()) {
    report(tr("Area: run the pipeline first"));
    return false;
  }
  const cv::Mat edges = job_.outputs().reference_edges;
  const cv::Rect rect =
      cv::Rect(area.x(), area.y(), area.width() + 1, area.height() + 1) & cv::Rect(0, 0, edges.cols, edges.rows);
  SeamPick pick;
  pick.kind = SeamPick::Kind::kArea;
  pick.point = {static_cast<double>(rect.x), static_cast<double>(rect.y)};
  pick.size = {static_cast<double>(rect.width), static_cast<double>(rect.height)};
  return editSeams(
      tr("Area seam %1x%2 at (%3, %4)").arg(rect.width).arg(rect.height).arg(rect.x).arg(rect.y),
      [&](SeamSet& seams) { return seams.addByArea(edges, rect); },
      job_.inputs().psvs() ? std::optional<SeamPick>(pick) : std::nullopt);
}

bool MainWindow::drawLine(QPoint from, QPoint to) {
  SeamPick pick;
  pick.kind = SeamPick::Kind::kLine;
  pick.point = {static_cast<double>(from.x()), static_cast<double>(from.y())};
  pick.end = {static_cast<double>(to.x()), static_cast<double>(to.y())};
  return editSeams(
      tr("Line seam from (%1, %2) to (%3, %4)").arg(from.x()).arg(from.y()).arg(to.x()).arg(to.y()),
      [&](SeamSet& seams) { return seams.addLine(cv::Point(from.x(), from.y()), cv::Point(to.x(), to.y())); },
      job_.hasInputs() && job_.inputs().psvs() ? std::optional<SeamPick>(pick) : std::nullopt);
}

bool MainWindow::drawPolyline(const QVector<QPoint>& points) {
  std::vector<cv::Point> vertices;
  for (const QPoint& p : points) vertices.emplace_back(p.x(), p.y());
  return editSeams(tr("Polyline seam (%1 points)").arg(points.size()),
                   [&](SeamSet& seams) { return seams.addPolyline(vertices); });
}

bool MainWindow::drawArc(QPoint start, QPoint through, QPoint end) {
  SeamPick pick;
  pick.kind = SeamPick::Kind::kArc;
  pick.point = {static_cast<double>(start.x()), static_cast<double>(start.y())};
  pick.through = {static_cast<double>(through.x()), static_cast<double>(through.y())};
  pick.end = {static_cast<double>(end.x()), static_cast<double>(end.y())};
  return editSeams(
      tr("Arc seam from (%1, %2) through (%3, %4) to (%5, %6)")
          .arg(start.x())
          .arg(start.y())
          .arg(through.x())
          .arg(through.y())
          .arg(end.x())
          .arg(end.y()),
      [&](SeamSet& seams) {
        return seams.addArcThrough(cv::Point(start.x(), start.y()), cv::Point(through.x(), through.y()),
                                   cv::Point(end.x(), end.y()));
      },
      job_.hasInputs() && job_.inputs().psvs() ? std::optional<SeamPick>(pick) : std::nullopt);
}

bool MainWindow::eraseArea(const QRect& area) {
  return editSeams(
      tr("Erase %1x%2 at (%3, %4)").arg(area.width() + 1).arg(area.height() + 1).arg(area.x()).arg(area.y()),
      [&](SeamSet& seams) { return seams.erase(cv::Rect(area.x(), area.y(), area.width() + 1, area.height() + 1)); });
}

bool MainWindow::removeSeam(int seam_id) {
  const bool ok = editSeams(tr("Remove seam %1").arg(seam_id), [&](SeamSet& seams) { return seams.remove(seam_id); });
  if (ok) picks_.erase(seam_id);
  return ok;
}

bool MainWindow::recolorSeam(int seam_id, const QColor& colour) {
  return editSeams(tr("Recolour seam %1").arg(seam_id), [&](SeamSet& seams) {
    return seams.recolor(seam_id, cv::Scalar(colour.blue(), colour.green(), colour.red()));
  });
}

bool MainWindow::clearSeams() {
  if (job_.seams().empty()) return true;
  const bool ok = editSeams(tr("Clear seams"), [](SeamSet& seams) { return seams.clear(); });
  if (ok) picks_.clear();
  return ok;
}

// ---- pipeline ----

void MainWindow::applyPipeline(const Pipeline& pipeline) {
  // Outputs from the first changed step on no longer match: keep those before it.
  std::size_t first_changed = 0;
  while (first_changed < pipeline.steps.size() && first_changed < job_.pipeline.steps.size() &&
         pipeline.steps[first_changed] == job_.pipeline.steps[first_changed])
    ++first_changed;
  job_.pipeline = pipeline;
  job_.keepOutputsBefore(first_changed);
  results_.clear();
  pipeline_dock_->setPipeline(pipeline);
  pipeline_dock_->setOutputsAvailable(static_cast<int>(job_.outputs().reference.size()));
  showCurrentImage();
  refreshSeams();
  refreshResults();
  setModified(true);
  if (pipeline_dock_->autoRun() && job_.hasInputs() && !isBusy()) runPipeline();
}

bool MainWindow::loadPipelineFile(const QString& file) {
  auto pipeline = Pipeline::load(fsPath(file));
  if (!pipeline) {
    report(qs(pipeline.message()));
    return false;
  }
  undo_->push(new PipelineEditCommand(tr("Load %1").arg(QFileInfo(file).fileName()), job_.pipeline, *pipeline,
                                      [this](const Pipeline& p) { applyPipeline(p); }));
  info(tr("Pipeline %1: %2 steps").arg(file).arg(pipeline->steps.size()));
  return true;
}

bool MainWindow::savePipelineFile(const QString& file) {
  if (Status status = job_.pipeline.save(fsPath(file)); !status) {
    report(qs(status.message()));
    return false;
  }
  info(tr("Pipeline saved to %1").arg(file));
  return true;
}

// ---- display ----

void MainWindow::showCurrentImage() {
  cv::Mat shown;
  const int row = pipeline_dock_->selectedRow();
  const auto& outputs = job_.outputs().reference;
  if (row >= 0 && row < static_cast<int>(outputs.size()))
    shown = outputs[static_cast<std::size_t>(row)];
  else if (job_.hasInputs())
    shown = job_.inputs().reference_image;
  if (shown.empty()) return;
  // The other view of a two-camera pair (a PSVS has one image), at the same step.
  cv::Mat other;
  if (job_.hasInputs() && !job_.inputs().psvs()) {
    const auto& others = job_.outputs().other;
    other = row >= 0 && row < static_cast<int>(others.size()) ? others[static_cast<std::size_t>(row)]
                                                              : job_.inputs().other_image;
  }
  image_view_->setOtherImage(other.empty() ? QImage() : qImageFromMat(other));
  image_view_->setImage(qImageFromMat(shown));
  histogram_->setImage(shown);
}

void MainWindow::refreshSeams() {
  std::vector<std::vector<cv::Point>> other;
  const auto& ids = job_.correspondenceSeamIds();
  for (const Seam& seam : job_.seams().seams()) {
    const auto it = std::find(ids.begin(), ids.end(), seam.id);
    other.push_back(it == ids.end() ? std::vector<cv::Point>()
                                    : job_.correspondences()[static_cast<std::size_t>(it - ids.begin())].other_pixels);
  }
  image_view_->setSeams(job_.seams(), other);
  edge_picker_->setSeams(job_.seams());
}

void MainWindow::refreshResults() {
  path_dock_->setPaths(results_);
  image_view_->setPaths(results_);
  path_3d_->setPaths(results_);
  robot_panel_->setPaths(results_);
}

void MainWindow::onPointSelected(int seam_id, int point_index) {
  image_view_->highlight(seam_id, point_index);
  path_3d_->highlight(seam_id, point_index);
}

void MainWindow::onCursor(QPoint pixel, bool inside) {
  if (!inside) {
    cursor_label_->clear();
    edge_picker_->magnifier()->setNeighbourhood({});
    return;
  }
  cv::Mat shown;
  const int row = pipeline_dock_->selectedRow();
  const auto& outputs = job_.outputs().reference;
  if (row >= 0 && row < static_cast<int>(outputs.size()))
    shown = outputs[static_cast<std::size_t>(row)];
  else if (job_.hasInputs())
    shown = job_.inputs().reference_image;
  QString value = pixelValue(shown, pixel);
  if (value.isEmpty() && !image_view_->image().isNull())
    value = QString::number(qGray(image_view_->image().pixel(pixel)));
  cursor_label_->setText(tr("x %1  y %2  value %3").arg(pixel.x()).arg(pixel.y()).arg(value));
  edge_picker_->magnifier()->setNeighbourhood(image_view_->neighbourhood(pixel, 10));
}

void MainWindow::refreshTitle() {
  const QString name = project_file_.isEmpty() ? tr("untitled") : QFileInfo(project_file_).fileName();
  setWindowTitle(tr("%1%2 — SeamPilot").arg(name, modified_ ? QStringLiteral(" *") : QString()));
}

void MainWindow::setModified(bool modified) {
  modified_ = modified;
  if (modified) autosaved_ = false;
  refreshTitle();
}

void MainWindow::report(const QString& message) {
  last_error_ = message;
  log_->add(LogView::Level::kError, message);
  statusBar()->showMessage(message, 10000);
  // Non-modal: the GUI (and a test driving it) keeps running.
  auto* box = new QMessageBox(QMessageBox::Warning, tr("SeamPilot"), message, QMessageBox::Ok, this);
  box->setObjectName(QStringLiteral("errorBox"));
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->setModal(false);
  box->show();
}

void MainWindow::info(const QString& message) {
  log_->add(LogView::Level::kInfo, message);
  statusBar()->showMessage(message, 8000);
}

QAction* MainWindow::action(const QString& object_name) const {
  return findChild<QAction*>(object_name);
}

QDockWidget* MainWindow::dock(const QString& object_name) const {
  return findChild<QDockWidget*>(object_name);
}

// ---- files ----

bool MainWindow::openImage(const QString& path) {
  auto image = readImageFile(path.toStdString());
  auto prepared = image ? Pipeline::prepareInput(*image) : Result<cv::Mat>(image.status());
  if (!prepared) {
    last_error_ = tr("Cannot read %1 as an image: %2").arg(path, QString::fromStdString(prepared.message()));
    statusBar()->showMessage(last_error_);
    log_->add(LogView::Level::kError, last_error_);
    return false;
  }
  addRecent(path);
  if (!has_project_) {
    // No rig: only shown.
    image_view_->setImage(qImageFromMat(*prepared));
    histogram_->setImage(*prepared);
    statusBar()->showMessage(
        tr("%1: %2 x %3 (no rig: open a project to work on it)").arg(path).arg(prepared->cols).arg(prepared->rows));
    return true;
  }
  if (moved_capture_) {
    report(tr("%1: a moved-camera pair is replaced by capturing it again (Capture view 1)").arg(path));
    return false;
  }
  Project project = currentProject();
  if (project.files.mode == CaptureMode::kPsvs)
    project.files.complex = fsPath(path);
  else
    project.files.left = fsPath(path);
  project.seams.clear();
  project.results.clear();
  statusBar()->showMessage(tr("%1: %2 x %3").arg(path).arg(prepared->cols).arg(prepared->rows));
  return startWork(
      tr("Open image %1").arg(QFileInfo(path).fileName()),
      [project](SeamJob& job, const JobProgress& progress) {
        SeamJob fresh;
        if (Status status = fresh.loadInputs(project.files); !status) return status;
        fresh.pipeline = project.pipeline;
        if (Status status = fresh.runPipeline(progress); !status) return status;
        job = std::move(fresh);
        return Status::ok();
      },
      [this, project] { finishProjectLoad(project, project_file_); });
}

bool MainWindow::saveImage(const QString& path) {
  const int row = pipeline_dock_->selectedRow();
  const auto& outputs = job_.outputs().reference;
  cv::Mat shown = row >= 0 && row < static_cast<int>(outputs.size()) ? outputs[static_cast<std::size_t>(row)]
                  : job_.hasInputs()                                 ? job_.inputs().reference_image
                                                                     : cv::Mat();
  if (shown.empty()) {
    report(tr("Save image: no image"));
    return false;
  }
  if (Status status = writePng(fsPath(path), shown); !status) {
    report(qs(status.message()));
    return false;
  }
  info(tr("Image saved to %1").arg(path));
  return true;
}

bool MainWindow::openProject(const QString& path) {
  auto project = readProject(fsPath(path));
  if (!project) {
    report(tr("Cannot open the project: %1").arg(qs(project.message())));
    return false;
  }
  const Project loaded = *project;
  return startWork(
      tr("Open project %1").arg(QFileInfo(path).fileName()),
      [loaded](SeamJob& job, const JobProgress& progress) { return rebuildJobFromProject(loaded, job, progress); },
      [this, loaded, path] {
        finishProjectLoad(loaded, path);
        addRecent(path);
      });
}

bool MainWindow::finishProjectLoad(const Project& project, const QString& file) {
  loading_ = true;
  files_ = project.files;
  has_project_ = true;
  picks_.clear();
  for (const ProjectSeam& seam : project.seams) {
    if (seam.pick) picks_[seam.id] = *seam.pick;
  }
  results_ = project.results;
  path_dock_->setParameters(project.parameters);
  edge_picker_->setClickRadius(project.click_radius);
  pipeline_dock_->setPipeline(job_.pipeline);
  pipeline_dock_->setOutputsAvailable(static_cast<int>(job_.outputs().reference.size()));
  pipeline_dock_->selectRow(static_cast<int>(job_.pipeline.steps.size()));
  moved_capture_ = project.moved_camera;
  moved_first_.reset();
  capture_->setSource(project.moved_camera                       ? CaptureSource::kMovedCamera
                      : project.files.mode == CaptureMode::kPsvs ? CaptureSource::kStoredComplex
                                                                 : CaptureSource::kStoredPair);
  capture_->setMovedViewsCaptured(project.moved_camera ? 2 : 0);
  undo_->clear();
  project_file_ = file;
  if (path_dock_->outputFile().isEmpty() || !file.isEmpty()) {
    const QString stem = file.isEmpty() ? QStringLiteral("path") : QFileInfo(file).completeBaseName();
    const QString folder =
        QDir(QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation)).filePath(QStringLiteral("SeamPilot"));
    path_dock_->setOutputFile(QDir(folder).filePath(stem + QStringLiteral("_path.txt")));
  }
  system_panel_->loadRig(QString::fromStdString(project.files.rig.string()));
  if (!project.files.handeye.empty()) {
    system_panel_->loadHandEye(QString::fromStdString(project.files.handeye.string()));
    if (!project.files.flange.empty()) system_panel_->loadFlange(QString::fromStdString(project.files.flange.string()));
  }
  loading_ = false;
  showCurrentImage();
  refreshSeams();
  refreshResults();
  setModified(false);
  autosaved_ = true;
  log_->add(LogView::Level::kInfo, tr("Project %1: %2 mode, %3 pipeline steps, %4 seams, %5 result seams")
                                       .arg(file.isEmpty() ? tr("(unsaved)") : file)
                                       .arg(QString::fromLatin1(captureModeName(project.files.mode)))
                                       .arg(project.pipeline.steps.size())
                                       .arg(project.seams.size())
                                       .arg(project.results.size()));
  return true;
}

Project MainWindow::currentProject() const {
  Project project;
  project.files = files_;
  project.moved_camera = moved_capture_;
  project.pipeline = job_.pipeline;
  project.parameters = path_dock_->parameters();
  project.click_radius = edge_picker_->clickRadius();
  project.seam_image_size = job_.seams().imageSize();
  project.seams = projectSeamsFrom(job_.seams(), picks_);
  project.results = results_;
  return project;
}

bool MainWindow::saveProject(const QString& path) {
  if (!has_project_) {
    report(tr("Save project: nothing to save (open a project first)"));
    return false;
  }
  if (Status status = writeProject(fsPath(path), currentProject()); !status) {
    report(tr("Save project: %1").arg(qs(status.message())));
    return false;
  }
  project_file_ = path;
  undo_->setClean();
  setModified(false);
  QFile::remove(recovery_file_);  // the project file now holds the session
  addRecent(path);
  info(tr("Project saved to %1").arg(path));
  return true;
}

void MainWindow::openFiles(const QStringList& files) {
  for (const QString& file : files) {
    if (file.endsWith(QStringLiteral(".seampilot"), Qt::CaseInsensitive))
      openProject(file);
    else if (file.endsWith(QStringLiteral(".yml"), Qt::CaseInsensitive) ||
             file.endsWith(QStringLiteral(".yaml"), Qt::CaseInsensitive))
      loadPipelineFile(file);
    else
      openImage(file);
  }
}

void MainWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* event) {
  QStringList files;
  for (const QUrl& url : event->mimeData()->urls()) {
    if (url.isLocalFile()) files << url.toLocalFile();
  }
  openFiles(files);
}

void MainWindow::addRecent(const QString& file) {
  QSettings settings;
  QStringList recent = settings.value(QStringLiteral("recentFiles")).toStringList();
  const QString absolute = QFileInfo(file).absoluteFilePath();
  recent.removeAll(absolute);
  recent.prepend(absolute);
  while (recent.size() > kMaxRecent) recent.removeLast();
  settings.setValue(QStringLiteral("recentFiles"), recent);
  refreshRecentMenu();
}

void MainWindow::refreshRecentMenu() {
  ui_->menuRecent->clear();
  const QStringList recent = QSettings().value(QStringLiteral("recentFiles")).toStringList();
  for (const QString& file : recent) {
    QAction* open = ui_->menuRecent->addAction(QFileInfo(file).fileName());
    open->setToolTip(file);
    open->setStatusTip(file);
    connect(open, &QAction::triggered, this, [this, file] { openFiles({file}); });
  }
  ui_->menuRecent->setEnabled(!recent.isEmpty());
}

// ---- rig and capture ----

void MainWindow::onRigChanged() {
  if (loading_ || !job_.hasInputs() || isBusy()) return;
  // A moved-camera pair keeps the poses it was captured at (the robot has moved on since).
  if (moved_capture_) return;
  const auto& handeye = system_panel_->flangeFromCamera();
  const auto& flange = system_panel_->worldFromFlange();
  if (handeye.has_value() == flange.has_value()) {
    job_.setPoses(handeye, flange);
    log_->add(LogView::Level::kInfo, handeye ? tr("Hand-eye and flange pose updated: paths in the world frame")
                                             : tr("No hand-eye and flange pose: paths in the camera frame"));
  }
  const auto& psvs = system_panel_->psvs();
  if (job_.inputs().psvs() && psvs && !samePsvs(*psvs, *job_.inputs().rig.psvs)) {
    JobRig rig = job_.inputs().rig;
    rig.psvs = *psvs;
    const cv::Mat image = job_.inputs().reference_image;
    const Project project = currentProject();
    startWork(
        tr("Apply the edited PSVS parameters"),
        [rig, image, project](SeamJob& job, const JobProgress& progress) {
          SeamJob fresh;
          if (Status status = fresh.setInputs(rig, image, {}, "the System panel"); !status) return status;
          fresh.pipeline = job.pipeline;
          if (Status status = fresh.runPipeline(progress); !status) return status;
          if (Status status = restoreProjectSeams(project.seams, fresh); !status) return status;
          job = std::move(fresh);
          return Status::ok();
        },
        [this] {
          results_.clear();
          showCurrentImage();
          refreshSeams();
          refreshResults();
          setModified(true);
        });
  }
  setModified(true);
}

QString MainWindow::captureStem(const QString& prefix) const {
  QString folder = capture_folder_;
  if (folder.isEmpty()) {
    folder = project_file_.isEmpty() ? QStandardPaths::writableLocation(QStandardPaths::AppLocalDataLocation)
                                     : QFileInfo(project_file_).absolutePath();
    folder = QDir(folder).filePath(QStringLiteral("captures"));
  }
  return QDir(folder).filePath(prefix + QDateTime::currentDateTime().toString(QStringLiteral("yyyyMMdd-HHmmss-zzz")));
}

void MainWindow::onCapture(CaptureSource source) {
  if (source == CaptureSource::kStoredComplex || source == CaptureSource::kStoredPair) {
    ui_->actionOpenImage->trigger();
    return;
  }
  if (source == CaptureSource::kMovedCamera) {
    captureMovedView();
    return;
  }
  if (!job_.hasInputs()) {
    report(tr("Capture: open a project first (it gives the rig and the pipeline)"));
    return;
  }
  const bool two = source == CaptureSource::kTwoCameras;
  if (two == job_.inputs().psvs()) {
    report(two ? tr("Two cameras need a two-camera rig: open a stereo project")
               : tr("One PSVS camera needs a PSVS rig: open a PSVS project"));
    return;
  }
  const int first = capture_->firstDevice(), second = capture_->secondDevice();
  const JobRig rig = job_.inputs().rig;
  const FrameSource grab_first = frame_source_ ? frame_source_ : FrameSource([first] { return captureFrame(first); });
  const FrameSource grab_second =
      frame_source_ ? frame_source_ : FrameSource([second] { return captureFrame(second); });
  // The frames are kept beside the project, so that saving it reproduces this session.
  const QString stem = captureStem(two ? QStringLiteral("cameras_") : QStringLiteral("psvs_"));
  JobFiles files = files_;
  if (two) {
    files.left = fsPath(stem + QStringLiteral("_left.png"));
    files.right = fsPath(stem + QStringLiteral("_right.png"));
  } else {
    files.complex = fsPath(stem + QStringLiteral("_complex.png"));
  }
  startWork(
      two ? tr("Capture cameras %1 and %2").arg(first).arg(second) : tr("Capture camera %1").arg(first),
      [rig, two, grab_first, grab_second, files](SeamJob& job, const JobProgress& progress) {
        auto reference = grab_first();
        if (!reference) return reference.status();
        cv::Mat other;
        if (two) {
          auto frame = grab_second();
          if (!frame) return frame.status();
          other = *frame;
        }
        SeamJob fresh;
        auto prepared = Pipeline::prepareInput(*reference);
        if (!prepared) return prepared.status();
        if (Status status = fresh.setInputs(rig, *prepared, other, "the rig"); !status) return status;
        fresh.pipeline = job.pipeline;
        if (Status status = fresh.runPipeline(progress); !status) return status;
        const std::filesystem::path& reference_file = two ? files.left : files.complex;
        std::error_code error;
        std::filesystem::create_directories(reference_file.parent_path(), error);
        if (error) return Status::error(reference_file.parent_path().string() + ": " + error.message());
        if (Status status = writePng(reference_file, *reference); !status) return status;
        if (two) {
          if (Status status = writePng(files.right, other); !status) return status;
        }
        job = std::move(fresh);
        return Status::ok();
      },
      [this, files] {
        files_ = files;
        picks_.clear();
        results_.clear();
        undo_->clear();
        pipeline_dock_->setOutputsAvailable(static_cast<int>(job_.outputs().reference.size()));
        showCurrentImage();
        refreshSeams();
        refreshResults();
        setModified(true);
      });
}

// ---- one camera moved by the robot ----

int MainWindow::movedViewsCaptured() const {
  return capture_->movedViewsCaptured();
}

bool MainWindow::captureMovedView() {
  const int view = capture_->movedViewsCaptured() == 1 ? 2 : 1;
  const QString what = tr("Capture view %1 (moved camera)").arg(view);
  if (isBusy()) {
    report(tr("%1: busy with %2; wait for it or cancel it").arg(what, work_->what));
    return false;
  }
  if (!robot_panel_->isConnected() || !robot_panel_->currentPose()) {
    report(tr("%1: connect the robot first (Jog pad): each view's flange pose W_T_F is read back from it").arg(what));
    return false;
  }
  if (robot_panel_->isBusy()) {
    report(tr("%1: the robot is moving; capture once it has stopped").arg(what));
    return false;
  }
  const auto& stereo = system_panel_->stereoRig();
  if (!stereo) {
    report(tr("%1: no camera intrinsics: load a two-camera rig in the System panel (its left camera M1 D1 is "
              "the camera on the robot)")
               .arg(what));
    return false;
  }
  const auto& flange_from_camera = system_panel_->flangeFromCamera();
  if (!flange_from_camera) {
    report(tr("%1: no hand-eye F_T_C: load handeye.yml in the System panel").arg(what));
    return false;
  }
  const Isometry3 pose = *robot_panel_->currentPose();
  const FrameSource source =
      frame_source_ ? frame_source_ : FrameSource([device = capture_->firstDevice()] { return captureFrame(device); });
  auto grab = [source](cv::Mat& frame) -> Status {
    auto image = source();
    if (!image) return image.status();
    auto prepared = Pipeline::prepareInput(*image);
    if (!prepared) return prepared.status();
    frame = *prepared;
    return Status::ok();
  };
  const QString position = tr("flange at x %1 y %2 z %3 mm")
                               .arg(pose.translation().x(), 0, 'f', 1)
                               .arg(pose.translation().y(), 0, 'f', 1)
                               .arg(pose.translation().z(), 0, 'f', 1);
  if (view == 1) {
    auto frame = std::make_shared<cv::Mat>();
    return startWork(
        what, [grab, frame](SeamJob&, const JobProgress&) { return grab(*frame); },
        [this, frame, pose, position] {
          moved_first_ = MovedView{*frame, pose};
          capture_->setMovedViewsCaptured(1);
          info(tr("View 1 captured, %1: jog the robot, then capture view 2").arg(position));
        });
  }
  // The rig before grabbing view 2: a pose pair with too small a baseline changes nothing.
  const MovedCameraCapture capture{moved_first_->world_from_flange, pose};
  const cv::Mat first = moved_first_->image;
  auto rig = movedCameraJobRig(stereo->left, first.size(), *flange_from_camera, capture);
  if (!rig) {
    report(tr("%1: %2").arg(what, qs(rig.message())));
    return false;
  }
  const QString stem = captureStem(QStringLiteral("moved_"));
  JobFiles files;
  files.mode = CaptureMode::kStereo;
  files.rig = fsPath(stem + QStringLiteral("_camera"));
  files.left = fsPath(stem + QStringLiteral("_view1.png"));
  files.right = fsPath(stem + QStringLiteral("_view2.png"));
  files.handeye = fsPath(stem + QStringLiteral("_handeye.yml"));
  const JobRig job_rig = *rig;
  return startWork(
      what,
      [grab, first, job_rig, files](SeamJob& job, const JobProgress& progress) {
        cv::Mat second;
        if (Status status = grab(second); !status) return status;
        SeamJob fresh;
        if (Status status = fresh.setInputs(job_rig, first, second, "the moved camera"); !status) return status;
        fresh.pipeline = job.pipeline;
        if (Status status = fresh.runPipeline(progress); !status) return status;
        // The pair and what it was taken with, so that the project reproduces it.
        std::error_code error;
        std::filesystem::create_directories(files.rig, error);
        if (error) return Status::error(files.rig.string() + ": " + error.message());
        if (Status status = writePng(files.left, first); !status) return status;
        if (Status status = writePng(files.right, second); !status) return status;
        if (Status status = writeStereoRig(files.rig, *job_rig.stereo); !status) return status;
        if (Status status = writeHandEye(files.handeye, *job_rig.flange_from_camera); !status) return status;
        job = std::move(fresh);
        return Status::ok();
      },
      [this, files, capture, position] {
        files_ = files;
        has_project_ = true;
        moved_capture_ = capture;
        moved_first_.reset();
        capture_->setMovedViewsCaptured(2);
        picks_.clear();
        results_.clear();
        undo_->clear();
        if (path_dock_->outputFile().isEmpty()) {
          const QString documents = QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation);
          path_dock_->setOutputFile(QDir(documents).filePath(QStringLiteral("SeamPilot/path.txt")));
        }
        pipeline_dock_->setOutputsAvailable(static_cast<int>(job_.outputs().reference.size()));
        pipeline_dock_->selectRow(static_cast<int>(job_.pipeline.steps.size()));
        showCurrentImage();
        refreshSeams();
        refreshResults();
        setModified(true);
        info(tr("View 2 captured, %1: baseline %2 mm; pick the seams on the left (view 1)")
                 .arg(position)
                 .arg(job_.inputs().rig.stereo->baseline(), 0, 'f', 1));
      });
}

// ---- recovery ----

void MainWindow::setRecoveryFile(const QString& file) {
  recovery_file_ = file;
}

void MainWindow::setAutosaveInterval(int milliseconds) {
  autosave_timer_->setInterval(milliseconds);
}

bool MainWindow::autosaveNow() {
  if (!has_project_) return false;
  QDir().mkpath(QFileInfo(recovery_file_).absolutePath());
  if (Status status = writeProject(fsPath(recovery_file_), currentProject()); !status) {
    log_->add(LogView::Level::kWarning, tr("Autosave: %1").arg(qs(status.message())));
    return false;
  }
  autosaved_ = true;
  return true;
}

bool MainWindow::recoveryAvailable() const {
  return QFileInfo::exists(recovery_file_);
}

bool MainWindow::restoreRecovery() {
  auto project = readProject(fsPath(recovery_file_));
  if (!project) {
    report(tr("The recovery file cannot be read: %1").arg(qs(project.message())));
    return false;
  }
  const Project loaded = *project;
  return startWork(
      tr("Restore the last session"),
      [loaded](SeamJob& job, const JobProgress& progress) { return rebuildJobFromProject(loaded, job, progress); },
      [this, loaded] {
        finishProjectLoad(loaded, QString());
        setModified(true);  // unsaved until the operator saves it under a name
      });
}

void MainWindow::offerRecovery(const std::function<bool(const QString&)>& ask) {
  if (!recoveryAvailable()) return;
  const QString when = QFileInfo(recovery_file_).lastModified().toString(Qt::ISODate);
  bool yes = false;
  if (ask) {
    yes = ask(when);
  } else {
    yes =
        QMessageBox::question(this, tr("Restore the last session?"),
                              tr("SeamPilot did not close cleanly. Restore the session autosaved at %1?").arg(when)) ==
        QMessageBox::Yes;
  }
  if (yes)
    restoreRecovery();
  else
    QFile::remove(recovery_file_);
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (isBusy()) {
    cancelWork();
    watcher_->waitForFinished();
  }
  if (modified_ && has_project_ && isVisible() && QGuiApplication::platformName() != QStringLiteral("offscreen")) {
    const auto answer = QMessageBox::question(this, tr("Unsaved changes"), tr("Save the project before quitting?"),
                                              QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel);
    if (answer == QMessageBox::Cancel) {
      event->ignore();
      return;
    }
    if (answer == QMessageBox::Save) {
      ui_->actionSaveProject->trigger();
      if (modified_) {
        event->ignore();
        return;
      }
    }
  }
  QSettings settings;
  settings.setValue(QStringLiteral("mainWindow/geometry"), saveGeometry());
  settings.setValue(QStringLiteral("mainWindow/state"), saveState());
  QFile::remove(recovery_file_);  // a clean close: nothing to recover
  event->accept();
}

}  // namespace seampilot::gui
