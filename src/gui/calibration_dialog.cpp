#include "seampilot/gui/calibration_dialog.h"

#include <QBarCategoryAxis>
#include <QBarSeries>
#include <QBarSet>
#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QDir>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QFileDialog>
#include <QFileInfo>
#include <QFont>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QImage>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QPainter>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPromise>
#include <QPushButton>
#include <QSplitter>
#include <QStackedWidget>
#include <QTimer>
#include <QVBoxLayout>
#include <QValueAxis>
#include <QtConcurrent>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/image_file.h"
#include "seampilot/gui/dlt_page.h"
#include "seampilot/gui/hand_eye_page.h"
#include "seampilot/gui/psvs_page.h"

namespace seampilot::gui {
namespace {

namespace fs = std::filesystem;

// Thresholds of the verdict (docs/calibration.md, "GUI").
constexpr double kGoodRmsPx = 0.5;
constexpr double kBadRmsPx = 1.0;
constexpr double kGoodEpipolarPx = 0.5;
constexpr double kBadEpipolarPx = 1.0;
constexpr double kOutlierViewFactor = 2.5;  // worst view against the median view
constexpr double kOutlierViewFloorPx = 0.3;
constexpr int kFewViews = 6;
constexpr double kGoodCoverage = 0.5;  // share of the grid cells holding a corner
constexpr double kBadCoverage = 0.25;
constexpr double kFocalSigmaShare = 0.01;  // 1-sigma of fx against fx

using Level = CalibrationQuality::Level;

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

void judgeRms(CalibrationQuality& quality, const QString& what, double rms) {
  if (rms > kBadRmsPx) {
    worsen(quality, Level::kBad,
           QObject::tr("%1 %2 px is above %3 px: corners are not where the model puts them (blurred or moved "
                       "images, wrong board size, too few distortion terms)")
               .arg(what)
               .arg(rms, 0, 'f', 3)
               .arg(kBadRmsPx));
  } else if (rms > kGoodRmsPx) {
    worsen(quality, Level::kMarginal,
           QObject::tr("%1 %2 px is above %3 px").arg(what).arg(rms, 0, 'f', 3).arg(kGoodRmsPx));
  }
}

void judgeViews(CalibrationQuality& quality, const std::vector<std::string>& names, const std::vector<double>& rms) {
  if (static_cast<int>(rms.size()) < kFewViews) {
    worsen(
        quality, Level::kMarginal,
        QObject::tr("only %1 views: take 10 to 20 with the board tilted and near the image corners").arg(rms.size()));
  }
  const double typical = median(rms);
  for (std::size_t i = 0; i < rms.size(); ++i) {
    if (rms[i] > kOutlierViewFactor * typical && rms[i] > kOutlierViewFloorPx) {
      worsen(quality, Level::kMarginal,
             QObject::tr("view %1: %2 px, %3 x the median view: drop it and recalibrate")
                 .arg(QString::fromStdString(names[i]))
                 .arg(rms[i], 0, 'f', 3)
                 .arg(rms[i] / typical, 0, 'f', 1));
    }
  }
}

void judgeCamera(CalibrationQuality& quality, const QString& camera, const IntrinsicsCalibration& calibration) {
  const double cells = calibration.coverage.cell_fraction;
  const QString coverage_reason =
      QObject::tr(
          "%1: corners cover %2 % of the image grid (cells of %3 x %4): distortion is extrapolated where "
          "no corner was seen; add views with the board near the edges")
          .arg(camera)
          .arg(100.0 * cells, 0, 'f', 0)
          .arg(calibration.coverage.grid_cols)
          .arg(calibration.coverage.grid_rows);
  if (cells < kBadCoverage) {
    worsen(quality, Level::kBad, coverage_reason);
  } else if (cells < kGoodCoverage) {
    worsen(quality, Level::kMarginal, coverage_reason);
  }
  if (calibration.std_deviations.size() >= 1 && calibration.camera.fx > 0) {
    const double sigma = calibration.std_deviations[0];
    if (sigma > kFocalSigmaShare * calibration.camera.fx) {
      worsen(quality, Level::kMarginal,
             QObject::tr("%1: fx is uncertain by %2 px (1 sigma, %3 %): more tilted views pin it down")
                 .arg(camera)
                 .arg(sigma, 0, 'f', 1)
                 .arg(100.0 * sigma / calibration.camera.fx, 0, 'f', 1));
    }
  }
}

Result<BoardDetection> detectFile(const QString& file, const BoardSpec& board) {
  const std::string path = file.toStdString();
  const auto image = readImageFile(path, cv::IMREAD_GRAYSCALE);
  if (!image) return image.status();
  auto detection = detectBoard(*image, board);
  if (!detection) return Status::error(path + ": " + detection.message());
  return detection;
}

bool isDropped(const CalibrationOutcome& outcome, const std::string& name) {
  return outcome.dropped.contains(QString::fromStdString(name));
}

// The solve on the kept detections, without the dropped views.
void solve(CalibrationOutcome& outcome) {
  outcome.intrinsics.reset();
  outcome.stereo.reset();
  if (outcome.mode == CalibrationMode::kIntrinsics) {
    std::vector<CalibrationView> views;
    for (const auto& view : outcome.mono_views) {
      if (!isDropped(outcome, view.name)) views.push_back(view);
    }
    auto result = calibrateIntrinsics(outcome.board, views);
    if (!result) {
      outcome.error = QString::fromStdString(result.message());
      return;
    }
    outcome.intrinsics = std::move(*result);
  } else {
    std::vector<StereoView> views;
    for (const auto& view : outcome.stereo_views) {
      if (!isDropped(outcome, view.name)) views.push_back(view);
    }
    auto result = calibrateStereo(outcome.board, views);
    if (!result) {
      outcome.error = QString::fromStdString(result.message());
      return;
    }
    outcome.stereo = std::move(*result);
  }
}

CalibrationOutcome work(QPromise<CalibrationOutcome>& promise, CalibrationOutcome outcome, bool detect,
                        const std::shared_ptr<std::atomic<bool>>& cancel) {
  auto cancelled = [&] { return promise.isCanceled() || cancel->load(); };
  if (detect) {
    QString error;
    const QStringList left = outcome.left_files;
    const QStringList right = outcome.right_files;
    outcome.left_files = expandImagePatterns(left, QObject::tr("images"), error);
    if (error.isEmpty() && outcome.mode == CalibrationMode::kStereo) {
      outcome.right_files = expandImagePatterns(right, QObject::tr("right images"), error);
    }
    if (!error.isEmpty()) {
      outcome.error = error;
      return outcome;
    }
    const bool stereo = outcome.mode == CalibrationMode::kStereo;
    if (stereo && outcome.left_files.size() != outcome.right_files.size()) {
      outcome.error = QObject::tr(
                          "%1 left images but %2 right: pairs are formed in sorted order, so the counts "
                          "must match")
                          .arg(outcome.left_files.size())
                          .arg(outcome.right_files.size());
      return outcome;
    }
    const int count = static_cast<int>(outcome.left_files.size());
    promise.setProgressRange(0, (stereo ? 2 : 1) * count + 1);
    int done = 0;
    for (int i = 0; i < count; ++i) {
      if (cancelled()) {
        outcome.cancelled = true;
        return outcome;
      }
      const QString& left_file = outcome.left_files[i];
      auto left_detection = detectFile(left_file, outcome.board);
      if (!left_detection) {
        outcome.error = QString::fromStdString(left_detection.message());
        return outcome;
      }
      promise.setProgressValue(++done);
      const std::string left_name = QFileInfo(left_file).fileName().toStdString();
      if (!stereo) {
        outcome.mono_views.push_back({left_name, *left_detection});
        continue;
      }
      const QString& right_file = outcome.right_files[i];
      auto right_detection = detectFile(right_file, outcome.board);
      if (!right_detection) {
        outcome.error = QString::fromStdString(right_detection.message());
        return outcome;
      }
      promise.setProgressValue(++done);
      outcome.stereo_views.push_back(
          {left_name + " | " + QFileInfo(right_file).fileName().toStdString(), *left_detection, *right_detection});
    }
  }
  if (cancelled()) {
    outcome.cancelled = true;
    return outcome;
  }
  solve(outcome);
  promise.setProgressValue(promise.future().progressMaximum());
  return outcome;
}

// The image with the detected points: rows joined in rainbow colours (as
// cv::drawChessboardCorners), corner 0 ringed so the numbering can be checked.
QImage overlayImage(const QString& file, const BoardDetection& detection, const BoardSpec& board,
                    const QString& caption) {
  QImage image(file);
  if (image.isNull()) {
    image = QImage(640, 480, QImage::Format_RGB32);
    image.fill(Qt::darkGray);
  }
  image = image.convertToFormat(QImage::Format_RGB32);
  QPainter painter(&image);
  painter.setRenderHint(QPainter::Antialiasing);
  const double scale = std::max(1.0, image.width() / 640.0);
  if (detection.found && static_cast<int>(detection.image_points.size()) == board.pointCount()) {
    for (int r = 0; r < board.rows; ++r) {
      const QColor colour = QColor::fromHsvF(0.8 * r / std::max(1, board.rows - 1), 1.0, 0.95);
      painter.setPen(QPen(colour, 1.5 * scale));
      for (int c = 0; c < board.cols; ++c) {
        const cv::Point2f& p = detection.image_points[static_cast<std::size_t>(r * board.cols + c)];
        const QPointF point(p.x + 0.5, p.y + 0.5);  // pixel centres are integer in OpenCV
        if (c > 0) {
          const cv::Point2f& q = detection.image_points[static_cast<std::size_t>(r * board.cols + c - 1)];
          painter.drawLine(QPointF(q.x + 0.5, q.y + 0.5), point);
        }
        painter.drawEllipse(point, 4 * scale, 4 * scale);
      }
    }
    const cv::Point2f& first = detection.image_points.front();
    painter.setPen(QPen(Qt::white, 2.5 * scale));
    painter.drawEllipse(QPointF(first.x + 0.5, first.y + 0.5), 9 * scale, 9 * scale);
  }
  QFont font = painter.font();
  font.setPixelSize(static_cast<int>(16 * scale));
  font.setBold(true);
  painter.setFont(font);
  const QString text = detection.found ? caption : caption + QObject::tr(": board not found");
  const QRect box(8, 8, painter.fontMetrics().horizontalAdvance(text) + 12, painter.fontMetrics().height() + 6);
  painter.fillRect(box, QColor(0, 0, 0, 160));
  painter.setPen(detection.found ? Qt::white : QColor(255, 120, 120));
  painter.drawText(box, Qt::AlignCenter, text);
  return image;
}

QImage sideBySide(const QImage& left, const QImage& right) {
  const int gap = 8;
  QImage both(left.width() + gap + right.width(), std::max(left.height(), right.height()), QImage::Format_RGB32);
  both.fill(Qt::white);
  QPainter painter(&both);
  painter.drawImage(0, 0, left);
  painter.drawImage(left.width() + gap, 0, right);
  return both;
}

// Grid cells shaded by their corner count (empty cells red), every used corner as a dot.
QImage coverageImage(const IntrinsicsCalibration& calibration, const QString& caption) {
  const int width = std::max(1, calibration.camera.width);
  const int height = std::max(1, calibration.camera.height);
  const double scale = 320.0 / width;
  QImage image(320, std::max(1, static_cast<int>(std::lround(height * scale))), QImage::Format_RGB32);
  image.fill(Qt::white);
  QPainter painter(&image);
  const Coverage& coverage = calibration.coverage;
  int most = 1;
  for (int r = 0; r < coverage.cell_counts.rows; ++r) {
    for (int c = 0; c < coverage.cell_counts.cols; ++c) most = std::max(most, coverage.cell_counts.at<int>(r, c));
  }
  const double cell_w = image.width() / static_cast<double>(std::max(1, coverage.grid_cols));
  const double cell_h = image.height() / static_cast<double>(std::max(1, coverage.grid_rows));
  for (int r = 0; r < coverage.cell_counts.rows; ++r) {
    for (int c = 0; c < coverage.cell_counts.cols; ++c) {
      const int count = coverage.cell_counts.at<int>(r, c);
      const QRectF cell(c * cell_w, r * cell_h, cell_w, cell_h);
      const QColor fill = count == 0 ? QColor(255, 205, 205)
                                     : QColor::fromHsvF(0.33, 0.15 + 0.6 * count / static_cast<double>(most), 0.95);
      painter.fillRect(cell, fill);
      painter.setPen(QColor(160, 160, 160));
      painter.drawRect(cell);
    }
  }
  painter.setRenderHint(QPainter::Antialiasing);
  painter.setPen(Qt::NoPen);
  painter.setBrush(QColor(0, 60, 160));
  for (const auto& view : calibration.image_points) {
    for (const auto& p : view) painter.drawEllipse(QPointF(p.x * scale, p.y * scale), 1.2, 1.2);
  }
  painter.setPen(Qt::black);
  painter.drawText(QRectF(4, 2, image.width() - 8, 18), Qt::AlignLeft, caption);
  return image;
}

QString nameOf(const CalibrationOutcome& outcome, int row) {
  return QString::fromStdString(outcome.mode == CalibrationMode::kIntrinsics
                                    ? outcome.mono_views[static_cast<std::size_t>(row)].name
                                    : outcome.stereo_views[static_cast<std::size_t>(row)].name);
}

int viewCount(const CalibrationOutcome& outcome) {
  return static_cast<int>(outcome.mode == CalibrationMode::kIntrinsics ? outcome.mono_views.size()
                                                                       : outcome.stereo_views.size());
}

}  // namespace

CalibrationQuality judgeIntrinsics(const IntrinsicsCalibration& calibration) {
  CalibrationQuality quality;
  judgeRms(quality, QObject::tr("RMS reprojection error"), calibration.rms_px);
  judgeViews(quality, calibration.view_names, calibration.per_view_rms_px);
  judgeCamera(quality, QObject::tr("camera"), calibration);
  return quality;
}

CalibrationQuality judgeStereo(const StereoCalibration& calibration) {
  CalibrationQuality quality;
  judgeRms(quality, QObject::tr("stereo RMS"), calibration.rms_px);
  const double epipolar = calibration.average_epipolar_error_px;
  if (epipolar > kBadEpipolarPx) {
    worsen(quality, Level::kBad,
           QObject::tr("average epipolar error %1 px is above %2 px: matched points miss each other's epipolar "
                       "line (rectified rows will not agree)")
               .arg(epipolar, 0, 'f', 3)
               .arg(kBadEpipolarPx));
  } else if (epipolar > kGoodEpipolarPx) {
    worsen(quality, Level::kMarginal,
           QObject::tr("average epipolar error %1 px is above %2 px").arg(epipolar, 0, 'f', 3).arg(kGoodEpipolarPx));
  }
  std::vector<std::string> names;
  std::vector<double> rms;
  for (const auto& pair : calibration.pairs) {
    names.push_back(pair.name);
    rms.push_back(std::sqrt(0.5 * (pair.left_rms_px * pair.left_rms_px + pair.right_rms_px * pair.right_rms_px)));
  }
  judgeViews(quality, names, rms);
  judgeCamera(quality, QObject::tr("left camera"), calibration.left_mono);
  judgeCamera(quality, QObject::tr("right camera"), calibration.right_mono);
  if (calibration.rms_px > StereoOptions{}.explain_ratio * calibration.mono_rms_px) {
    // The core's explanation: which pairs, which parameters.
    QString why;
    for (const auto& line : calibration.explanation) why += QLatin1Char(' ') + QString::fromStdString(line);
    worsen(quality, Level::kMarginal,
           QObject::tr("stereo RMS %1 px is more than %2 x the mono RMS %3 px:%4")
               .arg(calibration.rms_px, 0, 'f', 3)
               .arg(StereoOptions{}.explain_ratio)
               .arg(calibration.mono_rms_px, 0, 'f', 3)
               .arg(why));
  }
  return quality;
}

CalibrationDialog::CalibrationDialog(QWidget* parent) : QDialog(parent) {
  setWindowTitle(tr("Calibration"));
  cancel_flag_ = std::make_shared<std::atomic<bool>>(false);
  watcher_ = new QFutureWatcher<CalibrationOutcome>(this);
  connect(watcher_, &QFutureWatcherBase::finished, this, [this] { onWorkerFinished(); });
  buildUi();
  setBoard(QStringLiteral("chessboard:9x6:25"));
  updateModeWidgets();
  setBusy(false);
  resize(1280, 860);
}

CalibrationDialog::~CalibrationDialog() {
  if (watcher_->isRunning()) {
    cancel_flag_->store(true);
    watcher_->cancel();
    watcher_->waitForFinished();
  }
}

void CalibrationDialog::buildUi() {
  auto* outer = new QVBoxLayout(this);
  auto* mode_row = new QHBoxLayout();
  mode_box_ = new QComboBox(this);
  mode_box_->setObjectName(QStringLiteral("calibrationMode"));
  mode_box_->addItem(tr("Camera intrinsics (one camera, Zhang)"));
  mode_box_->addItem(tr("Stereo rig (two cameras)"));
  mode_box_->addItem(tr("Hand-eye F_T_C (camera on the robot's flange)"));
  mode_box_->addItem(tr("DLT target rig (seed 001)"));
  mode_box_->addItem(tr("PSVS (one camera, mirrors)"));
  mode_box_->setToolTip(tr("What to calibrate; each writes the files of seampilot-cli calibrate"));
  connect(mode_box_, &QComboBox::currentIndexChanged, this, [this] { updateModeWidgets(); });
  mode_row->addWidget(new QLabel(tr("Calibrate"), this));
  mode_row->addWidget(mode_box_, 1);
  outer->addLayout(mode_row);
  stack_ = new QStackedWidget(this);
  outer->addWidget(stack_, 1);
  auto* classic = new QWidget(stack_);
  auto* layout = new QVBoxLayout(classic);
  layout->setContentsMargins(0, 0, 0, 0);

  // Inputs.
  auto* inputs = new QGroupBox(tr("Images and board"), this);
  auto* form = new QGridLayout(inputs);

  auto add_images = [this, inputs, form](int row, QLabel*& label, QLineEdit*& edit, QPushButton** browse_out) {
    label = new QLabel(inputs);
    edit = new QLineEdit(inputs);
    edit->setPlaceholderText(tr("files or patterns separated by ';', e.g. cal/left*.jpg"));
    edit->setToolTip(
        tr("Image files or shell-style patterns (* ? [..]), separated by ';'. Stereo pairs are "
           "formed in sorted order."));
    auto* browse = new QPushButton(tr("Choose…"), inputs);
    browse->setToolTip(tr("Choose image files"));
    QLineEdit* target = edit;
    connect(browse, &QPushButton::clicked, this, [this, target] {
      const QStringList files = QFileDialog::getOpenFileNames(
          this, tr("Choose images"), QString(), tr("Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff);;All files (*)"));
      if (!files.isEmpty()) target->setText(files.join(QStringLiteral("; ")));
    });
    form->addWidget(label, row, 0);
    form->addWidget(edit, row, 1);
    form->addWidget(browse, row, 2);
    if (browse_out) *browse_out = browse;
  };
  add_images(1, left_label_, left_edit_, nullptr);
  add_images(2, right_label_, right_edit_, &right_browse_);

  board_edit_ = new QLineEdit(inputs);
  board_edit_->setToolTip(
      tr("chessboard:COLSxROWS:SQUARE_MM (inner corners), circles:COLSxROWS:SPACING_MM, "
         "acircles:COLSxROWS:SPACING_MM"));
  connect(board_edit_, &QLineEdit::textChanged, this, [this] { validateBoard(); });
  board_message_ = new QLabel(inputs);
  board_message_->setWordWrap(true);
  form->addWidget(new QLabel(tr("Board"), inputs), 3, 0);
  form->addWidget(board_edit_, 3, 1);
  form->addWidget(board_message_, 4, 1, 1, 2);

  auto* run_row = new QHBoxLayout();
  run_button_ = new QPushButton(tr("Detect and calibrate"), inputs);
  run_button_->setObjectName(QStringLiteral("runCalibration"));
  run_button_->setDefault(true);
  cancel_button_ = new QPushButton(tr("Cancel"), inputs);
  cancel_button_->setToolTip(tr("Stop after the current image"));
  progress_ = new QProgressBar(inputs);
  progress_->setRange(0, 1);
  progress_->setValue(0);
  run_row->addWidget(run_button_);
  run_row->addWidget(cancel_button_);
  run_row->addWidget(progress_, 1);
  form->addLayout(run_row, 5, 0, 1, 3);
  form->setColumnStretch(1, 1);
  connect(run_button_, &QPushButton::clicked, this, [this] { run(); });
  connect(cancel_button_, &QPushButton::clicked, this, [this] { cancel(); });
  connect(watcher_, &QFutureWatcherBase::progressRangeChanged, progress_, &QProgressBar::setRange);
  connect(watcher_, &QFutureWatcherBase::progressValueChanged, progress_, &QProgressBar::setValue);
  layout->addWidget(inputs);

  // Results: views | overlay | coverage + chart.
  auto* splitter = new QSplitter(Qt::Horizontal, this);
  auto* views_box = new QGroupBox(tr("Views"), splitter);
  auto* views_layout = new QVBoxLayout(views_box);
  view_list_ = new QListWidget(views_box);
  view_list_->setToolTip(
      tr("Every view with its reprojection error; views without the board and dropped views "
         "are greyed"));
  connect(view_list_, &QListWidget::currentRowChanged, this, [this](int row) { showView(row); });
  drop_button_ = new QPushButton(tr("Drop this view and recalibrate"), views_box);
  drop_button_->setObjectName(QStringLiteral("dropView"));
  connect(drop_button_, &QPushButton::clicked, this, [this] {
    const int row = view_list_->currentRow();
    if (row >= 0 && row < viewCount(outcome_)) dropViews({nameOf(outcome_, row)});
  });
  views_layout->addWidget(view_list_);
  views_layout->addWidget(drop_button_);

  auto* overlay_box = new QGroupBox(tr("Detections"), splitter);
  auto* overlay_layout = new QVBoxLayout(overlay_box);
  overlay_ = new PictureView(tr("Choose images and run: the detected corners are drawn here"), overlay_box);
  overlay_->setMinimumSize(480, 200);
  overlay_layout->addWidget(overlay_);

  auto* right_column = new QWidget(splitter);
  auto* right_layout = new QVBoxLayout(right_column);
  right_layout->setContentsMargins(0, 0, 0, 0);
  auto* coverage_box = new QGroupBox(tr("Coverage of the image"), right_column);
  auto* coverage_layout = new QVBoxLayout(coverage_box);
  coverage_ = new PictureView(tr("(no calibration)"), coverage_box);
  coverage_->setMinimumSize(320, 120);
  coverage_text_ = new QLabel(coverage_box);
  coverage_text_->setToolTip(
      tr("Share of the grid cells holding a detected corner, and of the image inside at "
         "least one board outline (empty cells are red)"));
  coverage_layout->addWidget(coverage_, 1);
  coverage_layout->addWidget(coverage_text_);
  right_layout->addWidget(coverage_box, 1);
  chart_view_ =
      makeResultChart(tr("Reprojection error per view"), QStringLiteral("errorChart"), right_column, QSize(320, 220));
  chart_view_->chart()->legend()->hide();
  right_layout->addWidget(chart_view_, 1);
  splitter->addWidget(views_box);
  splitter->addWidget(overlay_box);
  splitter->addWidget(right_column);
  splitter->setStretchFactor(0, 0);
  splitter->setStretchFactor(1, 3);
  splitter->setStretchFactor(2, 2);
  splitter->setSizes({260, 620, 400});
  layout->addWidget(splitter, 1);

  // Result, verdict, save.
  auto* result_box = new QGroupBox(tr("Result"), this);
  auto* result_layout = new QGridLayout(result_box);
  rms_label_ = new QLabel(tr("no calibration yet"), result_box);
  rms_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  QFont bold = rms_label_->font();
  bold.setBold(true);
  rms_label_->setFont(bold);
  quality_label_ = new QLabel(result_box);
  quality_label_->setWordWrap(true);
  quality_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  parameters_ = new QPlainTextEdit(result_box);
  parameters_->setReadOnly(true);
  parameters_->setFont(QFont(QStringLiteral("monospace")));
  parameters_->setLineWrapMode(QPlainTextEdit::NoWrap);
  parameters_->setMinimumHeight(110);
  parameters_->setToolTip(tr("The calibration report (the same text as seampilot-cli calibrate prints)"));
  save_button_ = new QPushButton(tr("Save…"), result_box);
  save_button_->setObjectName(QStringLiteral("saveCalibration"));
  save_button_->setToolTip(tr("Write the files of seampilot-cli calibrate into a folder"));
  connect(save_button_, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Save the calibration into"));
    if (!dir.isEmpty()) save(dir);
  });
  auto* close = new QPushButton(tr("Close"), result_box);
  connect(close, &QPushButton::clicked, this, &QDialog::reject);
  result_layout->addWidget(rms_label_, 0, 0);
  result_layout->addWidget(quality_label_, 1, 0);
  result_layout->addWidget(parameters_, 2, 0);
  auto* buttons = new QVBoxLayout();
  buttons->addWidget(save_button_);
  buttons->addWidget(close);
  buttons->addStretch(1);
  result_layout->addLayout(buttons, 0, 1, 3, 1);
  result_layout->setColumnStretch(0, 1);
  layout->addWidget(result_box);

  message_label_ = new QLabel(this);
  message_label_->setWordWrap(true);
  message_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  layout->addWidget(message_label_);

  stack_->addWidget(classic);
  hand_eye_page_ = new HandEyePage(stack_);
  dlt_page_ = new DltPage(stack_);
  psvs_page_ = new PsvsPage(stack_);
  for (CalibrationPage* page : {static_cast<CalibrationPage*>(hand_eye_page_), static_cast<CalibrationPage*>(dlt_page_),
                                static_cast<CalibrationPage*>(psvs_page_)}) {
    stack_->addWidget(page);
    connect(page, &CalibrationPage::closeRequested, this, &QDialog::reject);
    connect(page, &CalibrationPage::calibrationFinished, this, &CalibrationDialog::calibrationFinished);
  }
}

CalibrationPage* CalibrationDialog::currentPage() const {
  switch (mode()) {
    case CalibrationMode::kHandEye:
      return hand_eye_page_;
    case CalibrationMode::kDlt:
      return dlt_page_;
    case CalibrationMode::kPsvs:
      return psvs_page_;
    default:
      return nullptr;
  }
}

void CalibrationDialog::setMode(CalibrationMode mode) {
  mode_box_->setCurrentIndex(static_cast<int>(mode));
  updateModeWidgets();
}

CalibrationMode CalibrationDialog::mode() const {
  return static_cast<CalibrationMode>(std::max(0, mode_box_->currentIndex()));
}

void CalibrationDialog::updateModeWidgets() {
  const int index = static_cast<int>(mode());
  stack_->setCurrentIndex(index <= static_cast<int>(CalibrationMode::kStereo) ? 0 : index - 1);
  const bool stereo = mode() == CalibrationMode::kStereo;
  left_label_->setText(stereo ? tr("Left images") : tr("Images"));
  right_label_->setText(tr("Right images"));
  right_label_->setVisible(stereo);
  right_edit_->setVisible(stereo);
  right_browse_->setVisible(stereo);
}

void CalibrationDialog::setImages(const QStringList& left, const QStringList& right) {
  left_edit_->setText(left.join(QStringLiteral("; ")));
  right_edit_->setText(right.join(QStringLiteral("; ")));
  if (!right.isEmpty()) setMode(CalibrationMode::kStereo);
}

void CalibrationDialog::setBoard(const QString& spec) {
  board_edit_->setText(spec);
  validateBoard();
}

QString CalibrationDialog::boardProblem() const {
  auto board = parseBoardSpec(board_edit_->text().trimmed().toStdString());
  return board ? QString() : QString::fromStdString(board.message());
}

void CalibrationDialog::validateBoard() {
  const QString problem = boardProblem();
  if (problem.isEmpty()) {
    auto board = parseBoardSpec(board_edit_->text().trimmed().toStdString());
    board_message_->setText(tr("%1 x %2 points, %3 mm apart (grid %4 x %5 mm)")
                                .arg(board->cols)
                                .arg(board->rows)
                                .arg(board->square_mm)
                                .arg(board->gridWidthMm())
                                .arg(board->gridHeightMm()));
    board_message_->setStyleSheet(QString());
    board_edit_->setStyleSheet(QString());
  } else {
    board_message_->setText(problem);
    board_message_->setStyleSheet(QStringLiteral("color: #b00020;"));
    board_edit_->setStyleSheet(QStringLiteral("QLineEdit { border: 1px solid #b00020; }"));
  }
}

bool CalibrationDialog::run() {
  if (CalibrationPage* page = currentPage()) return page->run();
  if (isBusy()) {
    report(tr("a calibration is already running"), true);
    return false;
  }
  auto board = parseBoardSpec(board_edit_->text().trimmed().toStdString());
  if (!board) {
    report(tr("board: %1").arg(QString::fromStdString(board.message())), true);
    return false;
  }
  CalibrationOutcome input;
  input.mode = mode();
  input.board = *board;
  input.left_files = splitFileList(left_edit_->text());
  input.right_files = splitFileList(right_edit_->text());
  if (input.left_files.isEmpty() || (input.mode == CalibrationMode::kStereo && input.right_files.isEmpty())) {
    report(
        input.mode == CalibrationMode::kStereo ? tr("choose the left and the right images") : tr("choose the images"),
        true);
    return false;
  }
  report(tr("detecting the board…"), false);
  startWorker(std::move(input), true);
  return true;
}

void CalibrationDialog::startWorker(CalibrationOutcome input, bool detect) {
  cancel_flag_ = std::make_shared<std::atomic<bool>>(false);
  setBusy(true);
  progress_->setRange(0, 0);
  auto cancel = cancel_flag_;
  watcher_->setFuture(
      QtConcurrent::run([input = std::move(input), detect, cancel](QPromise<CalibrationOutcome>& promise) mutable {
        promise.addResult(work(promise, std::move(input), detect, cancel));
      }));
}

void CalibrationDialog::cancel() {
  if (CalibrationPage* page = currentPage()) return page->cancel();
  if (!isBusy()) return;
  cancel_flag_->store(true);
  watcher_->cancel();
  report(tr("cancelling after the current image…"), false);
}

bool CalibrationDialog::isBusy() const {
  if (CalibrationPage* page = currentPage()) return page->isBusy();
  return watcher_->isRunning();
}

bool CalibrationDialog::waitUntilIdle(int timeout_ms) {
  if (CalibrationPage* page = currentPage()) return page->waitUntilIdle(timeout_ms);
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

bool CalibrationDialog::runAndWait(int timeout_ms) {
  if (!run()) return false;
  return waitUntilIdle(timeout_ms);
}

void CalibrationDialog::onWorkerFinished() {
  setBusy(false);
  progress_->setValue(progress_->maximum());
  const QFuture<CalibrationOutcome> future = watcher_->future();
  if (future.isCanceled() || future.resultCount() == 0) {
    report(tr("cancelled: the previous result is kept"), false);
    Q_EMIT calibrationFinished(false);
    return;
  }
  CalibrationOutcome outcome = future.result();
  if (outcome.cancelled) {
    report(tr("cancelled: the previous result is kept"), false);
    Q_EMIT calibrationFinished(false);
    return;
  }
  if (!outcome.error.isEmpty() && viewCount(outcome) == 0) {
    // Nothing detected (a file could not be read, a pattern matched nothing): keep what is shown.
    report(outcome.error, true);
    Q_EMIT calibrationFinished(false);
    return;
  }
  // Detections are shown even when the solve failed (too few views: which ones lack the board).
  outcome_ = std::move(outcome);
  showOutcome();
  if (!outcome_.error.isEmpty()) {
    report(outcome_.error, true);
    Q_EMIT calibrationFinished(false);
    return;
  }
  QString done = tr("calibrated on %1 views").arg(usedViewNames().size());
  if (!outcome_.dropped.isEmpty()) done += tr(" (dropped: %1)").arg(outcome_.dropped.join(QStringLiteral(", ")));
  QStringList missing;
  if (const auto* mono = intrinsicsResult()) {
    for (const auto& name : mono->skipped_views) missing << QString::fromStdString(name);
  } else if (const auto* stereo = stereoResult()) {
    for (const auto& name : stereo->skipped_pairs) missing << QString::fromStdString(name);
  }
  if (!missing.isEmpty()) done += tr("; board not found in: %1").arg(missing.join(QStringLiteral("; ")));
  report(done, false);
  Q_EMIT calibrationFinished(true);
}

bool CalibrationDialog::dropViews(const QStringList& names) {
  if (isBusy()) {
    report(tr("a calibration is already running"), true);
    return false;
  }
  if (viewCount(outcome_) == 0) {
    report(tr("nothing calibrated yet"), true);
    return false;
  }
  const QStringList known = viewNames();
  for (const QString& name : names) {
    if (!known.contains(name)) {
      report(tr("no view named '%1'").arg(name), true);
      return false;
    }
  }
  CalibrationOutcome input = outcome_;
  for (const QString& name : names) {
    if (!input.dropped.contains(name)) input.dropped << name;
  }
  input.error.clear();
  report(tr("recalibrating without %1…").arg(names.join(QStringLiteral(", "))), false);
  startWorker(std::move(input), false);
  return true;
}

bool CalibrationDialog::save(const QString& dir) {
  if (CalibrationPage* page = currentPage()) return page->save(dir);
  if (!hasResult()) {
    report(tr("nothing to save: run a calibration first"), true);
    return false;
  }
  const fs::path folder(dir.toStdString());
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) {
    report(tr("%1: cannot create the folder: %2").arg(dir, QString::fromStdString(error.message())), true);
    return false;
  }
  Status status = Status::ok();
  QString written;
  if (const IntrinsicsCalibration* mono = intrinsicsResult()) {
    // As `seampilot-cli calibrate intrinsics`.
    status = writeOpenCvCameraFile(folder / "camera.yml", *mono);
    if (status) status = writeRosCameraInfo(folder / "camera_info.yaml", mono->camera, "camera");
    if (status) status = writeTextFileAtomically(folder / "report.json", intrinsicsReportJson(*mono));
    if (status) status = writeTextFileAtomically(folder / "report.txt", intrinsicsReportText(*mono));
    written = QStringLiteral("camera.yml, camera_info.yaml, report.json, report.txt");
  } else {
    status = writeStereoCalibration(folder, *stereoResult());
    written = QStringLiteral("intrinsics.yml, extrinsics.yml, left.yml, right.yml, report.json, report.txt");
  }
  if (!status) {
    report(QString::fromStdString(status.message()), true);
    return false;
  }
  report(tr("wrote %1 into %2").arg(written, dir), false);
  return true;
}

bool CalibrationDialog::hasResult() const {
  return outcome_.intrinsics.has_value() || outcome_.stereo.has_value();
}

const IntrinsicsCalibration* CalibrationDialog::intrinsicsResult() const {
  return outcome_.intrinsics ? &*outcome_.intrinsics : nullptr;
}

const StereoCalibration* CalibrationDialog::stereoResult() const {
  return outcome_.stereo ? &*outcome_.stereo : nullptr;
}

QStringList CalibrationDialog::viewNames() const {
  QStringList names;
  for (int i = 0; i < viewCount(outcome_); ++i) names << nameOf(outcome_, i);
  return names;
}

QStringList CalibrationDialog::usedViewNames() const {
  QStringList names;
  if (const auto* mono = intrinsicsResult()) {
    for (const auto& name : mono->view_names) names << QString::fromStdString(name);
  } else if (const auto* stereo = stereoResult()) {
    for (const auto& pair : stereo->pairs) names << QString::fromStdString(pair.name);
  }
  return names;
}

QString CalibrationDialog::rmsText() const {
  return rms_label_->text();
}

QString CalibrationDialog::qualityText() const {
  return quality_label_->text();
}

void CalibrationDialog::selectView(int row) {
  view_list_->setCurrentRow(row);
}

void CalibrationDialog::showOutcome() {
  // Views: error per used view, why the others are not used.
  const QStringList used = usedViewNames();
  std::vector<double> errors;
  if (const auto* mono = intrinsicsResult()) {
    errors = mono->per_view_rms_px;
  } else if (const auto* stereo = stereoResult()) {
    for (const auto& pair : stereo->pairs) {
      errors.push_back(std::sqrt(0.5 * (pair.left_rms_px * pair.left_rms_px + pair.right_rms_px * pair.right_rms_px)));
    }
  }
  const int previous = std::max(0, view_list_->currentRow());
  view_list_->blockSignals(true);
  view_list_->clear();
  for (int i = 0; i < viewCount(outcome_); ++i) {
    const QString name = nameOf(outcome_, i);
    QString text = QStringLiteral("%1  %2").arg(i + 1, 2).arg(name);  // the number is the chart's label
    bool greyed = false;
    if (const auto at = used.indexOf(name); at >= 0) {
      text += tr("   %1 px").arg(errors[static_cast<std::size_t>(at)], 0, 'f', 3);
    } else if (outcome_.dropped.contains(name)) {
      text += tr("   dropped");
      greyed = true;
    } else {
      bool found = true;
      if (outcome_.mode == CalibrationMode::kIntrinsics) {
        found = outcome_.mono_views[static_cast<std::size_t>(i)].detection.found;
      } else {
        const auto& view = outcome_.stereo_views[static_cast<std::size_t>(i)];
        found = view.left.found && view.right.found;
        if (!view.left.found && !view.right.found) {
          text += tr("   board not found in either image");
        } else if (!found) {
          text += view.left.found ? tr("   board not found in the right image")
                                  : tr("   board not found in the left image");
        }
      }
      if (outcome_.mode == CalibrationMode::kIntrinsics && !found) text += tr("   board not found");
      greyed = true;
    }
    auto* item = new QListWidgetItem(text, view_list_);
    if (greyed) item->setForeground(QColor(140, 140, 140));
  }
  view_list_->blockSignals(false);
  view_list_->setCurrentRow(std::min(previous, view_list_->count() - 1));
  showView(view_list_->currentRow());

  // Numbers, verdict, report.
  if (const auto* mono = intrinsicsResult()) {
    rms_label_->setText(tr("RMS reprojection error %1 px on %2 views; fx %3 fy %4 cx %5 cy %6 px")
                            .arg(mono->rms_px, 0, 'f', 3)
                            .arg(mono->view_names.size())
                            .arg(mono->camera.fx, 0, 'f', 2)
                            .arg(mono->camera.fy, 0, 'f', 2)
                            .arg(mono->camera.cx, 0, 'f', 2)
                            .arg(mono->camera.cy, 0, 'f', 2));
    quality_ = judgeIntrinsics(*mono);
    parameters_->setPlainText(QString::fromStdString(intrinsicsReportText(*mono)));
  } else if (const auto* stereo = stereoResult()) {
    rms_label_->setText(tr("stereo RMS %1 px (mono %2 / %3 px), average epipolar error %4 px, baseline %5 mm, "
                           "%6 pairs")
                            .arg(stereo->rms_px, 0, 'f', 3)
                            .arg(stereo->left_mono.rms_px, 0, 'f', 3)
                            .arg(stereo->right_mono.rms_px, 0, 'f', 3)
                            .arg(stereo->average_epipolar_error_px, 0, 'f', 3)
                            .arg(stereo->rig.baseline(), 0, 'f', 2)
                            .arg(stereo->pairs.size()));
    quality_ = judgeStereo(*stereo);
    parameters_->setPlainText(QString::fromStdString(stereoReportText(*stereo)));
  } else {
    rms_label_->setText(tr("no calibration"));
    quality_ = CalibrationQuality{CalibrationQuality::Level::kBad, {outcome_.error}};
    parameters_->setPlainText(outcome_.error);
  }
  const char* colours[] = {"#1b7f2a", "#a86a00", "#b00020"};
  QString verdict = tr("<b style=\"color:%1\">Quality: %2</b>")
                        .arg(QString::fromLatin1(colours[static_cast<int>(quality_.level)]), quality_.word());
  if (quality_.reasons.isEmpty()) {
    verdict += tr(" — every criterion is within its threshold (docs/calibration.md, GUI).");
  } else {
    for (const QString& reason : quality_.reasons) verdict += QStringLiteral("<br>• ") + reason.toHtmlEscaped();
  }
  quality_label_->setText(verdict);
  updateChart();
  updateCoverage();
  drop_button_->setEnabled(viewCount(outcome_) > 0);
  save_button_->setEnabled(hasResult());
}

void CalibrationDialog::showView(int row) {
  if (row < 0 || row >= viewCount(outcome_)) {
    overlay_->setPicture(QImage());
    return;
  }
  const auto index = static_cast<std::size_t>(row);
  // The image is read here (a view at a time, small next to detection); detections come from the worker.
  if (outcome_.mode == CalibrationMode::kIntrinsics) {
    const auto& view = outcome_.mono_views[index];
    overlay_->setPicture(
        overlayImage(outcome_.left_files[row], view.detection, outcome_.board, QString::fromStdString(view.name)));
  } else {
    const auto& view = outcome_.stereo_views[index];
    overlay_->setPicture(sideBySide(overlayImage(outcome_.left_files[row], view.left, outcome_.board,
                                                 QFileInfo(outcome_.left_files[row]).fileName()),
                                    overlayImage(outcome_.right_files[row], view.right, outcome_.board,
                                                 QFileInfo(outcome_.right_files[row]).fileName())));
  }
}

void CalibrationDialog::updateChart() {
  QChart* chart = chart_view_->chart();
  clearChart(chart);
  const QStringList used = usedViewNames();
  if (used.isEmpty()) {
    chart->setTitle(tr("Reprojection error per view"));
    return;
  }
  auto* set = new QBarSet(tr("RMS px"));
  set->setColor(QColor(60, 110, 190));
  QStringList categories;
  double overall = 0.0;
  double largest = 0.0;
  if (const auto* mono = intrinsicsResult()) {
    for (double e : mono->per_view_rms_px) *set << e;
    overall = mono->rms_px;
  } else if (const auto* stereo = stereoResult()) {
    for (const auto& pair : stereo->pairs) {
      *set << std::sqrt(0.5 * (pair.left_rms_px * pair.left_rms_px + pair.right_rms_px * pair.right_rms_px));
    }
    overall = stereo->rms_px;
  }
  for (int i = 0; i < set->count(); ++i) largest = std::max(largest, set->at(i));
  // Short labels: the view's number in the list (names can be long "left01.jpg | right01.jpg").
  const QStringList all = viewNames();
  for (const QString& name : used) categories << QString::number(all.indexOf(name) + 1);
  auto* series = new QBarSeries();
  series->append(set);
  chart->addSeries(series);
  auto* x_axis = new QBarCategoryAxis();
  x_axis->append(categories);
  x_axis->setTitleText(tr("view (number in the list)"));
  auto* y_axis = new QValueAxis();
  y_axis->setRange(0.0, std::max(largest, overall) * 1.15 + 1e-6);
  y_axis->setTitleText(tr("RMS px"));
  y_axis->setLabelFormat(QStringLiteral("%.2f"));
  y_axis->applyNiceNumbers();
  chart->addAxis(x_axis, Qt::AlignBottom);
  chart->addAxis(y_axis, Qt::AlignLeft);
  series->attachAxis(x_axis);
  series->attachAxis(y_axis);
  chart->setTitle(outcome_.mode == CalibrationMode::kIntrinsics
                      ? tr("RMS per view (all: %1 px)").arg(overall, 0, 'f', 3)
                      : tr("RMS per pair, left and right (all: %1 px)").arg(overall, 0, 'f', 3));
}

void CalibrationDialog::updateCoverage() {
  auto describe = [](const QString& camera, const IntrinsicsCalibration& c) {
    return tr("%1: corners in %2 % of the %3 x %4 cells, boards over %5 %")
        .arg(camera)
        .arg(100.0 * c.coverage.cell_fraction, 0, 'f', 0)
        .arg(c.coverage.grid_cols)
        .arg(c.coverage.grid_rows)
        .arg(100.0 * c.coverage.area_fraction, 0, 'f', 0);
  };
  if (const auto* mono = intrinsicsResult()) {
    coverage_->setPicture(coverageImage(*mono, tr("camera")));
    coverage_text_->setText(describe(tr("camera"), *mono));
  } else if (const auto* stereo = stereoResult()) {
    coverage_->setPicture(
        sideBySide(coverageImage(stereo->left_mono, tr("left")), coverageImage(stereo->right_mono, tr("right"))));
    coverage_text_->setText(describe(tr("left"), stereo->left_mono) + QLatin1Char('\n') +
                            describe(tr("right"), stereo->right_mono));
  } else {
    coverage_->setPicture(QImage());
    coverage_text_->clear();
  }
}

void CalibrationDialog::setBusy(bool busy) {
  run_button_->setEnabled(!busy);
  cancel_button_->setEnabled(busy);
  mode_box_->setEnabled(!busy);
  drop_button_->setEnabled(!busy && viewCount(outcome_) > 0);
  save_button_->setEnabled(!busy && hasResult());
  if (!busy && progress_->maximum() == 0) progress_->setRange(0, 1);
}

void CalibrationDialog::report(const QString& message, bool failed) {
  last_message_ = message;
  last_failed_ = failed;
  message_label_->setText(failed ? tr("<b>Error:</b> %1").arg(message.toHtmlEscaped()) : message.toHtmlEscaped());
  message_label_->setStyleSheet(failed ? QStringLiteral("color: #b00020;") : QString());
}

}  // namespace seampilot::gui
