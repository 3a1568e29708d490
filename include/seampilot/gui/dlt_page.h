// The calibration dialog's DLT rig page (seed 001 §3.2-3.4; docs/calibration.md "DLT target rig"
// and "GUI"): the layout YAML and the left / right images as `seampilot-cli calibrate dlt` takes
// them; the LoG targets detected on the worker, drawn over both images and numbered by the
// layout's guesses; per-camera reprojection RMS; the 3D error against distance (500 to 1500 mm)
// as a line chart like seed Fig. 9 (predicted, bound, measured leave-one-out); the verdict; Save
// writes dlt.yml, report.json, report.txt and accuracy.png.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "seampilot/core/dlt_rig.h"
#include "seampilot/gui/calibration_page.h"

class QCheckBox;
class QChartView;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;

namespace seampilot::gui {

CalibrationQuality judgeDltRig(const seampilot::DltRigCalibration& calibration);

class DltPage : public CalibrationPage {
  Q_OBJECT

 public:
  explicit DltPage(QWidget* parent = nullptr);

  void setLayoutFile(const QString& file);
  void setImages(const QString& left, const QString& right);
  void setTargetRadius(double px);
  void setDarkTargets(bool dark);
  void setMatchDistance(double px);

  bool save(const QString& dir) override;
  [[nodiscard]] bool hasResult() const override { return calibration_.has_value(); }
  [[nodiscard]] const seampilot::DltRigCalibration* result() const { return calibration_ ? &*calibration_ : nullptr; }
  // The numbered detections (target i or nullopt) per camera, 0 left, 1 right.
  [[nodiscard]] const std::vector<std::optional<Eigen::Vector2d>>& numbered(int camera) const {
    return numbered_[camera == 0 ? 0 : 1];
  }
  [[nodiscard]] QString rmsText() const;
  [[nodiscard]] QImage overlayPicture() const;

 protected:
  Job prepare() override;
  bool accept(PageOutcomePtr outcome) override;

 private:
  void showResult();
  void updateChart();

  std::optional<seampilot::DltRigCalibration> calibration_;
  std::vector<std::optional<Eigen::Vector2d>> numbered_[2];
  std::vector<seampilot::DetectedTarget> detections_[2];
  QString image_files_[2];

  QLineEdit* layout_edit_ = nullptr;
  QLineEdit* left_edit_ = nullptr;
  QLineEdit* right_edit_ = nullptr;
  QDoubleSpinBox* radius_ = nullptr;
  QDoubleSpinBox* match_ = nullptr;
  QCheckBox* dark_ = nullptr;
  PictureView* overlay_ = nullptr;
  QChartView* chart_view_ = nullptr;
  QLabel* rms_label_ = nullptr;
};

}  // namespace seampilot::gui
