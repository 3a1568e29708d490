// What the calibration dialog's hand-eye, DLT and PSVS pages share (docs/calibration.md "GUI"):
// the verdict type, the run / cancel / progress row, a worker on QtConcurrent whose job checks
// a cancel flag between files, the verdict and report panel, Save into a folder, and the
// message line (errors name the file or key; nothing is written on an error).
#pragma once

#include <QFutureWatcher>
#include <QImage>
#include <QPromise>
#include <QString>
#include <QStringList>
#include <QWidget>
#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>

#include "seampilot/core/error.h"

class QChart;
class QChartView;
class QGridLayout;
class QGroupBox;
class QLabel;
class QLineEdit;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;

namespace seampilot::gui {

// The verdict shown to the technician; thresholds in docs/calibration.md ("GUI").
struct CalibrationQuality {
  enum class Level { kGood, kMarginal, kBad };
  Level level = Level::kGood;
  QStringList reasons;                 // one line per criterion that is not good (empty when good)
  [[nodiscard]] QString word() const;  // "good", "marginal", "bad"
};
// Raises the level to `level` (never lowers it) and adds the reason.
void worsen(CalibrationQuality& quality, CalibrationQuality::Level level, const QString& reason);
// "Quality: word" in its colour, then one bullet per reason (rich text).
QString verdictHtml(const CalibrationQuality& quality);

// Text of a file list field: entries separated by ';', trimmed, empty ones dropped.
QStringList splitFileList(const QString& text);
// Shell-style patterns (and plain files) to files; each pattern's matches sorted by name. A
// pattern matching nothing sets `error` ("<what> '<pattern>' matches no file").
QStringList expandImagePatterns(const QStringList& entries, const QString& what, QString& error);

// A QImage scaled to fit, keeping its aspect ratio.
// A file row of an input form: label, line edit spanning `edit_columns` columns (with `tip`),
// and "Choose…" opening a file dialog with `filter`. The form's widget parents them all.
QLineEdit* addFileRow(QGridLayout* form, int row, const QString& label, const QString& tip, const QString& filter,
                      int edit_columns = 1);

// A results chart: titled, thin margins, antialiased, at least `minimum` pixels.
QChartView* makeResultChart(const QString& title, const QString& object_name, QWidget* parent,
                            QSize minimum = QSize(360, 240));

// Removes a chart's series and axes before it is drawn again.
void clearChart(QChart* chart);

class PictureView : public QWidget {
 public:
  explicit PictureView(const QString& placeholder, QWidget* parent = nullptr);
  void setPicture(const QImage& picture);
  [[nodiscard]] const QImage& picture() const { return picture_; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  QString placeholder_;
  QImage picture_;
};

// A page's worker result; subclasses add their data.
struct PageOutcome {
  virtual ~PageOutcome() = default;
  bool cancelled = false;
  QString error;  // names the file / key / sample
};
using PageOutcomePtr = std::shared_ptr<PageOutcome>;

// Handed to a job on the worker thread.
class PageJob {
 public:
  PageJob(QPromise<PageOutcomePtr>& promise, std::shared_ptr<std::atomic<bool>> cancel)
      : promise_(promise), cancel_(std::move(cancel)) {}
  [[nodiscard]] bool cancelled() const { return promise_.isCanceled() || cancel_->load(); }
  void setProgressRange(int minimum, int maximum) { promise_.setProgressRange(minimum, maximum); }
  void setProgress(int value) { promise_.setProgressValue(value); }

 private:
  QPromise<PageOutcomePtr>& promise_;
  std::shared_ptr<std::atomic<bool>> cancel_;
};

class CalibrationPage : public QWidget {
  Q_OBJECT

 public:
  explicit CalibrationPage(QWidget* parent = nullptr);
  ~CalibrationPage() override;  // cancels and waits for the worker

  // Starts the job in the background; false (message shown) when the inputs are refused
  // before starting. Errors found by the worker are a message once it is done.
  bool run();
  void cancel();
  [[nodiscard]] bool isBusy() const;
  // Processes events until the worker is done; true when a result is shown and no error.
  bool waitUntilIdle(int timeout_ms);
  bool runAndWait(int timeout_ms);
  // Writes the files of the matching `seampilot-cli calibrate` command into `dir`.
  virtual bool save(const QString& dir) = 0;
  [[nodiscard]] virtual bool hasResult() const = 0;

  [[nodiscard]] CalibrationQuality quality() const { return quality_; }
  [[nodiscard]] QString qualityText() const;
  [[nodiscard]] QString reportText() const;
  [[nodiscard]] QString lastMessage() const { return last_message_; }
  [[nodiscard]] bool lastOperationFailed() const { return last_failed_; }

 Q_SIGNALS:
  void calibrationFinished(bool ok);
  void closeRequested();

 protected:
  using Job = std::function<PageOutcomePtr(PageJob&)>;
  // The job for the current inputs, or an empty Job after report()ing why they are refused.
  virtual Job prepare() = 0;
  // On the GUI thread with the job's outcome (not cancelled): shows it or its error, returns
  // true when a result is shown. An outcome with an error must leave hasResult() false.
  virtual bool accept(PageOutcomePtr outcome) = 0;

  void report(const QString& message, bool failed);
  void showVerdict(const CalibrationQuality& quality);
  void setReportText(const QString& text);
  void clearVerdict();
  // Creates `dir`, runs `write` (which writes through the core writers), reports the result.
  bool saveInto(const QString& dir, const std::function<Status(const std::filesystem::path&)>& write,
                const QString& written);

  // The shared widgets, placed by the subclass's layout.
  [[nodiscard]] QWidget* runRow() const { return run_row_; }
  [[nodiscard]] QGroupBox* resultBox() const { return result_box_; }
  [[nodiscard]] QLabel* messageLabel() const { return message_label_; }
  void setRunText(const QString& text);
  virtual void setBusy(bool busy);

 private:
  void onFinished();

  QFutureWatcher<PageOutcomePtr>* watcher_ = nullptr;
  std::shared_ptr<std::atomic<bool>> cancel_flag_;
  CalibrationQuality quality_;
  QString last_message_;
  bool last_failed_ = false;
  bool busy_ = false;  // from run() until the outcome is shown

  QWidget* run_row_ = nullptr;
  QPushButton* run_button_ = nullptr;
  QPushButton* cancel_button_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QGroupBox* result_box_ = nullptr;
  QLabel* quality_label_ = nullptr;
  QPlainTextEdit* report_ = nullptr;
  QPushButton* save_button_ = nullptr;
  QLabel* message_label_ = nullptr;
};

}  // namespace seampilot::gui
