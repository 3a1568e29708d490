// Undo/redo (QUndoStack) of seam and pipeline edits. A command holds the state before and
// after the edit; the edit has already been applied when the command is pushed, so the first
// redo() only re-shows it. `apply` puts a state back (the main window's setter).
#pragma once

#include <QUndoCommand>
#include <functional>
#include <map>

#include "seampilot/core/pipeline.h"
#include "seampilot/core/seams.h"
#include "seampilot/core/workflow.h"

namespace seampilot::gui {

// The seams and the picks that made them, as one undoable state.
struct SeamState {
  seampilot::SeamSet::Snapshot seams;
  std::map<int, seampilot::SeamPick> picks;
};

class SeamEditCommand : public QUndoCommand {
 public:
  using Apply = std::function<void(const SeamState&)>;
  SeamEditCommand(const QString& text, SeamState before, SeamState after, Apply apply);
  void undo() override;
  void redo() override;

 private:
  SeamState before_, after_;
  Apply apply_;
  bool first_ = true;
};

class PipelineEditCommand : public QUndoCommand {
 public:
  using Apply = std::function<void(const seampilot::Pipeline&)>;
  PipelineEditCommand(const QString& text, seampilot::Pipeline before, seampilot::Pipeline after, Apply apply);
  void undo() override;
  void redo() override;

 private:
  seampilot::Pipeline before_, after_;
  Apply apply_;
  bool first_ = true;
};

}  // namespace seampilot::gui
