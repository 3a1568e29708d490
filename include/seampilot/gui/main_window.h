// The operator's main window (seed 000 §3, Figs. 4-5): the image view in the middle and the
// docks around it (Processing pipeline, Edge picker, Histogram, Path, 3D view, System, Jog pad,
// Log), the capture selector and the two one-click buttons of the seed. It owns the SeamJob
// (core/workflow.h, the same workflow as `seampilot-cli path`) and the undo stack; long work
// runs on a worker thread (QtConcurrent) on a copy of the job, with a progress bar and Cancel,
// and the copy replaces the job when it is done.
//
// Projects (.seampilot) are opened and saved here; the session is autosaved to a recovery
// file that is offered on the next start when SeamPilot did not close cleanly.
#pragma once

#include <QFutureWatcher>
#include <QMainWindow>
#include <QString>
#include <QStringList>
#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include "seampilot/core/project.h"
#include "seampilot/core/workflow.h"
#include "seampilot/gui/undo_commands.h"

namespace Ui {
class MainWindow;
}
class QDockWidget;
class QLabel;
class QProgressBar;
class QPushButton;
class QTimer;
class QUndoStack;

namespace seampilot::gui {

class CaptureSelector;
class EdgePickerDock;
class HistogramView;
class ImageView;
class LogView;
class Path3dView;
class PathDock;
class PipelineDock;
class RobotPanel;
class SystemPanel;
enum class CaptureSource;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  // Shows an image. With a project loaded it replaces the complex (PSVS) or left image and
  // the pipeline runs again; without one it is only shown. False (status bar says why) when
  // the file cannot be read.
  bool openImage(const QString& path);
  bool saveImage(const QString& path);
  // Reads the project, then loads its images and runs its pipeline in the background. False,
  // with a message and nothing changed, when the file cannot be read; a failure while loading
  // its images is reported the same way (workFinished(false)) and changes nothing either.
  bool openProject(const QString& path);
  bool saveProject(const QString& path);
  [[nodiscard]] seampilot::Project currentProject() const;
  [[nodiscard]] const QString& projectFile() const { return project_file_; }
  [[nodiscard]] bool isModified() const { return modified_; }

  // The workflow steps (menus, buttons and shortcuts call these); the background ones return
  // false when other work is still running.
  bool runPipeline();
  bool runPipelineStep(int step_index);
  bool findCorrespondences();
  bool computeTrajectory();
  bool saveValues();
  bool processBothViews();  // one-click 1
  bool pathAndSave();       // one-click 2: correspondence, trajectory points, save values
  [[nodiscard]] bool isBusy() const;
  void cancelWork();

  // Captures ("two cameras", "one PSVS camera", "one camera moved by the robot"). The frame
  // source runs on a worker thread; the default grabs the selector's cameras (cv::VideoCapture);
  // tests and CI hand in stored images instead (two cameras: called for the left, then the right).
  using FrameSource = std::function<seampilot::Result<cv::Mat>()>;
  void setFrameSource(FrameSource source) { frame_source_ = std::move(source); }
  // Where captured views (and the camera and hand-eye they were taken with) are written; empty:
  // "captures" beside the project file, or in the application's data folder.
  void setCaptureFolder(const QString& folder) { capture_folder_ = folder; }
  // Captures the next view at the robot's current flange pose (read back from the Jog pad):
  // view 1, then (after a jog) view 2, which makes the rig (core movedCameraRig(): the System
  // panel's two-camera rig gives the camera, its left M1 D1; the hand-eye F_T_C) and runs the
  // pipeline as for a stored pair. False with a message and nothing changed when the robot is
  // not connected or moving, the camera or the hand-eye is missing, or the baseline is too small.
  bool captureMovedView();
  [[nodiscard]] int movedViewsCaptured() const;
  [[nodiscard]] const std::optional<seampilot::MovedCameraCapture>& movedCapture() const { return moved_capture_; }

  // Seam edits (what the picking tools do), undoable; positions in reference-view pixels.
  bool pickSeed(QPoint pixel);
  bool pickArea(const QRect& area);
  bool drawLine(QPoint from, QPoint to);
  bool drawPolyline(const QVector<QPoint>& points);
  bool drawArc(QPoint start, QPoint through, QPoint end);
  bool eraseArea(const QRect& area);
  bool removeSeam(int seam_id);
  bool recolorSeam(int seam_id, const QColor& colour);
  bool clearSeams();

  // Recovery: autosave writes the session to recoveryFile() every interval (and after a
  // workflow step) while it has unsaved changes; a clean close removes the file.
  void setRecoveryFile(const QString& file);
  [[nodiscard]] const QString& recoveryFile() const { return recovery_file_; }
  void setAutosaveInterval(int milliseconds);
  bool autosaveNow();
  [[nodiscard]] bool recoveryAvailable() const;
  // Opens the recovery file as an unsaved session (Save asks for a name).
  bool restoreRecovery();
  // On start: asks whether to restore when a recovery file exists. `ask` replaces the
  // question box (tests); it gets the file's time and returns the answer.
  void offerRecovery(const std::function<bool(const QString&)>& ask = {});

  // Parts, for tests and the user guide's screenshots.
  [[nodiscard]] ImageView* imageView() const { return image_view_; }
  [[nodiscard]] PipelineDock* pipelineDock() const { return pipeline_dock_; }
  [[nodiscard]] EdgePickerDock* edgePickerDock() const { return edge_picker_; }
  [[nodiscard]] PathDock* pathDock() const { return path_dock_; }
  [[nodiscard]] HistogramView* histogramView() const { return histogram_; }
  [[nodiscard]] LogView* logView() const { return log_; }
  [[nodiscard]] Path3dView* path3dView() const { return path_3d_; }
  [[nodiscard]] SystemPanel* systemPanel() const { return system_panel_; }
  [[nodiscard]] RobotPanel* robotPanel() const { return robot_panel_; }
  [[nodiscard]] CaptureSelector* captureSelector() const { return capture_; }
  [[nodiscard]] QUndoStack* undoStack() const { return undo_; }
  [[nodiscard]] const seampilot::SeamJob& job() const { return job_; }
  [[nodiscard]] const std::vector<seampilot::SeamPath>& results() const { return results_; }
  [[nodiscard]] const QString& lastError() const { return last_error_; }
  [[nodiscard]] QAction* action(const QString& object_name) const;
  [[nodiscard]] QDockWidget* dock(const QString& object_name) const;

 Q_SIGNALS:
  // Background work ended (ok = it succeeded, or was nothing to do).
  void workFinished(bool ok, const QString& what);

 protected:
  void closeEvent(QCloseEvent* event) override;
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dropEvent(QDropEvent* event) override;

 private:
  using Work = std::function<seampilot::Status(seampilot::SeamJob& job, const seampilot::JobProgress& progress)>;
  struct WorkOutcome;
  struct WorkState;

  void buildDocks();
  void connectActions();
  QDockWidget* addDock(const QString& title, const QString& name, QWidget* widget, Qt::DockWidgetArea area);
  bool startWork(const QString& what, Work work, std::function<void()> on_success);
  void onWorkDone();
  void updateProgress();
  void setBusy(bool busy);

  void showCurrentImage();
  void refreshSeams();
  void refreshResults();
  void refreshTitle();
  void setModified(bool modified);
  void applySeamState(const SeamState& state);
  void applyPipeline(const seampilot::Pipeline& pipeline);
  bool editSeams(const QString& text, const std::function<seampilot::Status(seampilot::SeamSet&)>& edit,
                 std::optional<seampilot::SeamPick> pick = std::nullopt);
  [[nodiscard]] SeamState seamState() const;
  void onCursor(QPoint pixel, bool inside);
  void onPointSelected(int seam_id, int point_index);
  void onRigChanged();
  void onCapture(CaptureSource source);
  void openFiles(const QStringList& files);
  void addRecent(const QString& file);
  void refreshRecentMenu();
  void report(const QString& message);  // an error: log, status bar, non-modal box
  void info(const QString& message);
  bool loadPipelineFile(const QString& file);
  bool savePipelineFile(const QString& file);
  bool finishProjectLoad(const seampilot::Project& project, const QString& file);

  std::unique_ptr<Ui::MainWindow> ui_;
  ImageView* image_view_ = nullptr;
  PipelineDock* pipeline_dock_ = nullptr;
  EdgePickerDock* edge_picker_ = nullptr;
  HistogramView* histogram_ = nullptr;
  PathDock* path_dock_ = nullptr;
  LogView* log_ = nullptr;
  Path3dView* path_3d_ = nullptr;
  SystemPanel* system_panel_ = nullptr;
  RobotPanel* robot_panel_ = nullptr;
  CaptureSelector* capture_ = nullptr;
  QUndoStack* undo_ = nullptr;
  QLabel* cursor_label_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QTimer* progress_timer_ = nullptr;
  QTimer* autosave_timer_ = nullptr;
  QByteArray default_state_;

  seampilot::SeamJob job_;
  seampilot::JobFiles files_;
  bool has_project_ = false;
  std::map<int, seampilot::SeamPick> picks_;
  std::vector<seampilot::SeamPath> results_;
  QString project_file_;
  QString recovery_file_;
  QString last_error_;
  bool modified_ = false;
  bool autosaved_ = false;  // the recovery file holds the current state
  bool loading_ = false;    // rig panel updates caused by a project load

  // Moved camera: view 1 waiting for view 2, and the poses of the pair the job holds.
  struct MovedView {
    cv::Mat image;
    seampilot::Isometry3 world_from_flange;
  };
  // Where a capture's frames are written: the capture folder (or `captures` beside the
  // project, or the app data folder) and a time stamp after `prefix`.
  [[nodiscard]] QString captureStem(const QString& prefix) const;
  FrameSource frame_source_;
  QString capture_folder_;
  std::optional<MovedView> moved_first_;
  std::optional<seampilot::MovedCameraCapture> moved_capture_;

  std::unique_ptr<QFutureWatcher<void>> watcher_;
  std::shared_ptr<WorkState> work_;
};

}  // namespace seampilot::gui
