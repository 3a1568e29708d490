// A magnifier of the area around the cursor (Edge picker dock): the image and the seams
// around one pixel, enlarged without smoothing, with a cross-hair on the pixel.
#pragma once

#include <QImage>
#include <QWidget>

namespace seampilot::gui {

class Magnifier : public QWidget {
  Q_OBJECT

 public:
  explicit Magnifier(QWidget* parent = nullptr);
  // The neighbourhood (odd width and height, the cursor's pixel in the middle); null clears.
  void setNeighbourhood(const QImage& neighbourhood);
  [[nodiscard]] const QImage& neighbourhood() const { return neighbourhood_; }
  [[nodiscard]] QSize sizeHint() const override { return {160, 160}; }

 protected:
  void paintEvent(QPaintEvent* event) override;

 private:
  QImage neighbourhood_;
};

}  // namespace seampilot::gui
