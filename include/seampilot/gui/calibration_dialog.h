// The technician's calibration dialog (issue 6 §5, docs/calibration.md "GUI"): one camera
// (Zhang) or a two-camera rig from chessboard / circle-grid images. Images are files or
// shell-style patterns, the board is the CLI's spec (`chessboard:9x6:25`, checked as typed).
// Detection and calibration run on a worker thread (QtConcurrent, progress, cancel between
// images); the results show the detections over a chosen view, the coverage of the image,
// per-view reprojection errors as a bar chart, the parameters, and a verdict in plain words
// (good / marginal / bad with the reasons). A view can be dropped and the rest recalibrated
// (detections are kept, only the solve is repeated). Save writes the files of
// `seampilot-cli calibrate` through the core writers (atomic). The hand-eye, DLT rig and PSVS
// calibrations are pages of the same dialog, chosen in its "Calibrate" box (hand_eye_page.h,
// dlt_page.h, psvs_page.h).
#pragma once

#include <QDialog>
#include <QFutureWatcher>
#include <QString>
#include <QStringList>
#include <atomic>
#include <memory>
#include <optional>
#include <vector>

#include "seampilot/core/calibration.h"
#include "seampilot/gui/calibration_page.h"

class QChartView;
class QComboBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QStackedWidget;

namespace seampilot::gui {

class HandEyePage;
class DltPage;
class PsvsPage;

// The order of the dialog's "Calibrate" box.
enum class CalibrationMode { kIntrinsics, kStereo, kHandEye, kDlt, kPsvs };
CalibrationQuality judgeIntrinsics(const seampilot::IntrinsicsCalibration& calibration);
CalibrationQuality judgeStereo(const seampilot::StereoCalibration& calibration);

// What the worker hands back: the detections (kept for re-solving) and the solution or the
// error (naming the file or the views).
struct CalibrationOutcome {
  bool cancelled = false;
  QString error;
  CalibrationMode mode = CalibrationMode::kIntrinsics;
  seampilot::BoardSpec board;
  QStringList left_files, right_files;  // per view, in order
  std::vector<seampilot::CalibrationView> mono_views;
  std::vector<seampilot::StereoView> stereo_views;
  QStringList dropped;  // view names left out of the solve
  std::optional<seampilot::IntrinsicsCalibration> intrinsics;
  std::optional<seampilot::StereoCalibration> stereo;
};

class CalibrationDialog : public QDialog {
  Q_OBJECT

 public:
  explicit CalibrationDialog(QWidget* parent = nullptr);
  ~CalibrationDialog() override;

  void setMode(CalibrationMode mode);
  [[nodiscard]] CalibrationMode mode() const;
  // Files or shell-style patterns (`cal/left*.jpg`); `right` is used in stereo mode only.
  void setImages(const QStringList& left, const QStringList& right);
  void setBoard(const QString& spec);
  // Empty when the board text parses, else the parser's message.
  [[nodiscard]] QString boardProblem() const;

  // run(), cancel(), isBusy(), waitUntilIdle() and save() act on the current page in the
  // hand-eye, DLT and PSVS modes.
  // Starts detection + calibration in the background; false (message shown) when the inputs
  // are refused before starting (bad board, no images, busy). A pattern matching nothing, an
  // unreadable file or too few views is a message once the worker is done.
  bool run();
  void cancel();
  [[nodiscard]] bool isBusy() const;
  // Processes events until the worker is done; true when a calibration is shown.
  bool waitUntilIdle(int timeout_ms);
  // run() + waitUntilIdle(); for tests and scripted use.
  bool runAndWait(int timeout_ms);
  // Recalibrates without these views (names as listed), in the background; the detections
  // are reused. False when a name is unknown or nothing is calibrated yet.
  bool dropViews(const QStringList& names);
  // Writes the files of `seampilot-cli calibrate` into `dir` (created when missing).
  bool save(const QString& dir);

  // What is shown.
  [[nodiscard]] bool hasResult() const;
  [[nodiscard]] const seampilot::IntrinsicsCalibration* intrinsicsResult() const;
  [[nodiscard]] const seampilot::StereoCalibration* stereoResult() const;
  [[nodiscard]] QStringList viewNames() const;      // every view with its board found or not
  [[nodiscard]] QStringList usedViewNames() const;  // views in the current solve
  [[nodiscard]] QString rmsText() const;
  [[nodiscard]] CalibrationQuality quality() const { return quality_; }
  [[nodiscard]] QString qualityText() const;
  [[nodiscard]] QString lastMessage() const { return last_message_; }
  [[nodiscard]] bool lastOperationFailed() const { return last_failed_; }
  void selectView(int row);

  // The hand-eye, DLT rig and PSVS pages (shown when their mode is chosen).
  [[nodiscard]] HandEyePage* handEyePage() const { return hand_eye_page_; }
  [[nodiscard]] DltPage* dltPage() const { return dlt_page_; }
  [[nodiscard]] PsvsPage* psvsPage() const { return psvs_page_; }
  // The page of the current mode, or nullptr in the intrinsics / stereo modes.
  [[nodiscard]] CalibrationPage* currentPage() const;

 Q_SIGNALS:
  void calibrationFinished(bool ok);

 private:
  void buildUi();
  void updateModeWidgets();
  void validateBoard();
  void startWorker(CalibrationOutcome input, bool detect);
  void onWorkerFinished();
  void showOutcome();
  void showView(int row);
  void updateChart();
  void updateCoverage();
  void report(const QString& message, bool failed);
  void setBusy(bool busy);

  CalibrationOutcome outcome_;  // the shown state
  CalibrationQuality quality_;
  QString last_message_;
  bool last_failed_ = false;
  QFutureWatcher<CalibrationOutcome>* watcher_ = nullptr;
  std::shared_ptr<std::atomic<bool>> cancel_flag_;

  QComboBox* mode_box_ = nullptr;
  QStackedWidget* stack_ = nullptr;
  HandEyePage* hand_eye_page_ = nullptr;
  DltPage* dlt_page_ = nullptr;
  PsvsPage* psvs_page_ = nullptr;
  QLineEdit* left_edit_ = nullptr;
  QLineEdit* right_edit_ = nullptr;
  QLabel* left_label_ = nullptr;
  QLabel* right_label_ = nullptr;
  QPushButton* right_browse_ = nullptr;
  QLineEdit* board_edit_ = nullptr;
  QLabel* board_message_ = nullptr;
  QPushButton* run_button_ = nullptr;
  QPushButton* cancel_button_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QListWidget* view_list_ = nullptr;
  PictureView* overlay_ = nullptr;
  PictureView* coverage_ = nullptr;
  QLabel* coverage_text_ = nullptr;
  QChartView* chart_view_ = nullptr;
  QLabel* rms_label_ = nullptr;
  QLabel* quality_label_ = nullptr;
  QPlainTextEdit* parameters_ = nullptr;
  QPushButton* drop_button_ = nullptr;
  QPushButton* save_button_ = nullptr;
  QLabel* message_label_ = nullptr;
};

}  // namespace seampilot::gui
