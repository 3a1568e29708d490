#include "seampilot/gui/path_dock.h"

#include <QFileDialog>
#include <QHeaderView>
#include <QPushButton>
#include <QTableWidget>
#include <cmath>

#include "seampilot/core/transform.h"
#include "ui_path_dock.h"

namespace seampilot::gui {
namespace {

QTableWidgetItem* numberItem(double value, int decimals) {
  auto* item = new QTableWidgetItem(QString::number(value, 'f', decimals));
  item->setData(Qt::UserRole, value);
  item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
  return item;
}

}  // namespace

PathDock::PathDock(QWidget* parent) : QWidget(parent), ui_(std::make_unique<Ui::PathDock>()) {
  ui_->setupUi(this);
  ui_->results->setColumnCount(kColumns);
  ui_->results->setHorizontalHeaderLabels({tr("seam"), tr("x mm"), tr("y mm"), tr("z mm"), tr("yaw °"), tr("pitch °"),
                                           tr("roll °"), tr("residual px"), tr("σ mm")});
  ui_->results->verticalHeader()->setDefaultSectionSize(20);
  ui_->results->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  connect(ui_->correspondButton, &QPushButton::clicked, this, &PathDock::correspondRequested);
  connect(ui_->trajectoryButton, &QPushButton::clicked, this, &PathDock::trajectoryRequested);
  connect(ui_->saveButton, &QPushButton::clicked, this, &PathDock::saveRequested);
  connect(ui_->browseOutput, &QToolButton::clicked, this, [this] {
    const QString file =
        QFileDialog::getSaveFileName(this, tr("Values file"), outputFile(), tr("Path (*.txt *.csv *.json)"));
    if (!file.isEmpty()) setOutputFile(file);
  });
  connect(ui_->results, &QTableWidget::currentCellChanged, this, [this](int row, int, int, int) {
    if (updating_ || row < 0 || row >= static_cast<int>(rows_.size())) return;
    Q_EMIT pointSelected(rows_[static_cast<std::size_t>(row)].first, rows_[static_cast<std::size_t>(row)].second);
  });
  for (QSpinBox* box : {ui_->maxSeeds, ui_->points, ui_->followEnds})
    connect(box, &QSpinBox::valueChanged, this, &PathDock::parametersChanged);
  for (QDoubleSpinBox* box : {ui_->minDepth, ui_->maxDepth})
    connect(box, &QDoubleSpinBox::valueChanged, this, &PathDock::parametersChanged);
  connect(ui_->profile, &QComboBox::currentIndexChanged, this, &PathDock::parametersChanged);
}

PathDock::~PathDock() = default;

PathParameters PathDock::parameters() const {
  PathParameters parameters;
  parameters.max_seeds = ui_->maxSeeds->value();
  parameters.points = ui_->points->value();
  parameters.follow_ends_px = ui_->followEnds->value();
  parameters.profile = profileFromOptionName(ui_->profile->currentText().toStdString()).value();
  parameters.depth = {ui_->minDepth->value(), ui_->maxDepth->value()};
  return parameters;
}

void PathDock::setParameters(const PathParameters& parameters) {
  ui_->maxSeeds->setValue(parameters.max_seeds);
  ui_->points->setValue(parameters.points);
  ui_->followEnds->setValue(parameters.follow_ends_px);
  ui_->profile->setCurrentText(QString::fromLatin1(profileOptionName(parameters.profile)));
  ui_->minDepth->setValue(parameters.depth.min_mm);
  ui_->maxDepth->setValue(parameters.depth.max_mm);
}

QString PathDock::outputFile() const {
  return ui_->outputFile->text();
}

void PathDock::setOutputFile(const QString& file) {
  ui_->outputFile->setText(file);
}

void PathDock::setPaths(const std::vector<SeamPath>& paths) {
  updating_ = true;
  rows_.clear();
  std::size_t count = 0;
  for (const SeamPath& path : paths) count += path.points.size();
  ui_->results->clearContents();
  ui_->results->setRowCount(static_cast<int>(count));
  int row = 0;
  for (const SeamPath& path : paths) {
    for (std::size_t i = 0; i < path.points.size(); ++i, ++row) {
      const PathPoint& point = path.points[i];
      auto* seam = new QTableWidgetItem(QString::number(path.seam_id));
      seam->setData(Qt::UserRole, path.seam_id);
      seam->setForeground(QColor(QString::fromStdString(path.colour)));
      seam->setToolTip(tr("Seam %1, point %2 of %3%4")
                           .arg(path.seam_id)
                           .arg(i + 1)
                           .arg(path.points.size())
                           .arg(point.interpolated ? tr(" (interpolated)") : QString()));
      ui_->results->setItem(row, 0, seam);
      ui_->results->setItem(row, 1, numberItem(point.position.x(), 3));
      ui_->results->setItem(row, 2, numberItem(point.position.y(), 3));
      ui_->results->setItem(row, 3, numberItem(point.position.z(), 3));
      ui_->results->setItem(row, 4, numberItem(radToDeg(point.angles.yaw), 3));
      ui_->results->setItem(row, 5, numberItem(radToDeg(point.angles.pitch), 3));
      ui_->results->setItem(row, 6, numberItem(radToDeg(point.angles.roll), 3));
      ui_->results->setItem(row, 7, numberItem(point.residual_px, 3));
      ui_->results->setItem(row, 8, numberItem(point.sigma_mm, 4));
      rows_.emplace_back(path.seam_id, static_cast<int>(i));
    }
  }
  updating_ = false;
}

void PathDock::selectPoint(int seam_id, int point_index) {
  for (std::size_t row = 0; row < rows_.size(); ++row) {
    if (rows_[row] != std::make_pair(seam_id, point_index)) continue;
    updating_ = true;
    ui_->results->setCurrentCell(static_cast<int>(row), 0);
    ui_->results->scrollToItem(ui_->results->item(static_cast<int>(row), 0));
    updating_ = false;
    return;
  }
}

void PathDock::setBusy(bool busy) {
  for (QPushButton* button : {ui_->correspondButton, ui_->trajectoryButton, ui_->saveButton}) button->setEnabled(!busy);
}

QTableWidget* PathDock::table() const {
  return ui_->results;
}
QPushButton* PathDock::correspondButton() const {
  return ui_->correspondButton;
}
QPushButton* PathDock::trajectoryButton() const {
  return ui_->trajectoryButton;
}
QPushButton* PathDock::saveButton() const {
  return ui_->saveButton;
}

}  // namespace seampilot::gui
