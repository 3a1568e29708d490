#include "seampilot/gui/pipeline_dock.h"

#include <QCheckBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QListWidget>
#include <QMenu>
#include <QPushButton>
#include <QTableWidget>
#include <QToolButton>
#include <QVBoxLayout>

namespace seampilot::gui {
namespace {

QString qs(const std::string& text) {
  return QString::fromStdString(text);
}

QString stepLabel(int index, const PipelineStep& step) {
  QStringList parts;
  for (const auto& [name, value] : step.params) parts << QStringLiteral("%1 %2").arg(qs(name)).arg(value);
  if (!step.image_param.empty()) parts << qs(step.image_param);
  return QStringLiteral("%1. %2%3")
      .arg(index)
      .arg(qs(step.op))
      .arg(parts.isEmpty() ? QString() : QStringLiteral(" (%1)").arg(parts.join(QStringLiteral(", "))));
}

}  // namespace

PipelineDock::PipelineDock(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  steps_ = new QListWidget(this);
  steps_->setObjectName(QStringLiteral("pipelineSteps"));
  steps_->setToolTip(tr("The steps in order; row 0 is the input. Select a row to show its output in the image view"));
  layout->addWidget(steps_, 2);

  auto* edit_row = new QHBoxLayout();
  add_ = new QToolButton(this);
  add_->setObjectName(QStringLiteral("addStep"));
  add_->setText(tr("Add"));
  add_->setPopupMode(QToolButton::InstantPopup);
  add_->setToolTip(tr("Add an operation after the selected step"));
  auto* menu = new QMenu(add_);
  for (const OpInfo& op : pipelineOps()) {
    QAction* action = menu->addAction(qs(op.name));
    action->setToolTip(qs(op.summary + " Output: " + op.output));
    action->setStatusTip(action->toolTip());
    const QString name = qs(op.name);
    connect(action, &QAction::triggered, this, [this, name] { addStep(name); });
  }
  menu->setToolTipsVisible(true);
  add_->setMenu(menu);
  remove_ = new QPushButton(tr("Remove"), this);
  remove_->setToolTip(tr("Remove the selected step"));
  up_ = new QPushButton(tr("Up"), this);
  up_->setToolTip(tr("Move the selected step one place earlier"));
  down_ = new QPushButton(tr("Down"), this);
  down_->setToolTip(tr("Move the selected step one place later"));
  edit_row->addWidget(add_);
  edit_row->addWidget(remove_);
  edit_row->addWidget(up_);
  edit_row->addWidget(down_);
  layout->addLayout(edit_row);

  parameters_ = new QTableWidget(0, 2, this);
  parameters_->setObjectName(QStringLiteral("pipelineParameters"));
  parameters_->setHorizontalHeaderLabels({tr("Parameter"), tr("Value")});
  parameters_->horizontalHeader()->setStretchLastSection(true);
  parameters_->verticalHeader()->hide();
  parameters_->setToolTip(tr("The selected step's parameters: double-click a value to edit it"));
  layout->addWidget(parameters_, 1);

  auto* run_row = new QHBoxLayout();
  run_step_ = new QPushButton(tr("Run step"), this);
  run_step_->setObjectName(QStringLiteral("runStep"));
  run_step_->setToolTip(tr("Run the selected step on the output of the step before it (F6)"));
  run_all_ = new QPushButton(tr("Run all"), this);
  run_all_->setObjectName(QStringLiteral("runAll"));
  run_all_->setToolTip(tr("Run every step on both views (F5)"));
  auto_run_ = new QCheckBox(tr("Auto-run"), this);
  auto_run_->setToolTip(tr("Run the whole pipeline again after every edit"));
  run_row->addWidget(run_step_);
  run_row->addWidget(run_all_);
  run_row->addWidget(auto_run_);
  layout->addLayout(run_row);

  auto* file_row = new QHBoxLayout();
  load_ = new QPushButton(tr("Load…"), this);
  load_->setToolTip(tr("Replace the pipeline by a pipeline.yml file"));
  save_ = new QPushButton(tr("Save…"), this);
  save_->setToolTip(tr("Save the pipeline as a pipeline.yml file"));
  file_row->addWidget(load_);
  file_row->addWidget(save_);
  layout->addLayout(file_row);
  message_ = new QLabel(this);
  message_->setWordWrap(true);
  message_->setToolTip(tr("Why the last edit was refused"));
  layout->addWidget(message_);

  connect(steps_, &QListWidget::currentRowChanged, this, [this](int row) {
    refreshParameters();
    if (!updating_ && row >= 0) Q_EMIT rowSelected(row);
  });
  connect(remove_, &QPushButton::clicked, this, &PipelineDock::removeSelectedStep);
  connect(up_, &QPushButton::clicked, this, [this] { moveSelectedStep(-1); });
  connect(down_, &QPushButton::clicked, this, [this] { moveSelectedStep(+1); });
  connect(run_step_, &QPushButton::clicked, this, [this] {
    const int row = selectedRow();
    Q_EMIT runStepRequested(row <= 0 ? 0 : row - 1);
  });
  connect(run_all_, &QPushButton::clicked, this, &PipelineDock::runAllRequested);
  connect(load_, &QPushButton::clicked, this, &PipelineDock::loadRequested);
  connect(save_, &QPushButton::clicked, this, &PipelineDock::saveRequested);
  connect(parameters_, &QTableWidget::cellChanged, this, &PipelineDock::onParameterChanged);
  refreshList();
}

void PipelineDock::setPipeline(const Pipeline& pipeline) {
  const int row = selectedRow();
  pipeline_ = pipeline;
  refreshList();
  selectRow(std::min(std::max(row, 0), static_cast<int>(pipeline_.steps.size())));
}

void PipelineDock::selectRow(int row) {
  steps_->setCurrentRow(row);
}

int PipelineDock::selectedRow() const {
  return steps_->currentRow();
}

bool PipelineDock::autoRun() const {
  return auto_run_->isChecked();
}

void PipelineDock::setAutoRun(bool on) {
  auto_run_->setChecked(on);
}

void PipelineDock::setOutputsAvailable(int count) {
  outputs_available_ = count;
  for (int row = 0; row < steps_->count(); ++row) {
    QListWidgetItem* item = steps_->item(row);
    item->setForeground(row < count ? palette().text() : palette().placeholderText());
  }
}

void PipelineDock::setBusy(bool busy) {
  for (QWidget* widget : std::initializer_list<QWidget*>{add_, remove_, up_, down_, run_step_, run_all_, load_})
    widget->setEnabled(!busy);
}

void PipelineDock::addStep(const QString& op) {
  const OpInfo* info = findPipelineOp(op.toStdString());
  if (info == nullptr) return;
  Pipeline after = pipeline_;
  PipelineStep step;
  step.op = info->name;
  if (info->takes_image) step.image_param = "reference.png";
  const int row = selectedRow();
  const auto at = static_cast<std::size_t>(std::clamp(row, 0, static_cast<int>(after.steps.size())));
  after.steps.insert(after.steps.begin() + static_cast<std::ptrdiff_t>(at), step);
  emitEdit(after, tr("Add %1").arg(op));
  selectRow(static_cast<int>(at) + 1);
}

void PipelineDock::removeSelectedStep() {
  const int row = selectedRow();
  if (row < 1 || row > static_cast<int>(pipeline_.steps.size())) return;
  Pipeline after = pipeline_;
  const QString op = qs(after.steps[static_cast<std::size_t>(row - 1)].op);
  after.steps.erase(after.steps.begin() + (row - 1));
  emitEdit(after, tr("Remove %1").arg(op));
}

void PipelineDock::moveSelectedStep(int delta) {
  const int row = selectedRow();
  const int target = row + delta;
  const int count = static_cast<int>(pipeline_.steps.size());
  if (row < 1 || row > count || target < 1 || target > count) return;
  Pipeline after = pipeline_;
  std::swap(after.steps[static_cast<std::size_t>(row - 1)], after.steps[static_cast<std::size_t>(target - 1)]);
  emitEdit(after, tr("Move %1").arg(qs(after.steps[static_cast<std::size_t>(target - 1)].op)));
  selectRow(target);
}

bool PipelineDock::setParameter(int step_index, const QString& name, double value) {
  if (step_index < 0 || step_index >= static_cast<int>(pipeline_.steps.size())) return false;
  Pipeline after = pipeline_;
  PipelineStep& step = after.steps[static_cast<std::size_t>(step_index)];
  step.params[name.toStdString()] = value;
  if (Status status = after.validate(); !status) {
    message_->setText(qs(status.message()));
    refreshParameters();
    return false;
  }
  message_->clear();
  emitEdit(after, tr("Set %1 %2 = %3").arg(qs(step.op), name).arg(value));
  return true;
}

void PipelineDock::emitEdit(Pipeline after, const QString& description) {
  after.base_directory = pipeline_.base_directory;
  Q_EMIT pipelineEdited(after, description);
}

void PipelineDock::refreshList() {
  updating_ = true;
  const int row = steps_->currentRow();
  steps_->clear();
  auto* input = new QListWidgetItem(tr("0. input image"), steps_);
  input->setToolTip(tr("The input as loaded (rectified for a two-camera rig)"));
  for (std::size_t i = 0; i < pipeline_.steps.size(); ++i) {
    auto* item = new QListWidgetItem(stepLabel(static_cast<int>(i) + 1, pipeline_.steps[i]), steps_);
    if (const OpInfo* info = findPipelineOp(pipeline_.steps[i].op)) item->setToolTip(qs(info->summary));
  }
  steps_->setCurrentRow(std::min(row, steps_->count() - 1));
  updating_ = false;
  setOutputsAvailable(outputs_available_);
  refreshParameters();
}

void PipelineDock::refreshParameters() {
  updating_ = true;
  parameters_->setRowCount(0);
  const int row = selectedRow();
  if (row >= 1 && row <= static_cast<int>(pipeline_.steps.size())) {
    const PipelineStep& step = pipeline_.steps[static_cast<std::size_t>(row - 1)];
    if (const OpInfo* info = findPipelineOp(step.op)) {
      parameters_->setRowCount(static_cast<int>(info->parameters.size()));
      for (std::size_t i = 0; i < info->parameters.size(); ++i) {
        const OpParameter& parameter = info->parameters[i];
        auto* name = new QTableWidgetItem(qs(parameter.name));
        name->setFlags(Qt::ItemIsEnabled);
        name->setToolTip(qs(parameter.description));
        auto* value = new QTableWidgetItem(QString::number(step.param(parameter.name), 'g', 10));
        value->setToolTip(qs(parameter.description));
        parameters_->setItem(static_cast<int>(i), 0, name);
        parameters_->setItem(static_cast<int>(i), 1, value);
      }
    }
  }
  updating_ = false;
}

void PipelineDock::onParameterChanged(int row, int column) {
  if (updating_ || column != 1) return;
  const int step_row = selectedRow();
  QTableWidgetItem* name = parameters_->item(row, 0);
  QTableWidgetItem* value = parameters_->item(row, 1);
  if (name == nullptr || value == nullptr) return;
  bool ok = false;
  const double number = value->text().toDouble(&ok);
  if (!ok) {
    message_->setText(tr("%1: '%2' is not a number").arg(name->text(), value->text()));
    refreshParameters();
    return;
  }
  setParameter(step_row - 1, name->text(), number);
}

}  // namespace seampilot::gui
