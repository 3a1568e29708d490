// Byte transports under the DDCMP link: one interface, three kinds of implementation
//   - a real serial device through libserialport (SerialSettings, listSerialPorts),
//   - a pseudo-terminal pair for the controller simulator (PtyPair; the host opens the
//     slave path like a serial device),
//   - an in-memory pair with fault injection for tests (mock_serial.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/robot/clock.h"

namespace seampilot::robot {

using Bytes = std::vector<std::uint8_t>;

class Transport {
 public:
  virtual ~Transport() = default;
  // Waits up to `timeout` for the first byte, then returns what is there (at most
  // buffer.size()). 0 bytes means the timeout passed; an error means the line is gone
  // (device unplugged, peer closed, mock disconnected) and the transport is unusable.
  virtual Result<std::size_t> read(std::span<std::uint8_t> buffer, Duration timeout) = 0;
  // Writes all bytes within `timeout`, or returns an error naming the port.
  virtual Status write(std::span<const std::uint8_t> bytes, Duration timeout) = 0;
  [[nodiscard]] virtual std::string name() const = 0;
};

enum class Parity { kNone, kOdd, kEven, kMark, kSpace };
enum class FlowControl { kNone, kXonXoff, kRtsCts, kDtrDsr };

// The PUMA supervisor port's settings are not documented (its terminal port is 9600 8N1);
// 38400 8N1 carries a 28 ms ALTER cycle (docs/robot.md has the byte budget).
struct SerialSettings {
  int baud = 38400;
  int data_bits = 8;  // 5..8
  Parity parity = Parity::kNone;
  int stop_bits = 1;  // 1 or 2
  FlowControl flow_control = FlowControl::kNone;

  [[nodiscard]] Status check() const;
};

Result<Parity> parseParity(const std::string& text);            // none odd even mark space
Result<FlowControl> parseFlowControl(const std::string& text);  // none xonxoff rtscts dtrdsr
std::string toString(Parity parity);
std::string toString(FlowControl flow_control);

struct SerialPortInfo {
  std::string name;         // e.g. /dev/ttyUSB0
  std::string description;  // libserialport's description, may be empty
};

// The serial ports libserialport sees (sp_list_ports). Pseudo-terminals are not listed.
Result<std::vector<SerialPortInfo>> listSerialPorts();

// Opens `port` with `settings`: through libserialport when it knows the port, otherwise
// (pseudo-terminals such as the simulator's /dev/pts/N, which libserialport rejects)
// through termios on the device path. Errors name the port and the setting.
Result<std::unique_ptr<Transport>> openSerialPort(const std::string& port, const SerialSettings& settings);

// Explicit back ends, for tests and for callers that must not fall back.
Result<std::unique_ptr<Transport>> openLibSerialPort(const std::string& port, const SerialSettings& settings);
Result<std::unique_ptr<Transport>> openTermiosPort(const std::string& path, const SerialSettings& settings);

// A pseudo-terminal pair (posix_openpt/grantpt/unlockpt). The master end is this
// object's transport (the simulator's side); the slave path is what the host opens.
// The slave is put in raw mode at once and kept open here, so nothing is echoed before
// the host connects and the master never sees a hang-up while the host reconnects.
class PtyPair {
 public:
  static Result<std::unique_ptr<PtyPair>> create();
  ~PtyPair();
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;

  [[nodiscard]] const std::string& slavePath() const { return slave_path_; }
  // The master end; valid as long as this PtyPair lives.
  Transport& master() { return *master_; }

 private:
  PtyPair() = default;
  std::unique_ptr<Transport> master_;
  int slave_fd_ = -1;
  std::string slave_path_;
};

}  // namespace seampilot::robot
