// The cockpit server against a real HTTP client (QNetworkAccessManager, and a raw socket for
// the MJPEG stream) on loopback.
#include "../../src/gui/cockpit_server.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <QEventLoop>
#include <QNetworkAccessManager>
#include <QNetworkReply>
#include <QNetworkRequest>
#include <QTcpSocket>
#include <QTimer>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "gui_test_support.h"

namespace seampilot::gui {
namespace {

using ::testing::HasSubstr;

struct HttpResult {
  int status = 0;
  QByteArray body;
  QByteArray content_type;
};

HttpResult get(quint16 port, const QString& path, const QByteArray& authorization = {}) {
  QNetworkAccessManager manager;
  QNetworkRequest request(QUrl(QStringLiteral("http://127.0.0.1:%1%2").arg(port).arg(path)));
  if (!authorization.isEmpty()) request.setRawHeader("Authorization", authorization);
  QNetworkReply* reply = manager.get(request);
  QEventLoop loop;
  QObject::connect(reply, &QNetworkReply::finished, &loop, &QEventLoop::quit);
  QTimer::singleShot(5000, &loop, &QEventLoop::quit);
  loop.exec();
  HttpResult result;
  result.status = reply->attribute(QNetworkRequest::HttpStatusCodeAttribute).toInt();
  result.body = reply->readAll();
  result.content_type = reply->header(QNetworkRequest::ContentTypeHeader).toByteArray();
  reply->deleteLater();
  return result;
}

cv::Mat testFrame() {
  cv::Mat frame(120, 160, CV_8UC3, cv::Scalar(30, 60, 90));
  cv::rectangle(frame, cv::Rect(40, 30, 50, 40), cv::Scalar(0, 220, 255), cv::FILLED);
  return frame;
}

std::vector<Target> testTargets() {
  Target tracked;
  tracked.id = 1;
  tracked.state = TargetState::kTracked;
  tracked.colour = TargetColour::kBlue;
  tracked.distance_mm = 812.5;
  tracked.robot_point = Eigen::Vector3d(100, 200, 300);
  tracked.sigma_mm = 2.5;
  Target doubtful;
  doubtful.id = 2;
  doubtful.state = TargetState::kUntrustworthy;
  doubtful.colour = TargetColour::kYellow;
  return {tracked, doubtful};
}

TEST(CockpitServer, ServesTargetsSnapshotAndPageOnLocalhost) {
  test::application();
  CockpitServer server;
  ASSERT_TRUE(server.start({}));
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(get(server.port(), QStringLiteral("/snapshot.jpg")).status, 503);  // nothing published yet
  server.publishFrame(testFrame());
  server.publishTargets(testTargets());
  const HttpResult targets = get(server.port(), QStringLiteral("/targets"));
  ASSERT_EQ(targets.status, 200);
  EXPECT_EQ(targets.content_type, "application/json");
  const nlohmann::json json = nlohmann::json::parse(targets.body.toStdString());
  ASSERT_EQ(json.size(), 2u);
  EXPECT_EQ(json[0]["colour"], "blue");
  EXPECT_DOUBLE_EQ(json[0]["distance_mm"].get<double>(), 812.5);
  EXPECT_DOUBLE_EQ(json[0]["robot_mm"][2].get<double>(), 300);
  EXPECT_EQ(json[1]["state"], "untrustworthy");
  EXPECT_TRUE(json[1]["distance_mm"].is_null());
  const HttpResult snapshot = get(server.port(), QStringLiteral("/snapshot.jpg"));
  ASSERT_EQ(snapshot.status, 200);
  const std::vector<unsigned char> bytes(snapshot.body.begin(), snapshot.body.end());
  const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
  ASSERT_EQ(decoded.size(), cv::Size(160, 120));
  EXPECT_LT(cv::norm(decoded, testFrame(), cv::NORM_L1) / double(decoded.total() * 3), 4.0);
  EXPECT_THAT(get(server.port(), QStringLiteral("/")).body.toStdString(), HasSubstr("<img src=\"/stream\""));
  EXPECT_EQ(get(server.port(), QStringLiteral("/nothing")).status, 404);
}

TEST(CockpitServer, StreamsMjpegParts) {
  test::application();
  CockpitServer server;
  CockpitServerOptions options;
  options.frame_rate = 30;
  ASSERT_TRUE(server.start(options));
  server.publishFrame(testFrame());
  QTcpSocket socket;
  socket.connectToHost(QHostAddress::LocalHost, server.port());
  ASSERT_TRUE(socket.waitForConnected(3000));
  socket.write("GET /stream HTTP/1.1\r\nHost: localhost\r\n\r\n");
  QByteArray received;
  QElapsedTimer clock;
  clock.start();
  while (received.count("Content-Type: image/jpeg") < 3 && clock.elapsed() < 5000) {
    QEventLoop loop;
    QTimer::singleShot(20, &loop, &QEventLoop::quit);
    loop.exec();
    received += socket.readAll();
  }
  EXPECT_TRUE(received.startsWith("HTTP/1.1 200 OK"));
  EXPECT_TRUE(received.contains("multipart/x-mixed-replace; boundary=seampilotframe"));
  EXPECT_GE(received.count("--seampilotframe\r\nContent-Type: image/jpeg"), 3);
  EXPECT_EQ(server.streamClients(), 1);
  socket.disconnectFromHost();
}

TEST(CockpitServer, TokenRequiredOffLocalhostAndWrongTokenGets401) {
  test::application();
  CockpitServer server;
  CockpitServerOptions anywhere;
  anywhere.address = QHostAddress(QHostAddress::AnyIPv4);
  EXPECT_THAT(server.start(anywhere).message(), HasSubstr("needs an access token"));
  EXPECT_FALSE(server.isListening());
  anywhere.token = QStringLiteral("s3cret-token");
  ASSERT_TRUE(server.start(anywhere));
  server.publishFrame(testFrame());
  server.publishTargets(testTargets());
  for (const QString& path : {QStringLiteral("/targets"), QStringLiteral("/stream"), QStringLiteral("/snapshot.jpg")}) {
    const HttpResult missing = get(server.port(), path);
    EXPECT_EQ(missing.status, 401) << path.toStdString();
    EXPECT_FALSE(missing.body.contains("distance_mm"));
    EXPECT_FALSE(missing.body.contains("\xff\xd8"));  // no JPEG
  }
  EXPECT_EQ(get(server.port(), QStringLiteral("/targets?token=wrong")).status, 401);
  EXPECT_EQ(get(server.port(), QStringLiteral("/targets"), "Bearer s3cret-tokeX").status, 401);
  EXPECT_EQ(get(server.port(), QStringLiteral("/targets?token=s3cret-token")).status, 200);
  const HttpResult bearer = get(server.port(), QStringLiteral("/targets"), "Bearer s3cret-token");
  EXPECT_EQ(bearer.status, 200);
  EXPECT_TRUE(bearer.body.contains("distance_mm"));
}

TEST(CockpitServer, BadOptionsAndRequests) {
  test::application();
  CockpitServer server;
  CockpitServerOptions options;
  options.frame_rate = 0;
  EXPECT_THAT(server.start(options).message(), HasSubstr("frame rate"));
  options = {};
  options.jpeg_quality = 101;
  EXPECT_THAT(server.start(options).message(), HasSubstr("JPEG quality"));
  ASSERT_TRUE(server.start({}));
  CockpitServer second;
  CockpitServerOptions same_port;
  same_port.port = server.port();
  EXPECT_THAT(second.start(same_port).message(), HasSubstr("cannot listen"));
  QTcpSocket socket;
  socket.connectToHost(QHostAddress::LocalHost, server.port());
  ASSERT_TRUE(socket.waitForConnected(3000));
  socket.write("POST /targets HTTP/1.1\r\n\r\n");
  QByteArray received;
  QElapsedTimer clock;
  clock.start();
  while (!received.contains("\r\n\r\n") && clock.elapsed() < 3000) {
    QEventLoop loop;
    QTimer::singleShot(20, &loop, &QEventLoop::quit);
    loop.exec();
    received += socket.readAll();
  }
  EXPECT_TRUE(received.startsWith("HTTP/1.1 405"));
}

}  // namespace
}  // namespace seampilot::gui
