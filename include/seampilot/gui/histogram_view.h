// The Histogram dock: the grey-level histogram (pipeline.h greyHistogram) of the image shown,
// drawn with Qt Charts.
#pragma once

#include <QWidget>
#include <array>
#include <opencv2/core.hpp>

class QChartView;
class QLineSeries;
class QAreaSeries;
class QValueAxis;

namespace seampilot::gui {

class HistogramView : public QWidget {
  Q_OBJECT

 public:
  explicit HistogramView(QWidget* parent = nullptr);
  void setImage(const cv::Mat& image);
  [[nodiscard]] const std::array<int, 256>& counts() const { return counts_; }

 private:
  std::array<int, 256> counts_{};
  QChartView* view_ = nullptr;
  QLineSeries* upper_ = nullptr;
  QValueAxis* y_axis_ = nullptr;
};

}  // namespace seampilot::gui
