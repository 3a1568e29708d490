// LiveView: coalesced repaints whatever the frame rate, clicks in image pixels.
#include "../../src/gui/live_view.h"

#include <gtest/gtest.h>

#include <QSignalSpy>
#include <QTest>
#include <thread>

#include "gui_test_support.h"

namespace seampilot::gui {
namespace {

TEST(LiveView, CoalescesFramesFromAnotherThreadIntoFewRepaints) {
  test::application();
  LiveView view;
  view.resize(640, 480);
  view.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&view));
  view.setRepaintInterval(40);
  // A camera thread delivering 200 frames as fast as it can.
  std::thread camera([&view] {
    for (int k = 0; k < 200; ++k) view.setFrame(cv::Mat(240, 320, CV_8UC3, cv::Scalar(k % 255, 0, 0)));
  });
  camera.join();
  QTest::qWait(200);
  EXPECT_EQ(view.framesReceived(), 200);
  EXPECT_GE(view.framesPainted(), 1);
  EXPECT_LE(view.framesPainted(), 10);  // redraws follow the timer, not the camera
}

TEST(LiveView, ClicksMapToImagePixelsThroughTheLetterbox) {
  test::application();
  LiveView view;
  view.resize(800, 400);  // a 2:1 widget around a 4:3 image: bars left and right
  view.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&view));
  view.setFrame(cv::Mat(480, 640, CV_8U, cv::Scalar(100)));
  view.setDisparity(cv::Mat(120, 160, CV_8UC3, cv::Scalar(0, 0, 255)));
  QTest::qWait(100);
  const QRectF rect = view.imageRect();
  EXPECT_NEAR(rect.height(), 400, 1e-9);
  EXPECT_NEAR(rect.width(), 400 * 640.0 / 480.0, 1e-9);
  EXPECT_NEAR(rect.left(), (800 - rect.width()) / 2, 1e-9);
  QSignalSpy clicked(&view, &LiveView::imageClicked);
  // The widget point over image pixel (320, 240): the image centre.
  const QPointF centre = rect.center();
  QTest::mouseClick(&view, Qt::LeftButton, Qt::NoModifier, centre.toPoint());
  ASSERT_EQ(clicked.count(), 1);
  const QPointF pixel = clicked.at(0).at(0).toPointF();
  EXPECT_NEAR(pixel.x(), 319.5, 1.0);
  EXPECT_NEAR(pixel.y(), 239.5, 1.0);
  // A click on the black bar is not on the image.
  QTest::mouseClick(&view, Qt::LeftButton, Qt::NoModifier, QPoint(10, 200));
  EXPECT_EQ(clicked.count(), 1);
  EXPECT_FALSE(view.imagePixelAt(QPointF(10, 200)).has_value());
}

}  // namespace
}  // namespace seampilot::gui
