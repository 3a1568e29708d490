#include "seampilot/gui/histogram_view.h"

#include <QAreaSeries>
#include <QChart>
#include <QChartView>
#include <QLineSeries>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>

#include "seampilot/core/pipeline.h"

namespace seampilot::gui {

HistogramView::HistogramView(QWidget* parent) : QWidget(parent) {
  auto* chart = new QChart();
  chart->legend()->hide();
  chart->setMargins(QMargins(2, 2, 2, 2));
  upper_ = new QLineSeries(chart);
  auto* area = new QAreaSeries(upper_);
  area->setColor(QColor(70, 130, 200));
  area->setBorderColor(QColor(40, 80, 140));
  chart->addSeries(area);
  auto* x_axis = new QValueAxis(chart);
  x_axis->setRange(0, 255);
  x_axis->setLabelFormat(QStringLiteral("%d"));
  x_axis->setTickCount(6);
  x_axis->setTitleText(tr("grey level"));
  y_axis_ = new QValueAxis(chart);
  y_axis_->setLabelFormat(QStringLiteral("%d"));
  y_axis_->setTitleText(tr("pixels"));
  chart->addAxis(x_axis, Qt::AlignBottom);
  chart->addAxis(y_axis_, Qt::AlignLeft);
  area->attachAxis(x_axis);
  area->attachAxis(y_axis_);
  view_ = new QChartView(chart, this);
  view_->setRenderHint(QPainter::Antialiasing);
  view_->setToolTip(tr("How many pixels of the shown image have each grey level (colour images: their grey version)"));
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(view_);
  setImage(cv::Mat());
}

void HistogramView::setImage(const cv::Mat& image) {
  counts_ = greyHistogram(image);
  QList<QPointF> points;
  points.reserve(256);
  for (int level = 0; level < 256; ++level) points.append(QPointF(level, counts_[static_cast<std::size_t>(level)]));
  upper_->replace(points);
  const int highest = *std::max_element(counts_.begin(), counts_.end());
  y_axis_->setRange(0, std::max(1, highest));
}

}  // namespace seampilot::gui
