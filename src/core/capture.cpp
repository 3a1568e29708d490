#include "seampilot/core/capture.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <system_error>
#include <thread>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/image_file.h"

namespace seampilot {

namespace fs = std::filesystem;

std::string SourceSpec::describe() const {
  switch (kind) {
    case Kind::kCameraIndex:
      return detail::concat("camera ", index);
    case Kind::kCameraDevice:
      return "camera " + location;
    case Kind::kVideoFile:
      return "video file " + location;
    case Kind::kImagePattern:
      return "image sequence " + location;
    case Kind::kImageFolder:
      return "image folder " + location;
  }
  return location;
}

Result<SourceSpec> parseSourceSpec(const std::string& text) {
  if (text.empty())
    return Status::error("empty source (give a camera index, a device, a video, a folder or a pattern)");
  SourceSpec spec;
  std::string number = text;
  if (text.rfind("cam:", 0) == 0) number = text.substr(4);
  if (!number.empty() && std::all_of(number.begin(), number.end(), [](unsigned char c) { return std::isdigit(c); })) {
    if (number.size() > 4) return Status::error("camera index '" + number + "' is too large");
    spec.kind = SourceSpec::Kind::kCameraIndex;
    spec.index = std::stoi(number);
    return spec;
  }
  if (text.rfind("cam:", 0) == 0) return Status::error("'" + text + "': cam: needs a camera index, e.g. cam:0");
  spec.location = text;
  if (text.rfind("/dev/", 0) == 0) {
    spec.kind = SourceSpec::Kind::kCameraDevice;
  } else if (text.find('%') != std::string::npos) {
    spec.kind = SourceSpec::Kind::kImagePattern;
  } else {
    std::error_code error;
    spec.kind = fs::is_directory(text, error) ? SourceSpec::Kind::kImageFolder : SourceSpec::Kind::kVideoFile;
  }
  return spec;
}

namespace {

class VideoCaptureSource final : public FrameSource {
 public:
  explicit VideoCaptureSource(SourceSpec spec) : spec_(std::move(spec)) {}
  std::string describe() const override { return spec_.describe(); }
  bool isLive() const override { return spec_.isLive(); }
  bool isOpen() const override { return capture_.isOpened(); }
  bool endOfStream() const override { return end_; }
  double nominalFrameRate() const override { return capture_.isOpened() ? capture_.get(cv::CAP_PROP_FPS) : 0.0; }

  Status open() override {
    capture_.release();
    end_ = false;
    bool opened = false;
    try {
      switch (spec_.kind) {
        case SourceSpec::Kind::kCameraIndex:
          // V4L2, as for /dev/videoN: CAP_ANY would first try gphoto2's USB scan.
          opened = capture_.open(spec_.index, cv::CAP_V4L2);
          break;
        case SourceSpec::Kind::kCameraDevice:
          opened = capture_.open(spec_.location, cv::CAP_V4L2);
          break;
        case SourceSpec::Kind::kImagePattern:
          opened = capture_.open(spec_.location, cv::CAP_IMAGES);
          break;
        default:
          // With an error code: a symlink loop or an unreadable folder must not throw (battery finding).
          if (std::error_code missing; !fs::exists(spec_.location, missing))
            return Status::error(describe() + ": " + (missing ? missing.message() : std::string("no such file")));
          opened = capture_.open(spec_.location, cv::CAP_ANY);
          break;
      }
    } catch (const cv::Exception& error) {
      return Status::error(describe() + ": " + error.what());
    }
    if (!opened) return Status::error(describe() + ": cannot be opened (missing, busy or unsupported)");
    return Status::ok();
  }

  Status grab() override {
    if (!capture_.isOpened()) return Status::error(describe() + ": not open");
    if (!capture_.grab()) {
      end_ = !isLive();
      return Status::error(describe() + (end_ ? ": end of the recording" : ": no frame (camera lost?)"));
    }
    return Status::ok();
  }

  Result<cv::Mat> retrieve() override {
    cv::Mat frame;
    if (!capture_.retrieve(frame) || frame.empty()) {
      return Status::error(describe() + ": the grabbed frame could not be decoded");
    }
    return frame;
  }

 private:
  SourceSpec spec_;
  cv::VideoCapture capture_;
  bool end_ = false;
};

bool isImageFile(const fs::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  for (const char* known : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"}) {
    if (extension == known) return true;
  }
  return false;
}

class ImageFolderSource final : public FrameSource {
 public:
  ImageFolderSource(fs::path folder, double frame_rate) : folder_(std::move(folder)), frame_rate_(frame_rate) {}
  std::string describe() const override { return "image folder " + folder_.string(); }
  bool isLive() const override { return false; }
  bool isOpen() const override { return open_; }
  bool endOfStream() const override { return open_ && next_ >= files_.size(); }
  double nominalFrameRate() const override { return frame_rate_; }

  Status open() override {
    open_ = false;
    files_.clear();
    next_ = 0;
    std::error_code error;
    if (!fs::is_directory(folder_, error)) return Status::error(describe() + ": not a folder");
    for (const fs::directory_entry& entry : fs::directory_iterator(folder_, error)) {
      if (entry.is_regular_file() && isImageFile(entry.path())) files_.push_back(entry.path());
    }
    if (error) return Status::error(describe() + ": " + error.message());
    if (files_.empty()) return Status::error(describe() + ": no images (png, jpg, bmp, tif, pgm, ppm)");
    std::sort(files_.begin(), files_.end());
    open_ = true;
    return Status::ok();
  }

  Status grab() override {
    if (!open_) return Status::error(describe() + ": not open");
    if (next_ >= files_.size()) return Status::error(describe() + ": end of the recording");
    grabbed_ = files_[next_++];
    return Status::ok();
  }

  Result<cv::Mat> retrieve() override {
    if (grabbed_.empty()) return Status::error(describe() + ": nothing grabbed");
    return readImageFile(grabbed_);
  }

 private:
  fs::path folder_;
  double frame_rate_;
  std::vector<fs::path> files_;
  std::size_t next_ = 0;
  fs::path grabbed_;
  bool open_ = false;
};

}  // namespace

std::unique_ptr<FrameSource> makeVideoCaptureSource(const SourceSpec& spec) {
  return std::make_unique<VideoCaptureSource>(spec);
}

std::unique_ptr<FrameSource> makeImageFolderSource(const fs::path& folder, double frame_rate) {
  return std::make_unique<ImageFolderSource>(folder, frame_rate);
}

std::unique_ptr<FrameSource> makeFrameSource(const SourceSpec& spec) {
  if (spec.kind == SourceSpec::Kind::kImageFolder) return makeImageFolderSource(spec.location);
  return makeVideoCaptureSource(spec);
}

StereoCapture::StereoCapture(std::unique_ptr<FrameSource> left, std::unique_ptr<FrameSource> right, RetryPolicy retry)
    : left_(std::move(left)), right_(std::move(right)), retry_(retry) {
  SP_CHECK(left_ != nullptr && right_ != nullptr, "StereoCapture needs two sources");
  SP_CHECK(retry_.attempts >= 0, "retry attempts ", retry_.attempts);
}

StereoCapture::StereoCapture(std::unique_ptr<FrameSource> psvs, RetryPolicy retry)
    : left_(std::move(psvs)), retry_(retry) {
  SP_CHECK(left_ != nullptr, "StereoCapture needs a source");
  SP_CHECK(retry_.attempts >= 0, "retry attempts ", retry_.attempts);
}

std::string StereoCapture::describe() const {
  return right_ ? left_->describe() + " + " + right_->describe() : "PSVS " + left_->describe();
}

Status StereoCapture::open() {
  end_of_stream_ = false;
  if (Status status = left_->open(); !status) return status;
  if (right_) {
    if (Status status = right_->open(); !status) return status;
  }
  return Status::ok();
}

Status StereoCapture::grabOne(FrameSource& source) {
  Status status = source.isOpen() ? source.grab() : Status::error(source.describe() + ": not open");
  if (status || !source.isLive()) return status;
  // A live source that stopped: re-open and try again, a few times.
  for (int attempt = 1; attempt <= retry_.attempts; ++attempt) {
    if (sleeper_) {
      sleeper_(retry_.delay);
    } else {
      std::this_thread::sleep_for(retry_.delay);
    }
    if (source.open() && source.grab()) return Status::ok();
  }
  return Status::error(detail::concat(status.message(), "; ", retry_.attempts, " re-open attempt",
                                      retry_.attempts == 1 ? "" : "s", " failed"));
}

Result<StereoFrame> StereoCapture::grab() {
  if (end_of_stream_) return Status::error(describe() + ": end of the recording");
  // Latch both first, decode afterwards: the exposures stay as close as the drivers allow.
  Status left_status = grabOne(*left_);
  Status right_status = right_ && left_status ? grabOne(*right_) : Status::ok();
  if (!left_status || !right_status) {
    end_of_stream_ = left_->endOfStream() || (right_ && right_->endOfStream());
    return !left_status ? left_status : right_status;
  }
  StereoFrame frame;
  Result<cv::Mat> left = left_->retrieve();
  if (!left) return left.status();
  frame.left = std::move(left).value();
  if (right_) {
    Result<cv::Mat> right = right_->retrieve();
    if (!right) return right.status();
    frame.right = std::move(right).value();
    if (frame.right.size() != frame.left.size()) {
      return Status::error(detail::concat(describe(), ": left frame is ", frame.left.cols, "x", frame.left.rows,
                                          ", right frame ", frame.right.cols, "x", frame.right.rows));
    }
  }
  const auto now = std::chrono::steady_clock::now();
  if (next_index_ == 0) {
    first_ = now;
  } else {
    const double interval = std::chrono::duration<double>(now - last_).count();
    if (interval > 0) frame_rate_ = frame_rate_ > 0 ? 0.8 * frame_rate_ + 0.2 / interval : 1.0 / interval;
  }
  last_ = now;
  frame.index = next_index_++;
  frame.time_s = std::chrono::duration<double>(now - first_).count();
  return frame;
}

Status PairRecorder::write(const StereoFrame& frame) {
  if (frame.left.empty()) return Status::error("recorder: empty frame");
  char name[32];
  std::snprintf(name, sizeof name, "%06lld.png", written_);
  const bool psvs = frame.right.empty();
  std::vector<std::pair<const cv::Mat*, fs::path>> files;
  files.emplace_back(&frame.left, folder_ / (psvs ? "complex" : "left") / name);
  if (!psvs) files.emplace_back(&frame.right, folder_ / "right" / name);
  for (const auto& [image, path] : files) {
    std::error_code error;
    fs::create_directories(path.parent_path(), error);
    if (error) return Status::error(path.parent_path().string() + ": " + error.message());
    const Status status = writeFileAtomically(path, [image = image](const fs::path& temporary) {
      try {
        if (!cv::imwrite(temporary.string(), *image)) return Status::error("cv::imwrite failed");
      } catch (const cv::Exception& failure) {
        return Status::error(std::string("cv::imwrite: ") + failure.what());
      }
      return Status::ok();
    });
    if (!status) return status;
  }
  ++written_;
  return Status::ok();
}

}  // namespace seampilot
