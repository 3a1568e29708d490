// The calibration dialog's PSVS page (seed 000 eqs. 7-9; docs/calibration.md "PSVS" and "GUI"):
// the images as `seampilot-cli calibrate psvs` takes them (per board pose one image of the left
// virtual view, one of the right, and the board's measured depth), the board; detection and
// calibratePsvs on the worker; a_u, a_v, u_l0, u_r0, v_0, b, l, m with one-sigma uncertainties,
// the per-pose residuals of the b / l / m equations as a chart, the verdict; Save writes
// psvs.yml, report.json and report.txt.
#pragma once

#include <array>
#include <optional>

#include "seampilot/core/psvs_calibration.h"
#include "seampilot/gui/calibration_page.h"

class QChartView;
class QLabel;
class QLineEdit;
class QTableWidget;

namespace seampilot::gui {

CalibrationQuality judgePsvs(const seampilot::PsvsCalibration& calibration);

// One-sigma uncertainties in the order a_u, a_v, u_l0, u_r0, v_0 (px), b, l, m (mm): the
// first five from Zhang's standard deviations of each view (a_u, a_v, v_0 averaged over the
// two views, so sigma / 2 of the root sum of squares), b, l, m from the scatter of the three
// equations over the poses, s^2 (A^T A)^-1 with s^2 = sum r^2 / (3 N - 3). The latter does not
// include the effect of an a_u error (or a depth error) common to every pose.
std::array<double, 8> psvsUncertainties(const seampilot::PsvsCalibration& calibration);

class PsvsPage : public CalibrationPage {
  Q_OBJECT

 public:
  explicit PsvsPage(QWidget* parent = nullptr);

  // Files or patterns separated by ';' (sorted per pattern): the left and the right view.
  void setViews(const QStringList& left_view, const QStringList& right_view);
  void setDistances(const QString& text);  // mm, separated by ',' or spaces, one per pose
  void setBoard(const QString& spec);

  bool save(const QString& dir) override;
  [[nodiscard]] bool hasResult() const override { return calibration_.has_value(); }
  [[nodiscard]] const seampilot::PsvsCalibration* result() const { return calibration_ ? &*calibration_ : nullptr; }
  [[nodiscard]] std::array<double, 8> uncertainties() const { return uncertainties_; }

 protected:
  Job prepare() override;
  bool accept(PageOutcomePtr outcome) override;

 private:
  void showResult();
  void updateChart();

  std::optional<seampilot::PsvsCalibration> calibration_;
  std::array<double, 8> uncertainties_{};

  QLineEdit* left_edit_ = nullptr;
  QLineEdit* right_edit_ = nullptr;
  QLineEdit* distances_edit_ = nullptr;
  QLineEdit* board_edit_ = nullptr;
  QTableWidget* parameters_ = nullptr;
  QChartView* chart_view_ = nullptr;
  QLabel* summary_ = nullptr;
};

}  // namespace seampilot::gui
