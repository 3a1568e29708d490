// The remote cockpit (seed 001: processed images to a remote control cockpit over wireless
// LAN; issue 7 §5): a small HTTP server on Qt Network serving
//   GET /               a page showing the stream
//   GET /stream         the annotated live view as MJPEG (multipart/x-mixed-replace), any browser
//   GET /snapshot.jpg   the latest frame
//   GET /targets        the targets with their distances as JSON
// at a configurable frame rate and JPEG quality. It listens on localhost unless another
// address is named, and then requires an access token (?token=... or "Authorization: Bearer
// ..."); a missing or wrong token gets 401 and nothing else.
//
// Lives on the GUI thread (QTcpServer); publishFrame()/publishTargets() store the newest data,
// a timer pushes it to the stream clients, so a slow client never blocks the caller.
#pragma once

#include <QByteArray>
#include <QHostAddress>
#include <QObject>
#include <QString>
#include <QTimer>
#include <opencv2/core.hpp>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/stereo_tracker.h"

class QTcpServer;
class QTcpSocket;

namespace seampilot::gui {

struct CockpitServerOptions {
  QHostAddress address = QHostAddress(QHostAddress::LocalHost);
  quint16 port = 0;        // 0: any free port (see CockpitServer::port())
  QString token;           // required (non-empty) unless the address is loopback
  double frame_rate = 10;  // stream frames per second, (0, 60]
  int jpeg_quality = 80;   // 1..100
};

class CockpitServer : public QObject {
  Q_OBJECT

 public:
  explicit CockpitServer(QObject* parent = nullptr);
  ~CockpitServer() override;

  // Errors: options out of range, a non-loopback address without a token, the port taken.
  Status start(const CockpitServerOptions& options);
  void stop();
  [[nodiscard]] bool isListening() const;
  [[nodiscard]] quint16 port() const;
  [[nodiscard]] int streamClients() const { return int(streams_.size()); }

  // The newest annotated view (BGR or grey); encoded once here.
  void publishFrame(const cv::Mat& image);
  // The targets as /targets serves them: [{"id", "state", "colour", "distance_mm", "robot_mm",
  // "sigma_mm", "left_px"}].
  void publishTargets(const std::vector<Target>& targets);
  [[nodiscard]] static QByteArray targetsJson(const std::vector<Target>& targets);

 private:
  void onNewConnection();
  void onReadyRead(QTcpSocket* socket);
  void pushFrame();
  bool authorised(const QByteArray& target, const QByteArray& headers) const;
  static void reply(QTcpSocket* socket, const QByteArray& status, const QByteArray& type, const QByteArray& body,
                    const QByteArray& extra_headers = {});

  QTcpServer* server_ = nullptr;
  QTimer timer_;
  CockpitServerOptions options_;
  QByteArray jpeg_;
  QByteArray targets_json_ = "[]";
  std::vector<QTcpSocket*> streams_;
};

}  // namespace seampilot::gui
