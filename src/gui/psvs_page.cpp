#include "seampilot/gui/psvs_page.h"

#include <Eigen/Dense>
#include <QBarCategoryAxis>
#include <QBarSeries>
#include <QBarSet>
#include <QChart>
#include <QChartView>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QRegularExpression>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/image_file.h"
#include "seampilot/core/rig_io.h"

namespace seampilot::gui {
namespace {

namespace fs = std::filesystem;
using Level = CalibrationQuality::Level;

// Thresholds of the verdict (docs/calibration.md, "GUI").
constexpr double kGoodRmsPx = 0.5;
constexpr double kBadRmsPx = 1.0;
constexpr double kGoodEquationMm = 0.5;  // RMS of the b / l / m equations over the poses
constexpr double kBadEquationMm = 2.0;
constexpr double kFocalSigmaShare = 0.01;
constexpr int kFewPoses = 6;

struct PsvsOutcome : PageOutcome {
  std::optional<PsvsCalibration> calibration;
};

double equationRms(const PsvsCalibration& c) {
  double sum = 0.0;
  for (const auto& r : c.poses) {
    sum += r.b_equation_mm * r.b_equation_mm + r.l_equation_mm * r.l_equation_mm + r.m_equation_mm * r.m_equation_mm;
  }
  return c.poses.empty() ? 0.0 : std::sqrt(sum / (3.0 * static_cast<double>(c.poses.size())));
}

double stdAt(const IntrinsicsCalibration& c, std::size_t index) {
  return index < c.std_deviations.size() ? c.std_deviations[index] : 0.0;
}

QTableWidgetItem* cell(const QString& text) {
  auto* item = new QTableWidgetItem(text);
  item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
  return item;
}

}  // namespace

std::array<double, 8> psvsUncertainties(const PsvsCalibration& c) {
  std::array<double, 8> sigma{};
  const auto averaged = [&c](std::size_t index) {
    return 0.5 * std::hypot(stdAt(c.left_view, index), stdAt(c.right_view, index));
  };
  sigma[0] = averaged(0);            // a_u: fx of both views
  sigma[1] = averaged(1);            // a_v
  sigma[2] = stdAt(c.left_view, 2);  // u_l0: the left view's cx
  sigma[3] = stdAt(c.right_view, 2);
  sigma[4] = averaged(3);  // v_0
  const auto n = static_cast<double>(c.poses.size());
  if (c.poses.size() >= 2) {
    // The rows of each pose (b/2 = .., b/2 - l = .., b + m = ..), as calibratePsvs solves them.
    Eigen::Matrix3d m;
    m << 0.5, 0.0, 0.0, 0.5, -1.0, 0.0, 1.0, 0.0, 1.0;
    double sum = 0.0;
    for (const auto& r : c.poses) {
      sum += r.b_equation_mm * r.b_equation_mm + r.l_equation_mm * r.l_equation_mm + r.m_equation_mm * r.m_equation_mm;
    }
    const double s2 = sum / (3.0 * n - 3.0);
    const Eigen::Matrix3d covariance = s2 * (n * m.transpose() * m).inverse();
    for (int i = 0; i < 3; ++i) sigma[static_cast<std::size_t>(5 + i)] = std::sqrt(covariance(i, i));
  }
  return sigma;
}

CalibrationQuality judgePsvs(const PsvsCalibration& c) {
  CalibrationQuality quality;
  const auto judge_view = [&quality](const QString& view, const IntrinsicsCalibration& zhang) {
    if (zhang.rms_px > kBadRmsPx) {
      worsen(quality, Level::kBad,
             QObject::tr("%1 view: Zhang RMS %2 px is above %3 px: corners are not where the model puts them "
                         "(blur, a board moved between the two images, light from the covered path)")
                 .arg(view)
                 .arg(zhang.rms_px, 0, 'f', 3)
                 .arg(kBadRmsPx));
    } else if (zhang.rms_px > kGoodRmsPx) {
      worsen(quality, Level::kMarginal,
             QObject::tr("%1 view: Zhang RMS %2 px is above %3 px")
                 .arg(view)
                 .arg(zhang.rms_px, 0, 'f', 3)
                 .arg(kGoodRmsPx));
    }
    if (!zhang.std_deviations.empty() && zhang.camera.fx > 0 &&
        zhang.std_deviations[0] > kFocalSigmaShare * zhang.camera.fx) {
      worsen(quality, Level::kMarginal,
             QObject::tr("%1 view: a_u uncertain by %2 px (1 sigma, %3 %): tilt the board more (b and m follow a_u)")
                 .arg(view)
                 .arg(zhang.std_deviations[0], 0, 'f', 1)
                 .arg(100.0 * zhang.std_deviations[0] / zhang.camera.fx, 0, 'f', 1));
    }
  };
  judge_view(QObject::tr("left"), c.left_view);
  judge_view(QObject::tr("right"), c.right_view);
  const double rms = equationRms(c);
  const QString equations =
      QObject::tr(
          "the b / l / m equations leave %1 mm RMS over the poses: a measured depth is off, or the "
          "board moved between the two images of a pose")
          .arg(rms, 0, 'f', 3);
  if (rms > kBadEquationMm) {
    worsen(quality, Level::kBad, equations);
  } else if (rms > kGoodEquationMm) {
    worsen(quality, Level::kMarginal, equations);
  }
  if (static_cast<int>(c.poses.size()) < kFewPoses) {
    worsen(quality, Level::kMarginal,
           QObject::tr("only %1 board poses: take 8 or more, tilted up to 35 deg").arg(c.poses.size()));
  }
  for (const auto& warning : c.warnings) worsen(quality, Level::kMarginal, QString::fromStdString(warning));
  return quality;
}

PsvsPage::PsvsPage(QWidget* parent) : CalibrationPage(parent) {
  setRunText(tr("Detect and calibrate"));
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  auto* inputs = new QGroupBox(tr("Covered-path images, depths and board"), this);
  auto* form = new QGridLayout(inputs);
  auto add_images = [this, inputs, form](int row, const QString& label, QLineEdit*& edit, const QString& tip) {
    edit = new QLineEdit(inputs);
    edit->setPlaceholderText(tr("files or patterns separated by ';', e.g. psvs/L*.png"));
    edit->setToolTip(tip);
    auto* browse = new QPushButton(tr("Choose…"), inputs);
    QLineEdit* target = edit;
    connect(browse, &QPushButton::clicked, this, [this, target] {
      const QStringList files = QFileDialog::getOpenFileNames(
          this, tr("Choose images"), QString(), tr("Images (*.png *.jpg *.jpeg *.bmp *.tif *.tiff);;All files (*)"));
      if (!files.isEmpty()) target->setText(files.join(QStringLiteral("; ")));
    });
    form->addWidget(new QLabel(label, inputs), row, 0);
    form->addWidget(edit, row, 1);
    form->addWidget(browse, row, 2);
  };
  add_images(0, tr("Left view"), left_edit_,
             tr("per board pose, the image with the right light path covered (the left virtual view alone)"));
  add_images(1, tr("Right view"), right_edit_,
             tr("per board pose, the image with the left light path covered, same poses in the same order"));
  distances_edit_ = new QLineEdit(inputs);
  distances_edit_->setPlaceholderText(tr("mm, one per pose, e.g. 350, 361, 372"));
  distances_edit_->setToolTip(tr("per pose: the depth of the board's first corner in the real camera frame, mm"));
  form->addWidget(new QLabel(tr("Depths"), inputs), 2, 0);
  form->addWidget(distances_edit_, 2, 1, 1, 2);
  board_edit_ = new QLineEdit(QStringLiteral("chessboard:9x6:6"), inputs);
  board_edit_->setToolTip(tr("chessboard:COLSxROWS:SQUARE_MM (inner corners), circles:, acircles:, charuco:"));
  form->addWidget(new QLabel(tr("Board"), inputs), 3, 0);
  form->addWidget(board_edit_, 3, 1, 1, 2);
  form->addWidget(runRow(), 4, 0, 1, 3);
  form->setColumnStretch(1, 1);
  layout->addWidget(inputs);

  auto* splitter = new QSplitter(Qt::Horizontal, this);
  auto* parameters_box = new QGroupBox(tr("PSVS parameters (seed 000 eqs. 7-9)"), splitter);
  auto* parameters_layout = new QVBoxLayout(parameters_box);
  parameters_ = new QTableWidget(8, 4, parameters_box);
  parameters_->setObjectName(QStringLiteral("psvsParameters"));
  parameters_->setHorizontalHeaderLabels({tr("parameter"), tr("value"), tr("± 1 sigma"), tr("unit")});
  parameters_->verticalHeader()->hide();
  parameters_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  parameters_->setToolTip(
      tr("a_u .. v_0: Zhang's standard deviations of each view; b, l, m: the scatter of the three equations over "
         "the poses (a common a_u or depth error is not in it)"));
  summary_ = new QLabel(parameters_box);
  summary_->setWordWrap(true);
  summary_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  parameters_layout->addWidget(parameters_, 1);
  parameters_layout->addWidget(summary_);
  chart_view_ = makeResultChart(tr("Residual per pose"), QStringLiteral("psvsResidualChart"), splitter);
  splitter->addWidget(parameters_box);
  splitter->addWidget(chart_view_);
  splitter->setSizes({600, 600});
  layout->addWidget(splitter, 1);
  layout->addWidget(resultBox());
  layout->addWidget(messageLabel());
}

void PsvsPage::setViews(const QStringList& left_view, const QStringList& right_view) {
  left_edit_->setText(left_view.join(QStringLiteral("; ")));
  right_edit_->setText(right_view.join(QStringLiteral("; ")));
}

void PsvsPage::setDistances(const QString& text) {
  distances_edit_->setText(text);
}

void PsvsPage::setBoard(const QString& spec) {
  board_edit_->setText(spec);
}

CalibrationPage::Job PsvsPage::prepare() {
  auto board = parseBoardSpec(board_edit_->text().trimmed().toStdString());
  if (!board) {
    report(tr("board: %1").arg(QString::fromStdString(board.message())), true);
    return {};
  }
  const QStringList left = splitFileList(left_edit_->text());
  const QStringList right = splitFileList(right_edit_->text());
  if (left.isEmpty() || right.isEmpty()) {
    report(tr("choose the images of the left and of the right view"), true);
    return {};
  }
  std::vector<double> depths;
  const QStringList parts =
      distances_edit_->text().split(QRegularExpression(QStringLiteral("[,;\\s]+")), Qt::SkipEmptyParts);
  for (const QString& part : parts) {
    bool ok = false;
    const double value = part.toDouble(&ok);
    if (!ok || !std::isfinite(value)) {
      report(tr("depths: '%1' is not a number (mm, separated by commas)").arg(part), true);
      return {};
    }
    depths.push_back(value);
  }
  if (depths.empty()) {
    report(tr("depths: give the board's depth for each pose (mm)"), true);
    return {};
  }
  report(tr("detecting the board…"), false);
  return [board = *board, left, right, depths](PageJob& job) -> PageOutcomePtr {
    auto outcome = std::make_shared<PsvsOutcome>();
    QString error;
    const QStringList left_files = expandImagePatterns(left, QObject::tr("left view"), error);
    const QStringList right_files =
        error.isEmpty() ? expandImagePatterns(right, QObject::tr("right view"), error) : QStringList();
    if (!error.isEmpty()) {
      outcome->error = error;
      return outcome;
    }
    if (left_files.size() != right_files.size()) {
      outcome->error = QObject::tr("the left view has %1 images but the right view %2: one of each per board pose")
                           .arg(left_files.size())
                           .arg(right_files.size());
      return outcome;
    }
    if (static_cast<int>(depths.size()) != left_files.size()) {
      outcome->error = QObject::tr("depths: %1 values for %2 board poses").arg(depths.size()).arg(left_files.size());
      return outcome;
    }
    const int count = static_cast<int>(left_files.size());
    job.setProgressRange(0, 2 * count + 1);
    std::vector<PsvsBoardPose> poses;
    for (int i = 0; i < count; ++i) {
      PsvsBoardPose pose;
      pose.name = QFileInfo(left_files[i]).fileName().toStdString();
      pose.board_depth_mm = depths[static_cast<std::size_t>(i)];
      for (int view = 0; view < 2; ++view) {
        if (job.cancelled()) {
          outcome->cancelled = true;
          return outcome;
        }
        const QString& file = view == 0 ? left_files[i] : right_files[i];
        const auto image = readImageFile(file.toStdString(), cv::IMREAD_GRAYSCALE);
        if (!image) {
          outcome->error = QString::fromStdString(image.message());
          return outcome;
        }
        auto detection = detectBoard(*image, board);
        if (!detection) {
          outcome->error = QStringLiteral("%1: %2").arg(file, QString::fromStdString(detection.message()));
          return outcome;
        }
        (view == 0 ? pose.left_view : pose.right_view) = *detection;
        job.setProgress(2 * i + view + 1);
      }
      poses.push_back(std::move(pose));
    }
    auto calibration = calibratePsvs(board, poses);
    if (!calibration) {
      outcome->error = QString::fromStdString(calibration.message());
      return outcome;
    }
    outcome->calibration = std::move(*calibration);
    return outcome;
  };
}

bool PsvsPage::accept(PageOutcomePtr outcome) {
  auto* psvs = dynamic_cast<PsvsOutcome*>(outcome.get());
  calibration_.reset();
  if (!psvs || !psvs->error.isEmpty() || !psvs->calibration) {
    showResult();
    report(outcome->error.isEmpty() ? tr("no result") : outcome->error, true);
    return false;
  }
  calibration_ = std::move(psvs->calibration);
  showResult();
  report(tr("calibrated on %1 board poses").arg(calibration_->poses.size()), false);
  return true;
}

void PsvsPage::showResult() {
  uncertainties_ = {};
  if (!calibration_) {
    for (int r = 0; r < parameters_->rowCount(); ++r) {
      for (int c = 1; c < parameters_->columnCount(); ++c) parameters_->setItem(r, c, cell(QString()));
    }
    summary_->clear();
    clearVerdict();
    updateChart();
    return;
  }
  const PsvsParameters& p = calibration_->parameters;
  uncertainties_ = psvsUncertainties(*calibration_);
  const char* names[] = {"a_u", "a_v", "u_l0", "u_r0", "v_0", "b", "l", "m"};
  const double values[] = {p.a_u, p.a_v, p.u_l0, p.u_r0, p.v_0, p.b, p.l, p.m};
  for (int r = 0; r < 8; ++r) {
    parameters_->setItem(r, 0, cell(QString::fromLatin1(names[r])));
    parameters_->setItem(r, 1, cell(QString::number(values[r], 'f', r < 5 ? 2 : 3)));
    parameters_->setItem(r, 2, cell(QString::number(uncertainties_[static_cast<std::size_t>(r)], 'f', r < 5 ? 2 : 3)));
    parameters_->setItem(r, 3, cell(r < 5 ? tr("px") : tr("mm")));
  }
  summary_->setText(tr("Zhang RMS: left view %1 px, right view %2 px; the b / l / m equations %3 mm RMS over %4 "
                       "poses; a_u differs by %5 px between the views")
                        .arg(calibration_->left_view.rms_px, 0, 'f', 3)
                        .arg(calibration_->right_view.rms_px, 0, 'f', 3)
                        .arg(equationRms(*calibration_), 0, 'f', 3)
                        .arg(calibration_->poses.size())
                        .arg(calibration_->a_u_disagreement_px, 0, 'f', 2));
  showVerdict(judgePsvs(*calibration_));
  setReportText(QString::fromStdString(psvsReportText(*calibration_)));
  updateChart();
}

void PsvsPage::updateChart() {
  QChart* chart = chart_view_->chart();
  clearChart(chart);
  if (!calibration_ || calibration_->poses.empty()) return;
  auto* b = new QBarSet(tr("b equation"));
  auto* l = new QBarSet(tr("l equation"));
  auto* m = new QBarSet(tr("m equation"));
  b->setColor(QColor(60, 110, 190));
  l->setColor(QColor(60, 170, 90));
  m->setColor(QColor(210, 120, 40));
  QStringList categories;
  double most = 0.0;
  for (std::size_t i = 0; i < calibration_->poses.size(); ++i) {
    const auto& r = calibration_->poses[i];
    *b << r.b_equation_mm;
    *l << r.l_equation_mm;
    *m << r.m_equation_mm;
    most = std::max({most, std::abs(r.b_equation_mm), std::abs(r.l_equation_mm), std::abs(r.m_equation_mm)});
    categories << QString::number(i + 1);
  }
  auto* series = new QBarSeries();
  series->append(b);
  series->append(l);
  series->append(m);
  chart->addSeries(series);
  auto* x_axis = new QBarCategoryAxis();
  x_axis->append(categories);
  x_axis->setTitleText(tr("board pose (order of the images)"));
  auto* y_axis = new QValueAxis();
  y_axis->setRange(-most * 1.15 - 1e-6, most * 1.15 + 1e-6);
  y_axis->setTitleText(tr("residual mm"));
  y_axis->setLabelFormat(QStringLiteral("%.2f"));
  chart->addAxis(x_axis, Qt::AlignBottom);
  chart->addAxis(y_axis, Qt::AlignLeft);
  series->attachAxis(x_axis);
  series->attachAxis(y_axis);
  chart->legend()->setAlignment(Qt::AlignBottom);
  chart->setTitle(tr("Residual of the b / l / m equations per pose"));
}

bool PsvsPage::save(const QString& dir) {
  return saveInto(
      dir,
      [this](const fs::path& out) -> Status {
        // As seampilot-cli calibrate psvs.
        if (Status s = writePsvsRig(out / "psvs.yml", calibration_->parameters); !s) return s;
        if (Status s = writeTextFileAtomically(out / "report.json", psvsReportJson(*calibration_)); !s) return s;
        return writeTextFileAtomically(out / "report.txt", psvsReportText(*calibration_));
      },
      QStringLiteral("psvs.yml, report.json, report.txt"));
}

}  // namespace seampilot::gui
