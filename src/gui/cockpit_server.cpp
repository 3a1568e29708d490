#include "cockpit_server.h"

#include <QTcpServer>
#include <QTcpSocket>
#include <QUrlQuery>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace seampilot::gui {

namespace {

constexpr int kMaxRequestBytes = 8192;
const QByteArray kBoundary = "seampilotframe";

// Same time whatever the position of the first difference.
bool equalConstantTime(const QByteArray& a, const QByteArray& b) {
  if (a.size() != b.size()) return false;
  unsigned char difference = 0;
  for (qsizetype i = 0; i < a.size(); ++i) difference |= static_cast<unsigned char>(a[i] ^ b[i]);
  return difference == 0;
}

bool isLoopback(const QHostAddress& address) {
  return address.isLoopback() || address == QHostAddress(QHostAddress::LocalHost) ||
         address == QHostAddress(QHostAddress::LocalHostIPv6);
}

}  // namespace

CockpitServer::CockpitServer(QObject* parent) : QObject(parent), server_(new QTcpServer(this)) {
  connect(server_, &QTcpServer::newConnection, this, &CockpitServer::onNewConnection);
  connect(&timer_, &QTimer::timeout, this, &CockpitServer::pushFrame);
}

CockpitServer::~CockpitServer() {
  stop();
}

Status CockpitServer::start(const CockpitServerOptions& options) {
  stop();
  if (!(options.frame_rate > 0 && options.frame_rate <= 60)) {
    return Status::error(detail::concat("cockpit frame rate must be in (0, 60] fps, got ", options.frame_rate));
  }
  if (options.jpeg_quality < 1 || options.jpeg_quality > 100) {
    return Status::error(detail::concat("cockpit JPEG quality must be in [1, 100], got ", options.jpeg_quality));
  }
  if (!isLoopback(options.address) && options.token.isEmpty()) {
    return Status::error("cockpit: listening on " + options.address.toString().toStdString() +
                         " (not localhost) needs an access token");
  }
  if (!server_->listen(options.address, options.port)) {
    return Status::error(detail::concat("cockpit: cannot listen on ", options.address.toString().toStdString(), ":",
                                        options.port, ": ", server_->errorString().toStdString()));
  }
  options_ = options;
  timer_.start(std::max(1, int(std::lround(1000.0 / options.frame_rate))));
  return Status::ok();
}

void CockpitServer::stop() {
  timer_.stop();
  for (QTcpSocket* socket : streams_) socket->disconnectFromHost();
  streams_.clear();
  if (server_->isListening()) server_->close();
}

bool CockpitServer::isListening() const {
  return server_->isListening();
}

quint16 CockpitServer::port() const {
  return server_->serverPort();
}

void CockpitServer::publishFrame(const cv::Mat& image) {
  if (image.empty()) return;
  std::vector<unsigned char> encoded;
  if (!cv::imencode(".jpg", image, encoded, {cv::IMWRITE_JPEG_QUALITY, options_.jpeg_quality})) return;
  jpeg_ = QByteArray(reinterpret_cast<const char*>(encoded.data()), qsizetype(encoded.size()));
}

QByteArray CockpitServer::targetsJson(const std::vector<Target>& targets) {
  nlohmann::json list = nlohmann::json::array();
  for (const Target& target : targets) {
    nlohmann::json j;
    j["id"] = target.id;
    j["state"] = toString(target.state);
    j["colour"] = toString(target.colour);
    j["left_px"] = {target.left.x, target.left.y};
    const bool measured = target.state == TargetState::kTracked && target.distance_mm.has_value();
    j["distance_mm"] = measured ? nlohmann::json(*target.distance_mm) : nlohmann::json();
    j["robot_mm"] =
        measured ? nlohmann::json::array({target.robot_point.x(), target.robot_point.y(), target.robot_point.z()})
                 : nlohmann::json();
    j["sigma_mm"] = measured ? nlohmann::json(target.sigma_mm) : nlohmann::json();
    list.push_back(j);
  }
  return QByteArray::fromStdString(list.dump());
}

void CockpitServer::publishTargets(const std::vector<Target>& targets) {
  targets_json_ = targetsJson(targets);
}

void CockpitServer::onNewConnection() {
  while (QTcpSocket* socket = server_->nextPendingConnection()) {
    connect(socket, &QTcpSocket::readyRead, this, [this, socket] { onReadyRead(socket); });
    connect(socket, &QTcpSocket::disconnected, this, [this, socket] {
      streams_.erase(std::remove(streams_.begin(), streams_.end(), socket), streams_.end());
      socket->deleteLater();
    });
  }
}

bool CockpitServer::authorised(const QByteArray& target, const QByteArray& headers) const {
  if (options_.token.isEmpty()) return true;
  const QByteArray expected = options_.token.toUtf8();
  const qsizetype question = target.indexOf('?');
  if (question >= 0) {
    const QUrlQuery query(QString::fromUtf8(target.mid(question + 1)));
    if (query.hasQueryItem(QStringLiteral("token")) &&
        equalConstantTime(query.queryItemValue(QStringLiteral("token"), QUrl::FullyDecoded).toUtf8(), expected)) {
      return true;
    }
  }
  for (const QByteArray& line : headers.split('\n')) {
    const QByteArray trimmed = line.trimmed();
    if (trimmed.toLower().startsWith("authorization:")) {
      const QByteArray value = trimmed.mid(qsizetype(sizeof("authorization:") - 1)).trimmed();
      if (value.startsWith("Bearer ") && equalConstantTime(value.mid(7).trimmed(), expected)) return true;
    }
  }
  return false;
}

void CockpitServer::reply(QTcpSocket* socket, const QByteArray& status, const QByteArray& type, const QByteArray& body,
                          const QByteArray& extra_headers) {
  QByteArray response = "HTTP/1.1 " + status + "\r\nContent-Type: " + type +
                        "\r\nContent-Length: " + QByteArray::number(body.size()) +
                        "\r\nCache-Control: no-store\r\nConnection: close\r\n" + extra_headers + "\r\n" + body;
  socket->write(response);
  socket->disconnectFromHost();
}

void CockpitServer::onReadyRead(QTcpSocket* socket) {
  if (std::find(streams_.begin(), streams_.end(), socket) != streams_.end()) {
    socket->readAll();  // a stream client has nothing more to say
    return;
  }
  QByteArray request = socket->property("request").toByteArray() + socket->readAll();
  if (request.size() > kMaxRequestBytes) {
    reply(socket, "431 Request Header Fields Too Large", "text/plain", "request too large\n");
    return;
  }
  const qsizetype end = request.indexOf("\r\n\r\n");
  if (end < 0) {
    socket->setProperty("request", request);
    return;
  }
  const QByteArray head = request.left(end);
  const qsizetype line_end = head.indexOf("\r\n");
  const QByteArray request_line = line_end >= 0 ? head.left(line_end) : head;
  const QByteArray headers = line_end >= 0 ? head.mid(line_end + 2) : QByteArray();
  const QList<QByteArray> parts = request_line.split(' ');
  if (parts.size() != 3 || !parts[2].startsWith("HTTP/1.")) {
    reply(socket, "400 Bad Request", "text/plain", "bad request\n");
    return;
  }
  if (parts[0] != "GET") {
    reply(socket, "405 Method Not Allowed", "text/plain", "only GET\n", "Allow: GET\r\n");
    return;
  }
  const QByteArray& target = parts[1];
  if (!authorised(target, headers)) {
    reply(socket, "401 Unauthorized", "text/plain", "access token required\n", "WWW-Authenticate: Bearer\r\n");
    return;
  }
  const QByteArray path = target.left(target.indexOf('?') >= 0 ? target.indexOf('?') : target.size());
  if (path == "/targets") {
    reply(socket, "200 OK", "application/json", targets_json_ + "\n");
  } else if (path == "/snapshot.jpg") {
    if (jpeg_.isEmpty()) {
      reply(socket, "503 Service Unavailable", "text/plain", "no frame yet\n");
    } else {
      reply(socket, "200 OK", "image/jpeg", jpeg_);
    }
  } else if (path == "/stream") {
    socket->write("HTTP/1.1 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary=" + kBoundary +
                  "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n");
    streams_.push_back(socket);
  } else if (path == "/") {
    const QByteArray query = target.indexOf('?') >= 0 ? target.mid(target.indexOf('?')) : QByteArray();
    reply(socket, "200 OK", "text/html; charset=utf-8",
          "<!doctype html><title>SeamPilot cockpit</title><body style=\"margin:0;background:#000\">"
          "<img src=\"/stream" +
              query + "\" style=\"width:100%\"></body>\n");
  } else {
    reply(socket, "404 Not Found", "text/plain", "not found\n");
  }
}

void CockpitServer::pushFrame() {
  if (jpeg_.isEmpty() || streams_.empty()) return;
  const QByteArray part = "--" + kBoundary +
                          "\r\nContent-Type: image/jpeg\r\nContent-Length: " + QByteArray::number(jpeg_.size()) +
                          "\r\n\r\n" + jpeg_ + "\r\n";
  for (QTcpSocket* socket : streams_) {
    // A client that cannot keep up skips frames instead of queueing them without bound.
    if (socket->bytesToWrite() > 4 * jpeg_.size()) continue;
    socket->write(part);
  }
}

}  // namespace seampilot::gui
