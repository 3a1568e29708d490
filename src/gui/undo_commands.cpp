#include "seampilot/gui/undo_commands.h"

namespace seampilot::gui {

SeamEditCommand::SeamEditCommand(const QString& text, SeamState before, SeamState after, Apply apply)
    : QUndoCommand(text), before_(std::move(before)), after_(std::move(after)), apply_(std::move(apply)) {}

void SeamEditCommand::undo() {
  apply_(before_);
}

void SeamEditCommand::redo() {
  if (first_) {
    first_ = false;  // the edit is already applied
    return;
  }
  apply_(after_);
}

PipelineEditCommand::PipelineEditCommand(const QString& text, Pipeline before, Pipeline after, Apply apply)
    : QUndoCommand(text), before_(std::move(before)), after_(std::move(after)), apply_(std::move(apply)) {}

void PipelineEditCommand::undo() {
  apply_(before_);
}

void PipelineEditCommand::redo() {
  // Pipeline edits are applied by redo(), also the first time: the dock only proposes them.
  first_ = false;
  apply_(after_);
}

}  // namespace seampilot::gui
