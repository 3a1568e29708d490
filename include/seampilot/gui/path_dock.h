// The Path dock (seed 000 §3 steps 6-7): max seeds (2-100), trajectory points (3-1000), the
// seam profile and depth range, the buttons "Corresponding edges", "Trajectory points" and
// "Save values", and the results table (seam, x y z, yaw pitch roll, residual, sigma). Selecting
// a row emits pointSelected() so the image and the 3D view highlight that point. Each cell
// keeps the full double in Qt::UserRole (the text is rounded for reading).
#pragma once

#include <QString>
#include <QWidget>
#include <memory>
#include <vector>

#include "seampilot/core/weld_path.h"
#include "seampilot/core/workflow.h"

namespace Ui {
class PathDock;
}
class QPushButton;
class QTableWidget;

namespace seampilot::gui {

class PathDock : public QWidget {
  Q_OBJECT

 public:
  explicit PathDock(QWidget* parent = nullptr);
  ~PathDock() override;

  [[nodiscard]] seampilot::PathParameters parameters() const;
  void setParameters(const seampilot::PathParameters& parameters);
  [[nodiscard]] QString outputFile() const;
  void setOutputFile(const QString& file);

  void setPaths(const std::vector<seampilot::SeamPath>& paths);
  // Selects the table row of (seam, point) without emitting pointSelected().
  void selectPoint(int seam_id, int point_index);
  void setBusy(bool busy);

  [[nodiscard]] QTableWidget* table() const;
  [[nodiscard]] QPushButton* correspondButton() const;
  [[nodiscard]] QPushButton* trajectoryButton() const;
  [[nodiscard]] QPushButton* saveButton() const;

  static constexpr int kColumns = 9;  // seam x y z yaw pitch roll residual sigma

 Q_SIGNALS:
  void correspondRequested();
  void trajectoryRequested();
  void saveRequested();
  void pointSelected(int seam_id, int point_index);
  void parametersChanged();

 private:
  std::unique_ptr<Ui::PathDock> ui_;
  std::vector<std::pair<int, int>> rows_;  // (seam id, point index) of each row
  bool updating_ = false;
};

}  // namespace seampilot::gui
