// The serial transports: libserialport for real devices, termios on a file descriptor for
// pseudo-terminals (libserialport does not know /dev/pts/N), and the pty pair itself.
#include <fcntl.h>
#include <libserialport.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "seampilot/robot/transport.h"

namespace seampilot::robot {
namespace {

using detail::concat;

std::string errnoText() {
  return std::strerror(errno);
}

// ---- POSIX file descriptor (pty master, pty slave, tty opened through termios) ----

class FdTransport final : public Transport {
 public:
  FdTransport(int fd, std::string name, bool owns) : fd_(fd), name_(std::move(name)), owns_(owns) {}
  ~FdTransport() override {
    if (owns_ && fd_ >= 0) ::close(fd_);
  }

  Result<std::size_t> read(std::span<std::uint8_t> buffer, Duration timeout) override {
    if (failed_) return Status::error(name_ + ": the line is closed");
    if (!waitFor(POLLIN, timeout)) return failed_ ? Result<std::size_t>(Status::error(error_)) : std::size_t{0};
    const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
    if (n > 0) return static_cast<std::size_t>(n);
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return std::size_t{0};
    // EIO on a pty master means every slave descriptor closed; 0 is end of file.
    return fail(n == 0 ? name_ + ": end of file (peer closed)" : name_ + ": read failed: " + errnoText());
  }

  Status write(std::span<const std::uint8_t> bytes, Duration timeout) override {
    if (failed_) return Status::error(name_ + ": the line is closed");
    const TimePoint deadline = std::chrono::steady_clock::now() + timeout;
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && errno != EAGAIN && errno != EINTR) return fail(name_ + ": write failed: " + errnoText()).status();
      const Duration left = deadline - std::chrono::steady_clock::now();
      if (left <= Duration::zero() || !waitFor(POLLOUT, left)) {
        if (failed_) return Status::error(error_);
        return Status::error(concat(name_, ": write timed out after ", done, " of ", bytes.size(), " bytes"));
      }
    }
    return Status::ok();
  }

  [[nodiscard]] std::string name() const override { return name_; }

 private:
  Result<std::size_t> fail(std::string message) {
    failed_ = true;
    error_ = std::move(message);
    return Status::error(error_);
  }

  // ppoll for sub-millisecond timeouts (the ALTER cycle timing depends on them).
  bool waitFor(short events, Duration timeout) {
    pollfd descriptor{fd_, events, 0};
    const auto ns = std::max<Duration::rep>(0, timeout.count());
    timespec limit{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
    const int ready = ::ppoll(&descriptor, 1, &limit, nullptr);
    if (ready <= 0) return false;
    if ((descriptor.revents & events) != 0) return true;
    if ((descriptor.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
      fail(name_ + ((descriptor.revents & POLLHUP) ? ": hang-up (peer closed)" : ": device error"));
    }
    return false;
  }

  int fd_;
  std::string name_;
  bool owns_;
  bool failed_ = false;
  std::string error_;
};

Result<speed_t> termiosSpeed(int baud) {
  switch (baud) {
    case 1200:
      return B1200;
    case 2400:
      return B2400;
    case 4800:
      return B4800;
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    default:
      return Status::error(concat("baud ", baud, " is not a standard termios rate"));
  }
}

Status applyTermios(int fd, const std::string& name, const SerialSettings& settings) {
  termios options{};
  if (::tcgetattr(fd, &options) != 0) return Status::error(name + ": not a terminal: " + errnoText());
  ::cfmakeraw(&options);
  auto speed = termiosSpeed(settings.baud);
  if (!speed) return Status::error(name + ": " + speed.message());
  ::cfsetispeed(&options, *speed);
  ::cfsetospeed(&options, *speed);
  options.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | PARODD | CSTOPB | CRTSCTS);
  options.c_cflag |= CLOCAL | CREAD;
  options.c_cflag |= settings.data_bits == 5   ? CS5
                     : settings.data_bits == 6 ? CS6
                     : settings.data_bits == 7 ? CS7
                                               : CS8;
  if (settings.parity == Parity::kOdd) options.c_cflag |= PARENB | PARODD;
  if (settings.parity == Parity::kEven) options.c_cflag |= PARENB;
  if (settings.parity == Parity::kMark || settings.parity == Parity::kSpace) {
    return Status::error(name + ": mark/space parity needs libserialport (not available on this device)");
  }
  if (settings.stop_bits == 2) options.c_cflag |= CSTOPB;
  options.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  if (settings.flow_control == FlowControl::kXonXoff) options.c_iflag |= IXON | IXOFF;
  if (settings.flow_control == FlowControl::kRtsCts) options.c_cflag |= CRTSCTS;
  if (settings.flow_control == FlowControl::kDtrDsr) {
    return Status::error(name + ": DTR/DSR flow control needs libserialport (not available on this device)");
  }
  options.c_cc[VMIN] = 0;
  options.c_cc[VTIME] = 0;
  if (::tcsetattr(fd, TCSANOW, &options) != 0) return Status::error(name + ": tcsetattr failed: " + errnoText());
  return Status::ok();
}

// ---- libserialport ----

std::string spError(const char* what, const std::string& port) {
  char* message = sp_last_error_message();
  std::string text = concat(port, ": ", what, " failed", message ? std::string(": ") + message : std::string());
  if (message) sp_free_error_message(message);
  return text;
}

int millisecondsAtLeastOne(Duration timeout) {
  // libserialport reads 0 as "wait forever"; never pass it.
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(timeout + std::chrono::microseconds(999));
  return static_cast<int>(std::clamp<std::int64_t>(ms.count(), 1, 3600000));
}

class LibSerialPortTransport final : public Transport {
 public:
  LibSerialPortTransport(sp_port* port, std::string name) : port_(port), name_(std::move(name)) {}
  ~LibSerialPortTransport() override {
    sp_close(port_);
    sp_free_port(port_);
  }

  Result<std::size_t> read(std::span<std::uint8_t> buffer, Duration timeout) override {
    const int n = timeout <= Duration::zero()
                      ? sp_nonblocking_read(port_, buffer.data(), buffer.size())
                      : sp_blocking_read_next(port_, buffer.data(), buffer.size(),
                                              static_cast<unsigned>(millisecondsAtLeastOne(timeout)));
    if (n < 0) return Status::error(spError("read", name_));
    return static_cast<std::size_t>(n);
  }

  Status write(std::span<const std::uint8_t> bytes, Duration timeout) override {
    const int n =
        sp_blocking_write(port_, bytes.data(), bytes.size(), static_cast<unsigned>(millisecondsAtLeastOne(timeout)));
    if (n < 0) return Status::error(spError("write", name_));
    if (static_cast<std::size_t>(n) < bytes.size()) {
      return Status::error(concat(name_, ": write timed out after ", n, " of ", bytes.size(), " bytes"));
    }
    return Status::ok();
  }

  [[nodiscard]] std::string name() const override { return name_; }

 private:
  sp_port* port_;
  std::string name_;
};

}  // namespace

Status SerialSettings::check() const {
  if (baud <= 0) return Status::error(concat("baud must be positive, got ", baud));
  if (data_bits < 5 || data_bits > 8) return Status::error(concat("data bits must be 5..8, got ", data_bits));
  if (stop_bits != 1 && stop_bits != 2) return Status::error(concat("stop bits must be 1 or 2, got ", stop_bits));
  return Status::ok();
}

Result<Parity> parseParity(const std::string& text) {
  if (text == "none") return Parity::kNone;
  if (text == "odd") return Parity::kOdd;
  if (text == "even") return Parity::kEven;
  if (text == "mark") return Parity::kMark;
  if (text == "space") return Parity::kSpace;
  return Status::error("parity '" + text + "' is not one of none, odd, even, mark, space");
}

Result<FlowControl> parseFlowControl(const std::string& text) {
  if (text == "none") return FlowControl::kNone;
  if (text == "xonxoff") return FlowControl::kXonXoff;
  if (text == "rtscts") return FlowControl::kRtsCts;
  if (text == "dtrdsr") return FlowControl::kDtrDsr;
  return Status::error("flow control '" + text + "' is not one of none, xonxoff, rtscts, dtrdsr");
}

std::string toString(Parity parity) {
  switch (parity) {
    case Parity::kNone:
      return "none";
    case Parity::kOdd:
      return "odd";
    case Parity::kEven:
      return "even";
    case Parity::kMark:
      return "mark";
    case Parity::kSpace:
      return "space";
  }
  return "?";
}

std::string toString(FlowControl flow_control) {
  switch (flow_control) {
    case FlowControl::kNone:
      return "none";
    case FlowControl::kXonXoff:
      return "xonxoff";
    case FlowControl::kRtsCts:
      return "rtscts";
    case FlowControl::kDtrDsr:
      return "dtrdsr";
  }
  return "?";
}

Result<std::vector<SerialPortInfo>> listSerialPorts() {
  sp_port** ports = nullptr;
  if (sp_list_ports(&ports) != SP_OK) return Status::error(spError("listing serial ports", "libserialport"));
  std::vector<SerialPortInfo> result;
  for (int i = 0; ports[i] != nullptr; ++i) {
    const char* description = sp_get_port_description(ports[i]);
    result.push_back({sp_get_port_name(ports[i]), description ? description : ""});
  }
  sp_free_port_list(ports);
  return result;
}

Result<std::unique_ptr<Transport>> openLibSerialPort(const std::string& port, const SerialSettings& settings) {
  if (Status valid = settings.check(); !valid) return Status::error(port + ": " + valid.message());
  sp_port* handle = nullptr;
  if (sp_get_port_by_name(port.c_str(), &handle) != SP_OK) return Status::error(spError("looking up the port", port));
  if (sp_open(handle, SP_MODE_READ_WRITE) != SP_OK) {
    std::string message = spError("opening", port);
    sp_free_port(handle);
    return Status::error(message);
  }
  auto transport = std::make_unique<LibSerialPortTransport>(handle, port);  // closes on every exit below
  const sp_parity parity = settings.parity == Parity::kNone   ? SP_PARITY_NONE
                           : settings.parity == Parity::kOdd  ? SP_PARITY_ODD
                           : settings.parity == Parity::kEven ? SP_PARITY_EVEN
                           : settings.parity == Parity::kMark ? SP_PARITY_MARK
                                                              : SP_PARITY_SPACE;
  const sp_flowcontrol flow = settings.flow_control == FlowControl::kNone      ? SP_FLOWCONTROL_NONE
                              : settings.flow_control == FlowControl::kXonXoff ? SP_FLOWCONTROL_XONXOFF
                              : settings.flow_control == FlowControl::kRtsCts  ? SP_FLOWCONTROL_RTSCTS
                                                                               : SP_FLOWCONTROL_DTRDSR;
  if (sp_set_baudrate(handle, settings.baud) != SP_OK)
    return Status::error(spError(concat("setting baud ", settings.baud).c_str(), port));
  if (sp_set_bits(handle, settings.data_bits) != SP_OK) return Status::error(spError("setting data bits", port));
  if (sp_set_parity(handle, parity) != SP_OK) return Status::error(spError("setting parity", port));
  if (sp_set_stopbits(handle, settings.stop_bits) != SP_OK) return Status::error(spError("setting stop bits", port));
  if (sp_set_flowcontrol(handle, flow) != SP_OK) return Status::error(spError("setting flow control", port));
  return std::unique_ptr<Transport>(std::move(transport));
}

Result<std::unique_ptr<Transport>> openTermiosPort(const std::string& path, const SerialSettings& settings) {
  if (Status valid = settings.check(); !valid) return Status::error(path + ": " + valid.message());
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return Status::error(path + ": cannot open: " + errnoText());
  auto transport = std::make_unique<FdTransport>(fd, path, true);
  if (Status applied = applyTermios(fd, path, settings); !applied) return applied;
  return std::unique_ptr<Transport>(std::move(transport));
}

Result<std::unique_ptr<Transport>> openSerialPort(const std::string& port, const SerialSettings& settings) {
  if (Status valid = settings.check(); !valid) return Status::error(port + ": " + valid.message());
  sp_port* probe = nullptr;
  if (sp_get_port_by_name(port.c_str(), &probe) == SP_OK) {
    sp_free_port(probe);
    return openLibSerialPort(port, settings);
  }
  std::error_code error;
  if (!std::filesystem::exists(port, error)) return Status::error(port + ": no such serial port");
  return openTermiosPort(port, settings);
}

Result<std::unique_ptr<PtyPair>> PtyPair::create() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0) return Status::error("posix_openpt failed: " + errnoText());
  std::unique_ptr<PtyPair> pair(new PtyPair());
  pair->master_ = std::make_unique<FdTransport>(master, "pty master", true);
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0)
    return Status::error("grantpt/unlockpt failed: " + errnoText());
  char name[128];
  if (::ptsname_r(master, name, sizeof(name)) != 0) return Status::error("ptsname failed: " + errnoText());
  pair->slave_path_ = name;
  ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  pair->slave_fd_ = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (pair->slave_fd_ < 0) return Status::error(pair->slave_path_ + ": cannot open the pty slave: " + errnoText());
  // Raw at once: a cooked slave would echo the simulator's bytes back to it.
  if (Status raw = applyTermios(pair->slave_fd_, pair->slave_path_, SerialSettings{}); !raw) return raw;
  return pair;
}

PtyPair::~PtyPair() {
  master_.reset();
  if (slave_fd_ >= 0) ::close(slave_fd_);
}

}  // namespace seampilot::robot
