#include "seampilot/gui/edge_picker_dock.h"

#include <QButtonGroup>
#include <QColorDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QListWidget>
#include <QPixmap>
#include <QPushButton>
#include <QSpinBox>
#include <QToolButton>
#include <QVBoxLayout>

#include "seampilot/gui/magnifier.h"

namespace seampilot::gui {
namespace {

QColor qColour(const cv::Scalar& bgr) {
  return QColor(static_cast<int>(bgr[2]), static_cast<int>(bgr[1]), static_cast<int>(bgr[0]));
}

}  // namespace

EdgePickerDock::EdgePickerDock(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  auto* grid = new QGridLayout();
  tools_ = new QButtonGroup(this);
  tools_->setExclusive(true);
  struct ToolInfo {
    PickTool tool;
    QString name, shortcut, tip;
  };
  const std::vector<ToolInfo> infos = {
      {PickTool::kSeed, tr("Seed"), QStringLiteral("S"),
       tr("Click on an edge: the connected edge pixels become a seam")},
      {PickTool::kArea, tr("Area"), QStringLiteral("A"), tr("Drag a rectangle: its free edge pixels become a seam")},
      {PickTool::kLine, tr("Line"), QStringLiteral("L"), tr("Drag a straight seam (drawn: no edge in the other view)")},
      {PickTool::kPolyline, tr("Polyline"), QStringLiteral("P"),
       tr("Click the corners, double-click or Enter to finish, Esc to cancel")},
      {PickTool::kArc, tr("Arc"), QStringLiteral("C"),
       tr("Click the arc's start, a point on it and its end (each on a feature both views show); Esc to "
          "cancel")},
      {PickTool::kErase, tr("Erase"), QStringLiteral("E"), tr("Drag a rectangle: seam pixels inside it are removed")},
      {PickTool::kPan, tr("Pan"), QStringLiteral("H"),
       tr("Drag to move the image (the middle button pans with any tool)")},
  };
  int index = 0;
  for (const ToolInfo& info : infos) {
    auto* button = new QToolButton(this);
    button->setText(info.name);
    button->setCheckable(true);
    button->setShortcut(QKeySequence(info.shortcut));
    button->setToolTip(QStringLiteral("%1 (%2)").arg(info.tip, info.shortcut));
    button->setObjectName(QStringLiteral("tool") + info.name);
    button->setToolButtonStyle(Qt::ToolButtonTextOnly);
    button->setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Fixed);
    tools_->addButton(button, static_cast<int>(info.tool));
    tool_buttons_[info.tool] = button;
    grid->addWidget(button, index / 3, index % 3);
    ++index;
  }
  tool_buttons_[PickTool::kSeed]->setChecked(true);
  layout->addLayout(grid);
  connect(tools_, &QButtonGroup::idClicked, this, [this](int id) {
    tool_ = static_cast<PickTool>(id);
    Q_EMIT toolChanged(tool_);
  });

  auto* form = new QFormLayout();
  radius_ = new QSpinBox(this);
  radius_->setRange(0, 100);
  radius_->setValue(8);
  radius_->setSuffix(tr(" px"));
  radius_->setToolTip(tr("How far from a seed click an edge pixel is searched"));
  form->addRow(tr("Click radius"), radius_);
  layout->addLayout(form);

  seams_ = new QListWidget(this);
  seams_->setObjectName(QStringLiteral("seamList"));
  seams_->setToolTip(tr("The picked seams in their colours; double-click to change a colour"));
  layout->addWidget(seams_, 1);
  auto* row = new QHBoxLayout();
  recolor_ = new QPushButton(tr("Colour…"), this);
  recolor_->setToolTip(tr("Choose another colour for the selected seam"));
  remove_ = new QPushButton(tr("Remove"), this);
  remove_->setToolTip(tr("Remove the selected seam (Del)"));
  remove_->setShortcut(QKeySequence::Delete);
  clear_ = new QPushButton(tr("Clear"), this);
  clear_->setToolTip(tr("Remove every seam"));
  row->addWidget(recolor_);
  row->addWidget(remove_);
  row->addWidget(clear_);
  layout->addLayout(row);
  magnifier_ = new Magnifier(this);
  layout->addWidget(magnifier_, 1);

  auto ask_colour = [this] {
    const int id = selectedSeam();
    if (id == 0) return;
    const QColor colour = QColorDialog::getColor(seams_->currentItem()->data(Qt::UserRole + 1).value<QColor>(), this,
                                                 tr("Seam %1 colour").arg(id));
    if (colour.isValid()) Q_EMIT recolorRequested(id, colour);
  };
  connect(recolor_, &QPushButton::clicked, this, ask_colour);
  connect(seams_, &QListWidget::itemDoubleClicked, this, ask_colour);
  connect(remove_, &QPushButton::clicked, this, [this] {
    if (const int id = selectedSeam(); id != 0) Q_EMIT removeRequested(id);
  });
  connect(clear_, &QPushButton::clicked, this, &EdgePickerDock::clearRequested);
}

void EdgePickerDock::setSeams(const SeamSet& seams) {
  const int selected = selectedSeam();
  seams_->clear();
  for (const Seam& seam : seams.seams()) {
    auto* item = new QListWidgetItem(seams_);
    item->setText(tr("Seam %1: %2 px%3")
                      .arg(seam.id)
                      .arg(seam.pixels.size())
                      .arg(seam.origin == Seam::Origin::Drawn ? tr(", drawn") : QString()));
    QPixmap swatch(14, 14);
    swatch.fill(qColour(seam.color));
    item->setIcon(QIcon(swatch));
    item->setData(Qt::UserRole, seam.id);
    item->setData(Qt::UserRole + 1, qColour(seam.color));
    item->setToolTip(tr("Seam %1, %2 pixels").arg(seam.id).arg(seam.pixels.size()));
    if (seam.id == selected) seams_->setCurrentItem(item);
  }
}

void EdgePickerDock::setTool(PickTool tool) {
  tool_ = tool;
  tool_buttons_.at(tool)->setChecked(true);
  Q_EMIT toolChanged(tool);
}

int EdgePickerDock::clickRadius() const {
  return radius_->value();
}

void EdgePickerDock::setClickRadius(int radius) {
  radius_->setValue(radius);
}

QToolButton* EdgePickerDock::toolButton(PickTool tool) const {
  return tool_buttons_.at(tool);
}

int EdgePickerDock::selectedSeam() const {
  const QListWidgetItem* item = seams_->currentItem();
  return item == nullptr ? 0 : item->data(Qt::UserRole).toInt();
}

}  // namespace seampilot::gui
