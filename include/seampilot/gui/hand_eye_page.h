// The calibration dialog's hand-eye page (eye in hand F_T_C; docs/calibration.md "Hand-eye" and
// "GUI"): inputs as `seampilot-cli calibrate handeye` takes them (a samples / pose file of
// W_T_F with its images or detections, optional images assigned to the samples in order, the
// camera file, the board). Loading the samples shows the pose-diversity score and its warnings
// before any solve; the solve (detection where needed, the five cv::calibrateHandEye methods,
// the joint refinement) runs on the worker; the methods side by side in a table, the per-pose
// residuals (mm and degrees) as a chart, the verdict; Save writes handeye.yml, report.json,
// report.txt and samples/ (images + samples.yml with the detections: re-solvable later).
#pragma once

#include <optional>

#include "seampilot/core/calibration.h"
#include "seampilot/core/hand_eye.h"
#include "seampilot/gui/calibration_page.h"

class QChartView;
class QLabel;
class QLineEdit;
class QTableWidget;

namespace seampilot::gui {

CalibrationQuality judgeHandEye(const seampilot::HandEyeResult& result);

class HandEyePage : public CalibrationPage {
  Q_OBJECT

 public:
  explicit HandEyePage(QWidget* parent = nullptr);

  void setSamplesFile(const QString& file);
  // Image files or patterns given to the samples in order (for a pose file with poses only);
  // empty: the images named in the samples file.
  void setImages(const QStringList& images);
  void setCameraFile(const QString& file);
  void setBoard(const QString& spec);  // empty: the samples file's board

  // Reads the samples file and shows the pose-diversity score and warnings (no solve). False
  // with the reader's message (naming the file and key) when it cannot be read.
  bool loadSamples();
  [[nodiscard]] const seampilot::PoseDiversity* diversity() const;
  [[nodiscard]] QString diversityText() const;

  bool save(const QString& dir) override;
  [[nodiscard]] bool hasResult() const override { return result_.has_value(); }
  [[nodiscard]] const seampilot::HandEyeResult* result() const { return result_ ? &*result_ : nullptr; }

 protected:
  Job prepare() override;
  bool accept(PageOutcomePtr outcome) override;

 private:
  void showDiversity(const seampilot::PoseDiversity& diversity, int samples_with_points, int sample_count);
  void showResult();
  void updateChart();

  std::optional<seampilot::PoseDiversity> diversity_;
  std::optional<seampilot::HandEyeResult> result_;
  seampilot::HandEyeSampleSet solved_samples_;  // absolute image paths, detections filled in

  QLineEdit* samples_edit_ = nullptr;
  QLineEdit* images_edit_ = nullptr;
  QLineEdit* camera_edit_ = nullptr;
  QLineEdit* board_edit_ = nullptr;
  QLabel* diversity_label_ = nullptr;
  QTableWidget* methods_ = nullptr;
  QChartView* chart_view_ = nullptr;
  QLabel* summary_ = nullptr;
};

}  // namespace seampilot::gui
