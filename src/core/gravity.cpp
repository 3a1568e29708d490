#include "seampilot/core/gravity.h"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

namespace seampilot {

Attitude attitudeFromSpecificForce(const Eigen::Vector3d& specific_force_g) {
  SP_CHECK(specific_force_g.allFinite() && specific_force_g.norm() > 1e-9,
           "specific force must be finite and non-zero");
  Attitude attitude;
  attitude.down = -specific_force_g.normalized();
  const Eigen::Vector3d& d = attitude.down;
  attitude.roll_rad = std::atan2(d.x(), d.y());
  attitude.pitch_rad = std::atan2(-d.z(), std::hypot(d.x(), d.y()));
  return attitude;
}

Eigen::Vector3d specificForceFor(double roll_rad, double pitch_rad) {
  const Eigen::Vector3d down(std::sin(roll_rad) * std::cos(pitch_rad), std::cos(roll_rad) * std::cos(pitch_rad),
                             -std::sin(pitch_rad));
  return -down;
}

void AccelerometerLineParser::feed(const std::string& bytes, std::vector<AccelerometerSample>& out) {
  constexpr std::size_t kMaxLine = 256;
  for (const char c : bytes) {
    if (c == '\n') {
      if (overflowing_) {
        ++bad_lines_;
        ++lines_;
        last_error_ = detail::concat("line ", lines_, ": longer than ", kMaxLine, " bytes");
        overflowing_ = false;
      } else {
        parseLine(pending_, out);
      }
      pending_.clear();
      continue;
    }
    if (overflowing_) continue;
    if (pending_.size() >= kMaxLine) {
      overflowing_ = true;  // drop the rest of this line: the buffer stays bounded
      pending_.clear();
      continue;
    }
    pending_.push_back(c);
  }
}

void AccelerometerLineParser::parseLine(const std::string& raw, std::vector<AccelerometerSample>& out) {
  ++lines_;
  std::string line = raw;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  for (char& c : line) {
    if (c == ',' || c == '\t') c = ' ';
  }
  if (line.find_first_not_of(' ') == std::string::npos) return;  // blank lines are not errors
  std::istringstream fields(line);
  std::vector<double> values;
  std::string field;
  while (fields >> field) {
    char* end = nullptr;
    const double value = std::strtod(field.c_str(), &end);
    if (end == field.c_str() || *end != '\0' || !std::isfinite(value)) {
      ++bad_lines_;
      last_error_ = detail::concat("line ", lines_, ": '", field, "' is not a number");
      return;
    }
    values.push_back(value);
  }
  if (values.size() != 3 && values.size() != 4) {
    ++bad_lines_;
    last_error_ = detail::concat("line ", lines_, ": ", values.size(), " numbers (want 'ax ay az' or 't ax ay az')");
    return;
  }
  AccelerometerSample sample;
  const std::size_t first = values.size() == 4 ? 1 : 0;
  sample.time_s = values.size() == 4 ? values[0] : double(lines_);
  sample.specific_force_g = Eigen::Vector3d(values[first], values[first + 1], values[first + 2]);
  if (sample.specific_force_g.norm() < 1e-9) {
    ++bad_lines_;
    last_error_ = detail::concat("line ", lines_, ": a zero vector");
    return;
  }
  out.push_back(sample);
}

namespace {

class StreamSource final : public AccelerometerSource {
 public:
  StreamSource(std::istream& stream, std::string name) : stream_(stream), name_(std::move(name)) {}
  Result<AccelerometerSample> next() override {
    std::string line;
    while (ready_.empty()) {
      if (!std::getline(stream_, line)) {
        end_ = true;
        return Status::error(name_ + ": end of the accelerometer data");
      }
      parser_.feed(line + "\n", ready_);
    }
    const AccelerometerSample sample = ready_.front();
    ready_.erase(ready_.begin());
    return sample;
  }
  bool endOfStream() const override { return end_; }
  std::string describe() const override { return name_; }

 private:
  std::istream& stream_;
  std::string name_;
  AccelerometerLineParser parser_;
  std::vector<AccelerometerSample> ready_;
  bool end_ = false;
};

class RecordedSource final : public AccelerometerSource {
 public:
  explicit RecordedSource(const std::string& path) : file_(path), inner_(file_, path) {}
  bool isOpen() const { return file_.is_open(); }
  Result<AccelerometerSample> next() override { return inner_.next(); }
  bool endOfStream() const override { return inner_.endOfStream(); }
  std::string describe() const override { return inner_.describe(); }

 private:
  std::ifstream file_;
  StreamSource inner_;
};

class SimulatedSource final : public AccelerometerSource {
 public:
  SimulatedSource(std::function<std::pair<double, double>(double)> attitude, double rate_hz, double noise_g,
                  std::uint64_t seed)
      : attitude_(std::move(attitude)),
        rate_hz_(rate_hz),
        noise_(0.0, noise_g > 0 ? noise_g : 1.0),
        noisy_(noise_g > 0),
        random_(seed) {}
  Result<AccelerometerSample> next() override {
    AccelerometerSample sample;
    sample.time_s = double(count_++) / rate_hz_;
    const auto [roll, pitch] = attitude_(sample.time_s);
    sample.specific_force_g = specificForceFor(roll, pitch);
    if (noisy_) {
      for (int axis = 0; axis < 3; ++axis) sample.specific_force_g[axis] += noise_(random_);
    }
    return sample;
  }
  bool endOfStream() const override { return false; }
  std::string describe() const override { return "simulated accelerometer"; }

 private:
  std::function<std::pair<double, double>(double)> attitude_;
  double rate_hz_;
  std::normal_distribution<double> noise_;
  bool noisy_;
  std::mt19937_64 random_;
  long long count_ = 0;
};

}  // namespace

std::unique_ptr<AccelerometerSource> makeStreamAccelerometerSource(std::istream& stream, std::string name) {
  return std::make_unique<StreamSource>(stream, std::move(name));
}

Result<std::unique_ptr<AccelerometerSource>> openRecordedAccelerometer(const std::string& path) {
  auto source = std::make_unique<RecordedSource>(path);
  if (!source->isOpen()) return Status::error(path + ": cannot open the accelerometer recording");
  return std::unique_ptr<AccelerometerSource>(std::move(source));
}

std::unique_ptr<AccelerometerSource> makeSimulatedAccelerometer(
    std::function<std::pair<double, double>(double)> attitude, double rate_hz, double noise_g, std::uint64_t seed) {
  SP_CHECK(attitude != nullptr, "simulated accelerometer needs an attitude function");
  SP_CHECK(rate_hz > 0 && std::isfinite(rate_hz), "rate_hz ", rate_hz);
  SP_CHECK(noise_g >= 0 && std::isfinite(noise_g), "noise_g ", noise_g);
  return std::make_unique<SimulatedSource>(std::move(attitude), rate_hz, noise_g, seed);
}

AttitudeFilter::AttitudeFilter(double tau_s) : tau_s_(tau_s) {
  SP_CHECK(tau_s >= 0 && std::isfinite(tau_s), "tau_s ", tau_s);
}

Attitude AttitudeFilter::update(const AccelerometerSample& sample) {
  if (!filtered_ || tau_s_ == 0.0) {
    filtered_ = sample.specific_force_g;
  } else {
    const double dt = std::max(0.0, sample.time_s - last_time_s_);
    const double alpha = 1.0 - std::exp(-dt / tau_s_);
    *filtered_ += alpha * (sample.specific_force_g - *filtered_);
  }
  last_time_s_ = sample.time_s;
  return attitudeFromSpecificForce(*filtered_);
}

std::optional<Attitude> AttitudeFilter::current() const {
  if (!filtered_ || filtered_->norm() < 1e-9) return std::nullopt;
  return attitudeFromSpecificForce(*filtered_);
}

std::optional<std::pair<cv::Point2d, cv::Point2d>> horizonLine(const PinholeCamera& camera, const Attitude& attitude) {
  // Horizontal rays r satisfy down . r = 0; with r = K^-1 (u, v, 1) the pixel line is K^-T down.
  const Eigen::Vector3d line = camera.cameraMatrix().inverse().transpose() * attitude.down;
  if (line.head<2>().norm() < 1e-12 * std::abs(line.z()) || line.head<2>().norm() == 0.0) return std::nullopt;
  const double w = camera.width, h = camera.height;
  std::vector<cv::Point2d> hits;
  auto add = [&](double u, double v) {
    if (u < -1e-9 || u > w + 1e-9 || v < -1e-9 || v > h + 1e-9) return;
    for (const cv::Point2d& hit : hits) {
      if (std::hypot(hit.x - u, hit.y - v) < 1e-6) return;
    }
    hits.emplace_back(u, v);
  };
  const double a = line.x(), b = line.y(), c = line.z();
  if (std::abs(b) > 1e-15) {
    add(0, -c / b);
    add(w, -(a * w + c) / b);
  }
  if (std::abs(a) > 1e-15) {
    add(-c / a, 0);
    add(-(b * h + c) / a, h);
  }
  if (hits.size() < 2) return std::nullopt;
  return std::make_pair(hits[0], hits[1]);
}

void drawGravityIndicators(cv::Mat& image, const PinholeCamera& camera, const Attitude& attitude) {
  SP_CHECK(image.type() == CV_8UC3, "indicators need a BGR image, got type ", image.type());
  SP_CHECK(image.cols == camera.width && image.rows == camera.height, "image ", image.cols, "x", image.rows,
           " vs camera ", camera.width, "x", camera.height);
  const cv::Scalar horizon_colour(0, 255, 255), dial_colour(255, 255, 255), arrow_colour(0, 140, 255);
  // Horizon: a line across the view, broken in the middle so that the centre stays visible.
  if (const auto horizon = horizonLine(camera, attitude)) {
    const cv::Point2d a = horizon->first, b = horizon->second;
    const cv::Point2d middle = 0.5 * (a + b);
    const cv::Point2d direction = (b - a) * (1.0 / std::max(1e-9, cv::norm(b - a)));
    const double gap = 0.06 * image.cols;
    const int shift = 4, scale = 1 << shift;
    auto fixed = [scale](const cv::Point2d& p) {
      return cv::Point(int(std::lround(p.x * scale)), int(std::lround(p.y * scale)));
    };
    cv::line(image, fixed(a), fixed(middle - gap * direction), horizon_colour, 2, cv::LINE_AA, shift);
    cv::line(image, fixed(middle + gap * direction), fixed(b), horizon_colour, 2, cv::LINE_AA, shift);
  }
  // Gravity dial at the top centre: the arrow points to the ground as it appears in the image.
  const int radius = std::max(12, image.rows / 16);
  const cv::Point centre(image.cols / 2, radius + 8);
  cv::circle(image, centre, radius, dial_colour, 1, cv::LINE_AA);
  const Eigen::Vector2d in_plane(attitude.down.x(), attitude.down.y());
  const double length = in_plane.norm();
  if (length > 1e-6) {
    const cv::Point tip(centre.x + int(std::lround(radius * 0.9 * in_plane.x() / length)),
                        centre.y + int(std::lround(radius * 0.9 * in_plane.y() / length)));
    cv::arrowedLine(image, centre, tip, arrow_colour, 2, cv::LINE_AA, 0, 0.3);
  } else {
    cv::circle(image, centre, 3, arrow_colour, cv::FILLED, cv::LINE_AA);  // looking straight up or down
  }
  char text[64];
  std::snprintf(text, sizeof text, "roll %+.1f  pitch %+.1f", attitude.roll_rad * 180.0 / M_PI,
                attitude.pitch_rad * 180.0 / M_PI);
  cv::putText(image, text, cv::Point(centre.x + radius + 6, centre.y + 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, dial_colour,
              1, cv::LINE_AA);
}

}  // namespace seampilot
