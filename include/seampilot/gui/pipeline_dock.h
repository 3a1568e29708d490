// The Processing pipeline dock (seed 000 §3 steps 3-4, "Combine Oper."): the steps in order
// (row 0 is the input image), add an op from the menu of all pipeline ops, remove, move up and
// down, edit the selected step's parameters, run one step or all, automatic run after every
// edit, load and save pipeline.yml. The dock does not own the pipeline: every edit is emitted
// as the whole new pipeline (for the undo stack) and shown once setPipeline() hands it back.
#pragma once

#include <QString>
#include <QWidget>

#include "seampilot/core/pipeline.h"

class QCheckBox;
class QLabel;
class QListWidget;
class QPushButton;
class QTableWidget;
class QToolButton;

namespace seampilot::gui {

class PipelineDock : public QWidget {
  Q_OBJECT

 public:
  explicit PipelineDock(QWidget* parent = nullptr);

  void setPipeline(const seampilot::Pipeline& pipeline);
  [[nodiscard]] const seampilot::Pipeline& pipeline() const { return pipeline_; }
  // Row shown: 0 = input, k = output of step k (1-based).
  void selectRow(int row);
  [[nodiscard]] int selectedRow() const;
  [[nodiscard]] bool autoRun() const;
  void setAutoRun(bool on);
  // Marks how many step outputs exist (rows past it are greyed out).
  void setOutputsAvailable(int count);
  void setBusy(bool busy);

  // Edits as a user would make them (menus and buttons call these too).
  void addStep(const QString& op);
  void removeSelectedStep();
  void moveSelectedStep(int delta);
  bool setParameter(int step_index, const QString& name, double value);

  QPushButton* runStepButton() const { return run_step_; }
  QPushButton* runAllButton() const { return run_all_; }
  QToolButton* addButton() const { return add_; }
  QTableWidget* parameterTable() const { return parameters_; }

 Q_SIGNALS:
  void pipelineEdited(const seampilot::Pipeline& after, const QString& description);
  void rowSelected(int row);
  void runStepRequested(int step_index);  // 0-based
  void runAllRequested();
  void loadRequested();
  void saveRequested();

 private:
  void refreshList();
  void refreshParameters();
  void onParameterChanged(int row, int column);
  void emitEdit(seampilot::Pipeline after, const QString& description);

  seampilot::Pipeline pipeline_;
  QListWidget* steps_ = nullptr;
  QTableWidget* parameters_ = nullptr;
  QToolButton* add_ = nullptr;
  QPushButton* remove_ = nullptr;
  QPushButton* up_ = nullptr;
  QPushButton* down_ = nullptr;
  QPushButton* run_step_ = nullptr;
  QPushButton* run_all_ = nullptr;
  QPushButton* load_ = nullptr;
  QPushButton* save_ = nullptr;
  QCheckBox* auto_run_ = nullptr;
  QLabel* message_ = nullptr;
  int outputs_available_ = 0;
  bool updating_ = false;
};

}  // namespace seampilot::gui
