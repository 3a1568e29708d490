// The Edge picker dock (seed 000 §3 step 5): the picking tool (seed, area, line, polyline, arc,
// erase, pan), the list of seams in their colours (recolour, remove, clear) and the magnifier.
// The dock only shows the seams and asks for edits; the main window applies them (undoable).
#pragma once

#include <QColor>
#include <QWidget>
#include <map>

#include "seampilot/core/seams.h"
#include "seampilot/gui/image_view.h"

class QButtonGroup;
class QListWidget;
class QPushButton;
class QSpinBox;
class QToolButton;

namespace seampilot::gui {

class Magnifier;

class EdgePickerDock : public QWidget {
  Q_OBJECT

 public:
  explicit EdgePickerDock(QWidget* parent = nullptr);

  void setSeams(const seampilot::SeamSet& seams);
  void setTool(PickTool tool);
  [[nodiscard]] PickTool tool() const { return tool_; }
  [[nodiscard]] int clickRadius() const;
  void setClickRadius(int radius);
  [[nodiscard]] Magnifier* magnifier() const { return magnifier_; }
  [[nodiscard]] QListWidget* seamList() const { return seams_; }
  [[nodiscard]] QToolButton* toolButton(PickTool tool) const;
  // Id of the selected seam, 0 when none.
  [[nodiscard]] int selectedSeam() const;

 Q_SIGNALS:
  void toolChanged(PickTool tool);
  void removeRequested(int seam_id);
  void recolorRequested(int seam_id, const QColor& colour);
  void clearRequested();

 private:
  PickTool tool_ = PickTool::kSeed;
  std::map<PickTool, QToolButton*> tool_buttons_;
  QButtonGroup* tools_ = nullptr;
  QListWidget* seams_ = nullptr;
  QPushButton* recolor_ = nullptr;
  QPushButton* remove_ = nullptr;
  QPushButton* clear_ = nullptr;
  QSpinBox* radius_ = nullptr;
  Magnifier* magnifier_ = nullptr;
};

}  // namespace seampilot::gui
