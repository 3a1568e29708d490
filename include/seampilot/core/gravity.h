// Gravity and horizon indicators of the live view (seed 001 §4.1.1, Fig. 10): an
// accelerometer on the camera gives the direction of the ground; the roll and pitch of the
// camera follow, and a renderer draws the gravity dial (top of the view) and the horizon
// line (across the view) onto the image. No Qt.
//
// Convention: the sensor reports the specific force f in g along the camera axes (OpenCV
// camera frame: x right, y down, z forward). At rest f points up, so gravity's direction is
// d = -f / |f|. A level camera (image rows horizontal, optical axis horizontal) has
// d = (0, 1, 0): roll = 0, pitch = 0.
//   roll  = atan2(d_x, d_y): the image's down axis turned from gravity about the optical axis
//           (positive: gravity appears towards the image's right, the camera turned
//           counter-clockwise as the pilot sees the image);
//   pitch = atan2(-d_z, hypot(d_x, d_y)): the optical axis above the horizon (positive up).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <iosfwd>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/pinhole.h"

namespace seampilot {

struct AccelerometerSample {
  Eigen::Vector3d specific_force_g = Eigen::Vector3d(0, -1, 0);  // camera axes, g
  double time_s = 0.0;                                           // from the source, or arrival order
};

struct Attitude {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  Eigen::Vector3d down = Eigen::Vector3d(0, 1, 0);  // unit gravity direction in the camera frame
};

// Contract: a finite, non-zero vector.
Attitude attitudeFromSpecificForce(const Eigen::Vector3d& specific_force_g);
// The specific force a resting sensor reads at this roll and pitch (the inverse, for tests
// and the simulator): d = (sin r cos p, cos r cos p, -sin p), f = -d.
Eigen::Vector3d specificForceFor(double roll_rad, double pitch_rad);

// Splits a byte stream (a serial line, a file) into samples: lines of "ax ay az" or
// "t ax ay az" (t in s), separated by spaces, tabs or commas, ended by \n or \r\n. Bad
// lines (not 3 or 4 finite numbers, or longer than 256 bytes) are counted, never fatal.
class AccelerometerLineParser {
 public:
  // Appends the samples completed by `bytes` to `out`.
  void feed(const std::string& bytes, std::vector<AccelerometerSample>& out);
  [[nodiscard]] long long badLines() const { return bad_lines_; }
  [[nodiscard]] const std::string& lastError() const { return last_error_; }

 private:
  void parseLine(const std::string& line, std::vector<AccelerometerSample>& out);
  std::string pending_;
  bool overflowing_ = false;
  long long lines_ = 0;
  long long bad_lines_ = 0;
  std::string last_error_;
};

class AccelerometerSource {
 public:
  virtual ~AccelerometerSource() = default;
  // The next sample; an error at the end of a recording (endOfStream() true) or when the
  // device failed.
  virtual Result<AccelerometerSample> next() = 0;
  [[nodiscard]] virtual bool endOfStream() const = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

// Any std::istream (a serial port's stream, a pipe, a string). The stream must outlive the source.
std::unique_ptr<AccelerometerSource> makeStreamAccelerometerSource(std::istream& stream, std::string name = "stream");
// A recorded file of such lines; an error names the file when it cannot be opened.
Result<std::unique_ptr<AccelerometerSource>> openRecordedAccelerometer(const std::string& path);
// Simulated: the sensor of a camera at attitude(t) (roll, pitch in rad), sampled at rate_hz,
// plus N(0, noise_g^2) per axis (deterministic for a seed). Endless.
std::unique_ptr<AccelerometerSource> makeSimulatedAccelerometer(
    std::function<std::pair<double, double>(double)> attitude, double rate_hz = 100.0, double noise_g = 0.0,
    std::uint64_t seed = 1);

// First-order low-pass on the specific force (time constant tau_s; 0 = no filtering), as the
// indicators are redrawn at video rate from a noisier sensor.
class AttitudeFilter {
 public:
  explicit AttitudeFilter(double tau_s = 0.1);
  Attitude update(const AccelerometerSample& sample);
  [[nodiscard]] std::optional<Attitude> current() const;

 private:
  double tau_s_;
  std::optional<Eigen::Vector3d> filtered_;
  double last_time_s_ = 0.0;
};

// Pixels where the horizon (rays perpendicular to gravity) crosses the image border; none
// when the camera looks straight up or down or the horizon is outside the view.
std::optional<std::pair<cv::Point2d, cv::Point2d>> horizonLine(const PinholeCamera& camera, const Attitude& attitude);

// Draws onto a BGR image (Fig. 10): the gravity dial at the top centre (a circle with an arrow
// towards the ground and the roll / pitch in degrees) and the horizon line across the view.
// `camera` gives the horizon's exact place (ideal pinhole of its K; distortion ignored).
void drawGravityIndicators(cv::Mat& image, const PinholeCamera& camera, const Attitude& attitude);

}  // namespace seampilot
