#include "seampilot/gui/dlt_page.h"

#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QLabel>
#include <QLineEdit>
#include <QLineSeries>
#include <QPainter>
#include <QPushButton>
#include <QScatterSeries>
#include <QSplitter>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/image_file.h"
#include "seampilot/core/yaml_io.h"

namespace seampilot::gui {
namespace {

namespace fs = std::filesystem;
using Level = CalibrationQuality::Level;

// Thresholds of the verdict (docs/calibration.md, "GUI").
constexpr double kGoodRmsPx = 0.5;
constexpr double kBadRmsPx = 1.0;
constexpr double kGoodBoundRatio = 1.5;  // the target: within 1.5 x Z^2 sigma_d / (f B)
constexpr double kBadBoundRatio = 3.0;
constexpr int kMinBinTargets = 3;  // a measured bin with fewer targets is not judged
constexpr int kFewTargets = 20;
constexpr double kJudgedEveryMm = 500.0;  // 500, 1000, 1500 mm

struct DltOutcome : PageOutcome {
  std::vector<DetectedTarget> detections[2];
  std::vector<std::optional<Eigen::Vector2d>> numbered[2];
  std::optional<DltRigCalibration> calibration;
};

// One camera's image with every detection: numbered ones ringed green with the target number,
// the others (not matching a guess) crossed in red.
QImage overlayImage(const QString& file, const std::vector<DetectedTarget>& detections,
                    const std::vector<std::optional<Eigen::Vector2d>>& numbered, const QString& caption) {
  QImage image(file);
  if (image.isNull()) {
    image = QImage(640, 480, QImage::Format_RGB32);
    image.fill(Qt::darkGray);
  }
  image = image.convertToFormat(QImage::Format_RGB32);
  QPainter painter(&image);
  painter.setRenderHint(QPainter::Antialiasing);
  const double scale = std::max(1.0, image.width() / 640.0);
  QFont font = painter.font();
  font.setPixelSize(static_cast<int>(12 * scale));
  font.setBold(true);
  painter.setFont(font);
  const auto centre = [](const Eigen::Vector2d& p) { return QPointF(p.x() + 0.5, p.y() + 0.5); };
  for (const auto& d : detections) {
    bool used = false;
    for (const auto& n : numbered) used = used || (n && (*n - d.pixel).norm() < 1e-9);
    if (used) continue;
    painter.setPen(QPen(QColor(255, 80, 80), 1.5 * scale));
    const QPointF c = centre(d.pixel);
    painter.drawLine(c + QPointF(-5, -5) * scale, c + QPointF(5, 5) * scale);
    painter.drawLine(c + QPointF(-5, 5) * scale, c + QPointF(5, -5) * scale);
  }
  for (std::size_t i = 0; i < numbered.size(); ++i) {
    if (!numbered[i]) continue;
    const QPointF c = centre(*numbered[i]);
    painter.setPen(QPen(QColor(40, 230, 90), 1.5 * scale));
    painter.drawEllipse(c, 8 * scale, 8 * scale);
    const QString label = QString::number(i + 1);
    const QRectF box(c + QPointF(9, -20) * scale, QSizeF(24, 16) * scale);
    painter.fillRect(QRectF(box.topLeft(), QSizeF(painter.fontMetrics().horizontalAdvance(label) + 4, box.height())),
                     QColor(0, 0, 0, 150));
    painter.setPen(QColor(255, 255, 120));
    painter.drawText(box.translated(2, 0), Qt::AlignLeft | Qt::AlignVCenter, label);
  }
  font.setPixelSize(static_cast<int>(16 * scale));
  painter.setFont(font);
  const QRect box(8, 8, painter.fontMetrics().horizontalAdvance(caption) + 12, painter.fontMetrics().height() + 6);
  painter.fillRect(box, QColor(0, 0, 0, 160));
  painter.setPen(Qt::white);
  painter.drawText(box, Qt::AlignCenter, caption);
  return image;
}

}  // namespace

CalibrationQuality judgeDltRig(const DltRigCalibration& c) {
  CalibrationQuality quality;
  const auto judge_rms = [&quality](const QString& camera, double rms) {
    if (rms > kBadRmsPx) {
      worsen(quality, Level::kBad,
             QObject::tr("%1 camera: reprojection RMS %2 px is above %3 px: targets misnumbered (check the guesses "
                         "and the match distance), the rig moved, or a wrong layout")
                 .arg(camera)
                 .arg(rms, 0, 'f', 3)
                 .arg(kBadRmsPx));
    } else if (rms > kGoodRmsPx) {
      worsen(quality, Level::kMarginal,
             QObject::tr("%1 camera: reprojection RMS %2 px is above %3 px")
                 .arg(camera)
                 .arg(rms, 0, 'f', 3)
                 .arg(kGoodRmsPx));
    }
  };
  judge_rms(QObject::tr("left"), c.left.rms_reprojection_px);
  judge_rms(QObject::tr("right"), c.right.rms_reprojection_px);
  for (const DltDistanceBin& bin : c.bins) {
    // Only at the distances (the default rig's layers): a bin between them holds the
    // targets of the layer up to 250 mm away, compared with a bound for a nearer depth.
    const bool judged = std::abs(std::remainder(bin.distance_mm, kJudgedEveryMm)) < 1e-6;
    if (!judged || bin.measured_count < kMinBinTargets || bin.bound_mm <= 0) continue;
    const double ratio = bin.measured_rms_mm / bin.bound_mm;
    const QString text = QObject::tr("at %1 mm the leave-one-out 3D error %2 mm is %3 x the stereo bound %4 mm")
                             .arg(bin.distance_mm, 0, 'f', 0)
                             .arg(bin.measured_rms_mm, 0, 'f', 2)
                             .arg(ratio, 0, 'f', 2)
                             .arg(bin.bound_mm, 0, 'f', 2);
    if (ratio > kBadBoundRatio) {
      worsen(quality, Level::kBad, text + QObject::tr(" (want <= %1 x)").arg(kGoodBoundRatio));
    } else if (ratio > kGoodBoundRatio) {
      worsen(quality, Level::kMarginal, text + QObject::tr(" (want <= %1 x)").arg(kGoodBoundRatio));
    }
  }
  if (static_cast<int>(c.used_targets.size()) < kFewTargets) {
    worsen(quality, Level::kMarginal,
           QObject::tr("only %1 targets seen in both images: the rig's 30 spread the error evenly over the view")
               .arg(c.used_targets.size()));
  }
  if (!c.skipped.empty()) {
    QStringList names;
    for (const auto& name : c.skipped) names << QString::fromStdString(name);
    worsen(quality, Level::kMarginal, QObject::tr("not found in one image: %1").arg(names.join(QStringLiteral("; "))));
  }
  return quality;
}

DltPage::DltPage(QWidget* parent) : CalibrationPage(parent) {
  setRunText(tr("Detect targets and calibrate"));
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  auto* inputs = new QGroupBox(tr("Rig layout and images"), this);
  auto* form = new QGridLayout(inputs);
  const QString images = tr("Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff);;All files (*)");
  layout_edit_ =
      addFileRow(form, 0, tr("Rig layout"),
                 tr("dlt_rig.yml: target_count, targets (Nx3 mm), target_diameters_mm, left_guess_px / right_guess_px "
                    "(approximate pixels that number the detections)"),
                 tr("Layout (*.yml *.yaml);;All files (*)"), 4);
  left_edit_ = addFileRow(form, 1, tr("Left image"), tr("the left camera's image of the rig"), images, 4);
  right_edit_ = addFileRow(form, 2, tr("Right image"), tr("the right camera's image of the rig"), images, 4);
  radius_ = new QDoubleSpinBox(inputs);
  radius_->setRange(1.0, 100.0);
  radius_->setDecimals(1);
  radius_->setValue(5.0);
  radius_->setSuffix(tr(" px"));
  radius_->setToolTip(tr("target radius in the images (the LoG's sigma is r / sqrt 2)"));
  match_ = new QDoubleSpinBox(inputs);
  match_->setRange(0.5, 200.0);
  match_->setDecimals(1);
  match_->setValue(10.0);
  match_->setSuffix(tr(" px"));
  match_->setToolTip(tr("largest distance from a guess to its detection"));
  dark_ = new QCheckBox(tr("dark targets on a bright ground"), inputs);
  form->addWidget(new QLabel(tr("Target radius"), inputs), 3, 0);
  form->addWidget(radius_, 3, 1);
  form->addWidget(new QLabel(tr("Match distance"), inputs), 3, 2);
  form->addWidget(match_, 3, 3);
  form->addWidget(dark_, 3, 4);
  form->addWidget(runRow(), 4, 0, 1, 6);
  form->setColumnStretch(4, 1);
  layout->addWidget(inputs);

  auto* splitter = new QSplitter(Qt::Horizontal, this);
  auto* overlay_box = new QGroupBox(tr("Targets (LoG), numbered as in the layout"), splitter);
  auto* overlay_layout = new QVBoxLayout(overlay_box);
  overlay_ =
      new PictureView(tr("Choose the layout and the images and run: the detected targets are drawn here"), overlay_box);
  overlay_->setMinimumSize(480, 200);
  overlay_layout->addWidget(overlay_, 1);
  rms_label_ = new QLabel(tr("no calibration yet"), overlay_box);
  rms_label_->setObjectName(QStringLiteral("dltRms"));
  rms_label_->setWordWrap(true);
  QFont bold = rms_label_->font();
  bold.setBold(true);
  rms_label_->setFont(bold);
  rms_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  overlay_layout->addWidget(rms_label_);
  chart_view_ = makeResultChart(tr("3D error against distance"), QStringLiteral("dltAccuracyChart"), splitter);
  splitter->addWidget(overlay_box);
  splitter->addWidget(chart_view_);
  splitter->setSizes({700, 500});
  layout->addWidget(splitter, 1);
  layout->addWidget(resultBox());
  layout->addWidget(messageLabel());
}

void DltPage::setLayoutFile(const QString& file) {
  layout_edit_->setText(file);
}

void DltPage::setImages(const QString& left, const QString& right) {
  left_edit_->setText(left);
  right_edit_->setText(right);
}

void DltPage::setTargetRadius(double px) {
  radius_->setValue(px);
}

void DltPage::setDarkTargets(bool dark) {
  dark_->setChecked(dark);
}

void DltPage::setMatchDistance(double px) {
  match_->setValue(px);
}

QString DltPage::rmsText() const {
  return rms_label_->text();
}

QImage DltPage::overlayPicture() const {
  return overlay_->picture();
}

CalibrationPage::Job DltPage::prepare() {
  const QString layout_file = layout_edit_->text().trimmed();
  const QString files[2] = {left_edit_->text().trimmed(), right_edit_->text().trimmed()};
  if (layout_file.isEmpty()) {
    report(tr("choose the rig layout file"), true);
    return {};
  }
  if (files[0].isEmpty() || files[1].isEmpty()) {
    report(tr("choose the left and the right image"), true);
    return {};
  }
  LogTargetOptions options;
  options.target_radius_px = radius_->value();
  options.bright_targets = !dark_->isChecked();
  const double match_px = match_->value();
  image_files_[0] = files[0];
  image_files_[1] = files[1];
  report(tr("detecting the targets…"), false);
  return [layout_file, left = files[0], right = files[1], options, match_px](PageJob& job) -> PageOutcomePtr {
    auto outcome = std::make_shared<DltOutcome>();
    auto layout = readDltRigLayout(layout_file.toStdString());
    if (!layout) {
      outcome->error = QString::fromStdString(layout.message());
      return outcome;
    }
    if (layout->left_guess_px.empty() || layout->right_guess_px.empty()) {
      outcome->error = QObject::tr("%1: left_guess_px and right_guess_px are needed to number the detected targets")
                           .arg(layout_file);
      return outcome;
    }
    job.setProgressRange(0, 3);
    for (int c = 0; c < 2; ++c) {
      if (job.cancelled()) {
        outcome->cancelled = true;
        return outcome;
      }
      const QString& file = c == 0 ? left : right;
      const auto image = readImageFile(file.toStdString(), cv::IMREAD_GRAYSCALE);
      if (!image) {
        outcome->error = QString::fromStdString(image.message());
        return outcome;
      }
      auto detections = detectLogTargets(*image, options);
      if (!detections) {
        outcome->error = QStringLiteral("%1: %2").arg(file, QString::fromStdString(detections.message()));
        return outcome;
      }
      outcome->detections[c] = *detections;
      outcome->numbered[c] =
          matchTargets(*detections, c == 0 ? layout->left_guess_px : layout->right_guess_px, match_px);
      job.setProgress(c + 1);
    }
    auto calibration = calibrateDltRig(*layout, outcome->numbered[0], outcome->numbered[1]);
    if (!calibration) {
      outcome->error = QStringLiteral("%1: %2").arg(layout_file, QString::fromStdString(calibration.message()));
      return outcome;
    }
    outcome->calibration = std::move(*calibration);
    job.setProgress(3);
    return outcome;
  };
}

bool DltPage::accept(PageOutcomePtr outcome) {
  auto* dlt = dynamic_cast<DltOutcome*>(outcome.get());
  calibration_.reset();
  for (int c = 0; c < 2; ++c) {
    numbered_[c].clear();
    detections_[c].clear();
    if (dlt) {
      numbered_[c] = dlt->numbered[c];
      detections_[c] = dlt->detections[c];
    }
  }
  if (!dlt || !dlt->error.isEmpty() || !dlt->calibration) {
    showResult();  // the detections stay visible: which targets were not found
    report(outcome->error.isEmpty() ? tr("no result") : outcome->error, true);
    return false;
  }
  calibration_ = std::move(dlt->calibration);
  showResult();
  report(tr("calibrated on %1 targets").arg(calibration_->used_targets.size()), false);
  return true;
}

void DltPage::showResult() {
  const auto count = [](const std::vector<std::optional<Eigen::Vector2d>>& n) {
    return std::count_if(n.begin(), n.end(), [](const auto& p) { return p.has_value(); });
  };
  if (!detections_[0].empty() || !detections_[1].empty() || !numbered_[0].empty()) {
    const QImage left =
        overlayImage(image_files_[0], detections_[0], numbered_[0],
                     tr("left: %1 numbered of %2 found").arg(count(numbered_[0])).arg(detections_[0].size()));
    const QImage right =
        overlayImage(image_files_[1], detections_[1], numbered_[1],
                     tr("right: %1 numbered of %2 found").arg(count(numbered_[1])).arg(detections_[1].size()));
    QImage both(left.width() + 8 + right.width(), std::max(left.height(), right.height()), QImage::Format_RGB32);
    both.fill(Qt::white);
    QPainter painter(&both);
    painter.drawImage(0, 0, left);
    painter.drawImage(left.width() + 8, 0, right);
    painter.end();
    overlay_->setPicture(both);
  } else {
    overlay_->setPicture(QImage());
  }
  if (!calibration_) {
    rms_label_->setText(tr("no calibration"));
    clearVerdict();
    updateChart();
    return;
  }
  const DltRigCalibration& c = *calibration_;
  rms_label_->setText(tr("reprojection RMS left %1 px, right %2 px on %3 targets; pixel noise %4 px, baseline %5 mm, "
                         "f %6 px")
                          .arg(c.left.rms_reprojection_px, 0, 'f', 3)
                          .arg(c.right.rms_reprojection_px, 0, 'f', 3)
                          .arg(c.used_targets.size())
                          .arg(c.sigma_pixel, 0, 'f', 3)
                          .arg(c.baseline_mm, 0, 'f', 1)
                          .arg(c.focal_px, 0, 'f', 1));
  showVerdict(judgeDltRig(c));
  setReportText(QString::fromStdString(dltReportText(c)));
  updateChart();
}

void DltPage::updateChart() {
  QChart* chart = chart_view_->chart();
  clearChart(chart);
  if (!calibration_ || calibration_->bins.empty()) return;
  const DltRigCalibration& c = *calibration_;
  auto* predicted = new QLineSeries();
  predicted->setName(tr("predicted"));
  predicted->setColor(QColor(40, 90, 200));
  auto* bound = new QLineSeries();
  bound->setName(tr("bound Z²σd/(fB)"));
  bound->setColor(QColor(120, 120, 120));
  QPen dashed(QColor(120, 120, 120), 2, Qt::DashLine);
  bound->setPen(dashed);
  auto* measured = new QLineSeries();
  measured->setName(tr("measured ±250 mm"));
  measured->setColor(QColor(200, 60, 30));
  measured->setPointsVisible(true);
  auto* targets = new QScatterSeries();
  targets->setName(tr("targets"));
  targets->setMarkerSize(6);
  targets->setColor(QColor(230, 150, 40));
  double most = 0.0;
  for (const DltDistanceBin& bin : c.bins) {
    predicted->append(bin.distance_mm, bin.predicted_rms_mm);
    bound->append(bin.distance_mm, bin.bound_mm);
    if (bin.measured_count > 0) measured->append(bin.distance_mm, bin.measured_rms_mm);
    most = std::max({most, bin.predicted_rms_mm, bin.bound_mm, bin.measured_rms_mm});
  }
  for (std::size_t i = 0; i < c.leave_one_out_error_mm.size() && i < c.target_depth_mm.size(); ++i) {
    if (!std::isfinite(c.leave_one_out_error_mm[i])) continue;  // a target whose leave-one-out solve failed
    targets->append(c.target_depth_mm[i], c.leave_one_out_error_mm[i]);
    most = std::max(most, c.leave_one_out_error_mm[i]);
  }
  for (QXYSeries* series : std::initializer_list<QXYSeries*>{bound, predicted, measured, targets}) {
    chart->addSeries(series);
  }
  auto* x_axis = new QValueAxis();
  x_axis->setRange(c.bins.front().distance_mm - 50.0, c.bins.back().distance_mm + 50.0);
  x_axis->setTitleText(tr("distance from the left camera, mm"));
  x_axis->setLabelFormat(QStringLiteral("%.0f"));
  x_axis->setTickCount(6);
  auto* y_axis = new QValueAxis();
  y_axis->setRange(0.0, most * 1.1 + 1e-6);
  y_axis->setTitleText(tr("3D error, mm"));
  y_axis->setLabelFormat(QStringLiteral("%.1f"));
  chart->addAxis(x_axis, Qt::AlignBottom);
  chart->addAxis(y_axis, Qt::AlignLeft);
  for (QAbstractSeries* series : chart->series()) {
    series->attachAxis(x_axis);
    series->attachAxis(y_axis);
  }
  chart->legend()->setAlignment(Qt::AlignBottom);
  chart->setTitle(tr("3D error against distance (seed 001 Fig. 9; measured: leave-one-out targets)"));
}

bool DltPage::save(const QString& dir) {
  return saveInto(
      dir,
      [this](const fs::path& out) -> Status {
        // As seampilot-cli calibrate dlt.
        const DltRigCalibration& c = *calibration_;
        Status written = writeYamlFile(out / "dlt.yml", [&](cv::FileStorage& fs) -> Status {
          fs << "P_left" << toCvMat(c.left.projection) << "P_right" << toCvMat(c.right.projection);
          fs << "rms_left_px" << c.left.rms_reprojection_px << "rms_right_px" << c.right.rms_reprojection_px;
          return Status::ok();
        });
        if (!written) return written;
        if (Status s = writeTextFileAtomically(out / "report.json", dltReportJson(c)); !s) return s;
        if (Status s = writeTextFileAtomically(out / "report.txt", dltReportText(c)); !s) return s;
        return writeDltAccuracyPlot(out / "accuracy.png", c);
      },
      QStringLiteral("dlt.yml, report.json, report.txt, accuracy.png"));
}

}  // namespace seampilot::gui
