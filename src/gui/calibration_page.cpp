#include "seampilot/gui/calibration_page.h"

#include <QAbstractAxis>
#include <QChart>
#include <QChartView>
#include <QDir>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QFileDialog>
#include <QFileInfo>
#include <QFont>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPainter>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QTimer>
#include <QVBoxLayout>
#include <QtConcurrent>
#include <system_error>

namespace seampilot::gui {

namespace fs = std::filesystem;

QString CalibrationQuality::word() const {
  switch (level) {
    case Level::kGood:
      return QObject::tr("good");
    case Level::kMarginal:
      return QObject::tr("marginal");
    case Level::kBad:
      return QObject::tr("bad");
  }
  return {};
}

void worsen(CalibrationQuality& quality, CalibrationQuality::Level level, const QString& reason) {
  if (static_cast<int>(level) > static_cast<int>(quality.level)) quality.level = level;
  quality.reasons << reason;
}

QString verdictHtml(const CalibrationQuality& quality) {
  const char* colours[] = {"#1b7f2a", "#a86a00", "#b00020"};
  QString verdict = QObject::tr("<b style=\"color:%1\">Quality: %2</b>")
                        .arg(QString::fromLatin1(colours[static_cast<int>(quality.level)]), quality.word());
  if (quality.reasons.isEmpty()) {
    verdict += QObject::tr(" — every criterion is within its threshold (docs/calibration.md, GUI).");
  } else {
    for (const QString& reason : quality.reasons) verdict += QStringLiteral("<br>• ") + reason.toHtmlEscaped();
  }
  return verdict;
}

QStringList splitFileList(const QString& text) {
  QStringList parts = text.split(QLatin1Char(';'), Qt::SkipEmptyParts);
  for (QString& part : parts) part = part.trimmed();
  parts.removeAll(QString());
  return parts;
}

QStringList expandImagePatterns(const QStringList& entries, const QString& what, QString& error) {
  QStringList files;
  for (const QString& raw : entries) {
    const QString entry = raw.trimmed();
    if (entry.isEmpty()) continue;
    const QFileInfo info(entry);
    const QString name = info.fileName();
    if (!name.contains(QLatin1Char('*')) && !name.contains(QLatin1Char('?')) && !name.contains(QLatin1Char('['))) {
      files << entry;
      continue;
    }
    const QDir dir = info.dir();
    const QStringList matches = dir.entryList(QStringList{name}, QDir::Files, QDir::Name);
    if (matches.isEmpty()) {
      error = QObject::tr("%1 '%2' matches no file").arg(what, entry);
      return {};
    }
    for (const QString& match : matches) files << dir.filePath(match);
  }
  return files;
}

QLineEdit* addFileRow(QGridLayout* form, int row, const QString& label, const QString& tip, const QString& filter,
                      int edit_columns) {
  QWidget* owner = form->parentWidget();
  auto* edit = new QLineEdit(owner);
  edit->setToolTip(tip);
  auto* browse = new QPushButton(QObject::tr("Choose…"), owner);
  QObject::connect(browse, &QPushButton::clicked, edit, [edit, filter] {
    const QString file = QFileDialog::getOpenFileName(edit->window(), QObject::tr("Choose a file"), QString(), filter);
    if (!file.isEmpty()) edit->setText(file);
  });
  form->addWidget(new QLabel(label, owner), row, 0);
  form->addWidget(edit, row, 1, 1, edit_columns);
  form->addWidget(browse, row, 1 + edit_columns);
  return edit;
}

QChartView* makeResultChart(const QString& title, const QString& object_name, QWidget* parent, QSize minimum) {
  auto* chart = new QChart();
  chart->setTitle(title);
  chart->setMargins(QMargins(2, 2, 2, 2));
  auto* view = new QChartView(chart, parent);
  view->setObjectName(object_name);
  view->setRenderHint(QPainter::Antialiasing);
  view->setMinimumSize(minimum);
  return view;
}

void clearChart(QChart* chart) {
  chart->removeAllSeries();
  for (QAbstractAxis* axis : chart->axes()) {
    chart->removeAxis(axis);
    delete axis;
  }
}

PictureView::PictureView(const QString& placeholder, QWidget* parent) : QWidget(parent), placeholder_(placeholder) {}

void PictureView::setPicture(const QImage& picture) {
  picture_ = picture;
  update();
}

void PictureView::paintEvent(QPaintEvent* /*event*/) {
  QPainter painter(this);
  painter.fillRect(rect(), palette().window());
  if (picture_.isNull()) {
    painter.drawText(rect(), Qt::AlignCenter | Qt::TextWordWrap, placeholder_);
    return;
  }
  const QSize size = picture_.size().scaled(this->size(), Qt::KeepAspectRatio);
  const QRect target(QPoint((width() - size.width()) / 2, (height() - size.height()) / 2), size);
  painter.setRenderHint(QPainter::SmoothPixmapTransform);
  painter.drawImage(target, picture_);
}

CalibrationPage::CalibrationPage(QWidget* parent) : QWidget(parent) {
  cancel_flag_ = std::make_shared<std::atomic<bool>>(false);
  watcher_ = new QFutureWatcher<PageOutcomePtr>(this);
  connect(watcher_, &QFutureWatcherBase::finished, this, [this] { onFinished(); });

  run_row_ = new QWidget(this);
  auto* row = new QHBoxLayout(run_row_);
  row->setContentsMargins(0, 0, 0, 0);
  run_button_ = new QPushButton(tr("Calibrate"), run_row_);
  run_button_->setObjectName(QStringLiteral("runPage"));
  cancel_button_ = new QPushButton(tr("Cancel"), run_row_);
  cancel_button_->setToolTip(tr("Stop after the current image"));
  progress_ = new QProgressBar(run_row_);
  progress_->setRange(0, 1);
  progress_->setValue(0);
  row->addWidget(run_button_);
  row->addWidget(cancel_button_);
  row->addWidget(progress_, 1);
  connect(run_button_, &QPushButton::clicked, this, [this] { run(); });
  connect(cancel_button_, &QPushButton::clicked, this, [this] { cancel(); });
  connect(watcher_, &QFutureWatcherBase::progressRangeChanged, progress_, &QProgressBar::setRange);
  connect(watcher_, &QFutureWatcherBase::progressValueChanged, progress_, &QProgressBar::setValue);

  result_box_ = new QGroupBox(tr("Result"), this);
  auto* result_layout = new QGridLayout(result_box_);
  quality_label_ = new QLabel(tr("no calibration yet"), result_box_);
  quality_label_->setWordWrap(true);
  quality_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  report_ = new QPlainTextEdit(result_box_);
  report_->setReadOnly(true);
  report_->setFont(QFont(QStringLiteral("monospace")));
  report_->setLineWrapMode(QPlainTextEdit::NoWrap);
  report_->setMinimumHeight(90);
  report_->setToolTip(tr("The calibration report (the same text as seampilot-cli calibrate prints)"));
  save_button_ = new QPushButton(tr("Save…"), result_box_);
  save_button_->setObjectName(QStringLiteral("savePage"));
  save_button_->setToolTip(tr("Write the files of seampilot-cli calibrate into a folder"));
  connect(save_button_, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Save the calibration into"));
    if (!dir.isEmpty()) save(dir);
  });
  auto* close = new QPushButton(tr("Close"), result_box_);
  connect(close, &QPushButton::clicked, this, &CalibrationPage::closeRequested);
  result_layout->addWidget(quality_label_, 0, 0);
  result_layout->addWidget(report_, 1, 0);
  auto* buttons = new QVBoxLayout();
  buttons->addWidget(save_button_);
  buttons->addWidget(close);
  buttons->addStretch(1);
  result_layout->addLayout(buttons, 0, 1, 2, 1);
  result_layout->setColumnStretch(0, 1);

  message_label_ = new QLabel(this);
  message_label_->setWordWrap(true);
  message_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  save_button_->setEnabled(false);
  cancel_button_->setEnabled(false);
}

CalibrationPage::~CalibrationPage() {
  if (watcher_->isRunning()) {
    cancel_flag_->store(true);
    watcher_->cancel();
    watcher_->waitForFinished();
  }
}

void CalibrationPage::setRunText(const QString& text) {
  run_button_->setText(text);
}

bool CalibrationPage::run() {
  if (isBusy()) {
    report(tr("a calibration is already running"), true);
    return false;
  }
  Job job = prepare();
  if (!job) return false;
  cancel_flag_ = std::make_shared<std::atomic<bool>>(false);
  busy_ = true;  // until onFinished has shown the outcome (the watcher's signal comes later)
  setBusy(true);
  progress_->setRange(0, 0);
  auto cancel = cancel_flag_;
  watcher_->setFuture(QtConcurrent::run([job = std::move(job), cancel](QPromise<PageOutcomePtr>& promise) {
    PageJob context(promise, cancel);
    PageOutcomePtr outcome;
    try {
      outcome = job(context);
    } catch (const std::exception& error) {
      // A broken contract deep in a library must not take the dialog down.
      outcome = std::make_shared<PageOutcome>();
      outcome->error = QObject::tr("internal error: %1").arg(QString::fromUtf8(error.what()));
    }
    if (outcome && context.cancelled()) outcome->cancelled = true;
    promise.addResult(outcome);
  }));
  return true;
}

void CalibrationPage::cancel() {
  if (!isBusy()) return;
  cancel_flag_->store(true);
  watcher_->cancel();
  report(tr("cancelling after the current image…"), false);
}

bool CalibrationPage::isBusy() const {
  return busy_ || watcher_->isRunning();
}

bool CalibrationPage::waitUntilIdle(int timeout_ms) {
  QElapsedTimer timer;
  timer.start();
  // finished() is delivered through the event loop, so wait for the button state it sets too.
  while (isBusy() || !run_button_->isEnabled()) {
    if (timer.elapsed() > timeout_ms) return false;
    QEventLoop loop;
    QTimer::singleShot(10, &loop, &QEventLoop::quit);
    loop.exec();
  }
  return hasResult() && !last_failed_;
}

bool CalibrationPage::runAndWait(int timeout_ms) {
  if (!run()) return false;
  return waitUntilIdle(timeout_ms);
}

void CalibrationPage::onFinished() {
  progress_->setRange(0, 1);
  progress_->setValue(1);
  const QFuture<PageOutcomePtr> future = watcher_->future();
  PageOutcomePtr outcome;
  if (!future.isCanceled() && future.resultCount() > 0) outcome = future.result();
  bool ok = false;
  if (!outcome || outcome->cancelled) {
    report(tr("cancelled: the previous result is kept"), false);
  } else {
    ok = accept(outcome);
  }
  busy_ = false;
  setBusy(false);
  Q_EMIT calibrationFinished(ok);
}

void CalibrationPage::setBusy(bool busy) {
  run_button_->setEnabled(!busy);
  cancel_button_->setEnabled(busy);
  save_button_->setEnabled(!busy && hasResult());
}

QString CalibrationPage::qualityText() const {
  return quality_label_->text();
}

QString CalibrationPage::reportText() const {
  return report_->toPlainText();
}

void CalibrationPage::report(const QString& message, bool failed) {
  last_message_ = message;
  last_failed_ = failed;
  message_label_->setText(failed ? tr("<b>Error:</b> %1").arg(message.toHtmlEscaped()) : message.toHtmlEscaped());
  message_label_->setStyleSheet(failed ? QStringLiteral("color: #b00020;") : QString());
}

void CalibrationPage::showVerdict(const CalibrationQuality& quality) {
  quality_ = quality;
  quality_label_->setText(verdictHtml(quality));
}

void CalibrationPage::clearVerdict() {
  quality_ = CalibrationQuality{};
  quality_label_->setText(tr("no calibration"));
  report_->clear();
}

void CalibrationPage::setReportText(const QString& text) {
  report_->setPlainText(text);
}

bool CalibrationPage::saveInto(const QString& dir, const std::function<Status(const fs::path&)>& write,
                               const QString& written) {
  if (isBusy()) {
    report(tr("a calibration is running: save when it is done"), true);
    return false;
  }
  if (!hasResult()) {
    report(tr("nothing to save: run a calibration first"), true);
    return false;
  }
  if (dir.trimmed().isEmpty()) {
    report(tr("choose a folder to save into"), true);
    return false;
  }
  const fs::path folder(dir.toStdString());
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) {
    report(tr("%1: cannot create the folder: %2").arg(dir, QString::fromStdString(error.message())), true);
    return false;
  }
  if (Status status = write(folder); !status) {
    report(QString::fromStdString(status.message()), true);
    return false;
  }
  report(tr("wrote %1 into %2").arg(written, dir), false);
  return true;
}

}  // namespace seampilot::gui
