// Camera capture and replay for the live pilot view (issue 7 §1), no Qt:
//   - frame sources through cv::VideoCapture: a camera (index or device path), a video
//     file, an image sequence (an OpenCV pattern such as left_%06d.png), plus a folder of
//     images replayed in name order;
//   - a stereo pair of sources grabbed together (grab() both, then retrieve() both, which
//     keeps the two exposures as close as the drivers allow), or one PSVS camera whose
//     complex image carries both views;
//   - a lost or missing camera is a Status naming it, retried per a RetryPolicy, never a
//     crash;
//   - a recorder writing the pairs to left/ and right/ image sequences (atomic writes) for
//     later replay.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "seampilot/core/error.h"

namespace seampilot {

// What a source string names: "cam:N" or a bare number (camera index), "/dev/..." (a camera
// device path), a folder (images in name order), a name with '%' (image sequence pattern),
// anything else a video file. Errors name the string.
struct SourceSpec {
  enum class Kind { kCameraIndex, kCameraDevice, kVideoFile, kImagePattern, kImageFolder };
  Kind kind = Kind::kVideoFile;
  std::string location;  // path, pattern or device
  int index = -1;        // camera index
  [[nodiscard]] bool isLive() const { return kind == Kind::kCameraIndex || kind == Kind::kCameraDevice; }
  [[nodiscard]] std::string describe() const;  // e.g. "camera 0", "video file a.avi"
};
Result<SourceSpec> parseSourceSpec(const std::string& text);

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  [[nodiscard]] virtual std::string describe() const = 0;
  [[nodiscard]] virtual bool isLive() const = 0;
  virtual Status open() = 0;  // also re-opens after a failure
  [[nodiscard]] virtual bool isOpen() const = 0;
  // Latches a frame (cheap; for cameras the exposure moment), then decodes it. An error at
  // the end of a file / sequence says so (endOfStream() true), a live source's error means
  // the camera is gone.
  virtual Status grab() = 0;
  virtual Result<cv::Mat> retrieve() = 0;
  [[nodiscard]] virtual bool endOfStream() const = 0;
  [[nodiscard]] virtual double nominalFrameRate() const = 0;  // 0 when unknown
};

// cv::VideoCapture behind FrameSource, for every SourceSpec kind but kImageFolder.
std::unique_ptr<FrameSource> makeVideoCaptureSource(const SourceSpec& spec);
// Images (png, jpg, jpeg, bmp, tif, tiff, pgm, ppm) of a folder in name order.
std::unique_ptr<FrameSource> makeImageFolderSource(const std::filesystem::path& folder, double frame_rate = 0.0);
// The right one for the spec.
std::unique_ptr<FrameSource> makeFrameSource(const SourceSpec& spec);

struct RetryPolicy {
  int attempts = 3;  // re-opens of a lost live source before grab() gives up (0 = none)
  std::chrono::milliseconds delay{200};
};

struct StereoFrame {
  cv::Mat left, right;  // a PSVS source: the complex image in `left`, `right` empty
  long long index = 0;  // 0, 1, ... per successful grab
  double time_s = 0.0;  // steady clock at the grab, from the first frame
};

class StereoCapture {
 public:
  // Contract: non-null sources.
  StereoCapture(std::unique_ptr<FrameSource> left, std::unique_ptr<FrameSource> right, RetryPolicy retry = {});
  explicit StereoCapture(std::unique_ptr<FrameSource> psvs, RetryPolicy retry = {});

  // Opens both; the error names the source that failed.
  Status open();
  // The next synchronised pair. A source that fails is re-opened per the policy (live
  // sources only); the error names it. At the end of a recording: an error with
  // endOfStream() true. Images of different sizes are an error too.
  Result<StereoFrame> grab();
  [[nodiscard]] bool endOfStream() const { return end_of_stream_; }
  [[nodiscard]] bool isPsvs() const { return !right_; }
  // Frames per second over the recent grabs (exponential average of the intervals); 0 before
  // the second frame.
  [[nodiscard]] double measuredFrameRate() const { return frame_rate_; }
  [[nodiscard]] std::string describe() const;
  // For tests: how long to wait between retries (default: std::this_thread::sleep_for).
  void setSleeper(std::function<void(std::chrono::milliseconds)> sleeper) { sleeper_ = std::move(sleeper); }

 private:
  Status grabOne(FrameSource& source);
  std::unique_ptr<FrameSource> left_, right_;
  RetryPolicy retry_;
  std::function<void(std::chrono::milliseconds)> sleeper_;
  bool end_of_stream_ = false;
  long long next_index_ = 0;
  std::chrono::steady_clock::time_point first_, last_;
  double frame_rate_ = 0.0;
};

// Writes pairs as <folder>/left/NNNNNN.png and <folder>/right/NNNNNN.png (a PSVS frame:
// <folder>/complex/NNNNNN.png), each through writeFileAtomically, numbered from 0 in the
// order written. Replay with makeImageFolderSource(<folder>/left) etc.
class PairRecorder {
 public:
  explicit PairRecorder(std::filesystem::path folder) : folder_(std::move(folder)) {}
  Status write(const StereoFrame& frame);
  [[nodiscard]] long long written() const { return written_; }
  [[nodiscard]] const std::filesystem::path& folder() const { return folder_; }

 private:
  std::filesystem::path folder_;
  long long written_ = 0;
};

}  // namespace seampilot
