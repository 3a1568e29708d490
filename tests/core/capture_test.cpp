#include "seampilot/core/capture.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

// Frame k: a grey ramp with a bright square whose position encodes k (survives MJPEG).
cv::Mat numberedFrame(int k, int width = 160, int height = 120) {
  cv::Mat frame(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) frame.at<cv::Vec3b>(y, x) = cv::Vec3b::all(uchar(40 + x / 4));
  }
  cv::rectangle(frame, cv::Rect(10 + 12 * k, 40, 10, 10), cv::Scalar::all(250), cv::FILLED);
  return frame;
}

int decodeNumber(const cv::Mat& frame) {
  cv::Mat grey = frame;
  if (frame.channels() == 3) cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  const cv::Mat row = grey.row(45);
  for (int x = 0; x < row.cols; ++x) {
    if (row.at<uchar>(0, x) > 200) return (x - 10 + 6) / 12;
  }
  return -1;
}

fs::path writeVideo(const fs::path& file, int frames, int offset = 0) {
  cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 15.0, cv::Size(160, 120));
  EXPECT_TRUE(writer.isOpened()) << "OpenCV here cannot write MJPG .avi";
  for (int k = 0; k < frames; ++k) writer.write(numberedFrame(k + offset));
  return file;
}

TEST(SourceSpec, ParsesEveryKindAndNamesBadStrings) {
  EXPECT_EQ(parseSourceSpec("0").value().kind, SourceSpec::Kind::kCameraIndex);
  EXPECT_EQ(parseSourceSpec("cam:2").value().index, 2);
  EXPECT_EQ(parseSourceSpec("/dev/video3").value().kind, SourceSpec::Kind::kCameraDevice);
  EXPECT_EQ(parseSourceSpec("run/left_%06d.png").value().kind, SourceSpec::Kind::kImagePattern);
  EXPECT_EQ(parseSourceSpec(test::tempDir().string()).value().kind, SourceSpec::Kind::kImageFolder);
  EXPECT_EQ(parseSourceSpec("flight.avi").value().kind, SourceSpec::Kind::kVideoFile);
  EXPECT_EQ(parseSourceSpec("cam:1").value().describe(), "camera 1");
  EXPECT_THAT(parseSourceSpec("").message(), HasSubstr("empty source"));
  EXPECT_THAT(parseSourceSpec("cam:left").message(), HasSubstr("needs a camera index"));
  EXPECT_THAT(parseSourceSpec("123456").message(), HasSubstr("too large"));
}

TEST(StereoCapture, ReplaysTwoVideoFilesInStepToTheEnd) {
  const fs::path dir = test::tempDir();
  writeVideo(dir / "left.avi", 6);
  writeVideo(dir / "right.avi", 6);
  StereoCapture capture(makeFrameSource(parseSourceSpec((dir / "left.avi").string()).value()),
                        makeFrameSource(parseSourceSpec((dir / "right.avi").string()).value()));
  ASSERT_TRUE(capture.open());
  for (int k = 0; k < 6; ++k) {
    Result<StereoFrame> frame = capture.grab();
    ASSERT_TRUE(frame) << frame.message();
    EXPECT_EQ(frame->index, k);
    EXPECT_EQ(decodeNumber(frame->left), k);
    EXPECT_EQ(decodeNumber(frame->right), k);
    EXPECT_EQ(frame->left.size(), cv::Size(160, 120));
  }
  const Result<StereoFrame> end = capture.grab();
  EXPECT_THAT(end.message(), HasSubstr("end of the recording"));
  EXPECT_TRUE(capture.endOfStream());
  EXPECT_GE(capture.measuredFrameRate(), 0.0);
}

TEST(StereoCapture, ImageSequencesByPatternAndByFolder) {
  const fs::path dir = test::tempDir();
  fs::create_directories(dir / "right");
  for (int k = 0; k < 4; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "left_%03d.png", k);
    ASSERT_TRUE(cv::imwrite((dir / name).string(), numberedFrame(k)));
    std::snprintf(name, sizeof name, "%03d.png", k);
    ASSERT_TRUE(cv::imwrite((dir / "right" / name).string(), numberedFrame(k)));
  }
  StereoCapture capture(makeFrameSource(parseSourceSpec((dir / "left_%03d.png").string()).value()),
                        makeFrameSource(parseSourceSpec((dir / "right").string()).value()));
  ASSERT_TRUE(capture.open());
  int frames = 0;
  while (true) {
    Result<StereoFrame> frame = capture.grab();
    if (!frame) break;
    EXPECT_EQ(decodeNumber(frame->left), frames);
    EXPECT_EQ(decodeNumber(frame->right), frames);
    ++frames;
  }
  EXPECT_EQ(frames, 4);
  EXPECT_TRUE(capture.endOfStream());
}

TEST(StereoCapture, MissingSourcesAreErrorsNamingThem) {
  const fs::path dir = test::tempDir();
  StereoCapture missing_file(makeFrameSource(parseSourceSpec((dir / "none.avi").string()).value()),
                             makeFrameSource(parseSourceSpec((dir / "none.avi").string()).value()));
  EXPECT_THAT(missing_file.open().message(), HasSubstr("none.avi: no such file"));
  StereoCapture missing_camera(makeFrameSource(parseSourceSpec("/dev/video97").value()),
                               makeFrameSource(parseSourceSpec("/dev/video98").value()), RetryPolicy{1, {}});
  missing_camera.setSleeper([](std::chrono::milliseconds) {});
  EXPECT_THAT(missing_camera.open().message(), HasSubstr("camera /dev/video97: cannot be opened"));
  // Grabbing from cameras that never opened: an error after the retries, no crash.
  const Result<StereoFrame> frame = missing_camera.grab();
  EXPECT_THAT(frame.message(), HasSubstr("camera /dev/video97"));
  EXPECT_THAT(frame.message(), HasSubstr("1 re-open attempt failed"));
  EXPECT_FALSE(missing_camera.endOfStream());
  StereoCapture empty_folder(makeImageFolderSource(dir));
  EXPECT_THAT(empty_folder.open().message(), HasSubstr("no images"));
  EXPECT_THROW(StereoCapture(nullptr), ContractError);
}

// A camera that stops after a few frames and comes back after `outage` re-opens.
class FlakyCamera final : public FrameSource {
 public:
  FlakyCamera(int frames_before_loss, int outage) : remaining_(frames_before_loss), outage_(outage) {}
  std::string describe() const override { return "flaky camera"; }
  bool isLive() const override { return true; }
  Status open() override {
    ++opens_;
    if (lost_ && opens_ <= 1 + outage_) return Status::error("flaky camera: cannot be opened");
    open_ = true;
    return Status::ok();
  }
  bool isOpen() const override { return open_; }
  Status grab() override {
    if (remaining_-- <= 0 && !lost_) {
      lost_ = true;
      open_ = false;
      return Status::error("flaky camera: no frame (camera lost?)");
    }
    return Status::ok();
  }
  Result<cv::Mat> retrieve() override { return numberedFrame(1); }
  bool endOfStream() const override { return false; }
  double nominalFrameRate() const override { return 30; }

 private:
  int remaining_, outage_, opens_ = 0;
  bool lost_ = false, open_ = false;
};

TEST(StereoCapture, ALostCameraIsRetriedThenReported) {
  int sleeps = 0;
  {
    StereoCapture capture(std::make_unique<FlakyCamera>(2, 2), std::make_unique<FlakyCamera>(100, 0),
                          RetryPolicy{3, std::chrono::milliseconds(5)});
    capture.setSleeper([&](std::chrono::milliseconds) { ++sleeps; });
    ASSERT_TRUE(capture.open());
    EXPECT_TRUE(capture.grab());
    EXPECT_TRUE(capture.grab());
    // Lost on the third grab, back on the third re-open.
    const Result<StereoFrame> recovered = capture.grab();
    EXPECT_TRUE(recovered) << recovered.message();
    EXPECT_EQ(sleeps, 3);
  }
  StereoCapture hopeless(std::make_unique<FlakyCamera>(0, 99), RetryPolicy{2, std::chrono::milliseconds(1)});
  hopeless.setSleeper([](std::chrono::milliseconds) {});
  ASSERT_TRUE(hopeless.open());
  EXPECT_THAT(hopeless.grab().message(), HasSubstr("flaky camera: no frame (camera lost?); 2 re-open attempts failed"));
}

TEST(PairRecorder, WritesPairsThatReplayIdentically) {
  const fs::path dir = test::tempDir();
  PairRecorder recorder(dir / "run");
  std::vector<StereoFrame> written;
  for (int k = 0; k < 3; ++k) {
    StereoFrame frame;
    frame.left = numberedFrame(k);
    frame.right = numberedFrame(k + 1);
    ASSERT_TRUE(recorder.write(frame));
    written.push_back(frame);
  }
  EXPECT_EQ(recorder.written(), 3);
  EXPECT_TRUE(fs::exists(dir / "run" / "left" / "000002.png"));
  // No temporaries left behind.
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir / "run")) files += entry.is_regular_file();
  EXPECT_EQ(files, 6);
  StereoCapture replay(makeImageFolderSource(dir / "run" / "left"), makeImageFolderSource(dir / "run" / "right"));
  ASSERT_TRUE(replay.open());
  for (int k = 0; k < 3; ++k) {
    Result<StereoFrame> frame = replay.grab();
    ASSERT_TRUE(frame) << frame.message();
    EXPECT_EQ(cv::norm(frame->left, written[std::size_t(k)].left, cv::NORM_INF), 0);  // PNG: lossless
    EXPECT_EQ(cv::norm(frame->right, written[std::size_t(k)].right, cv::NORM_INF), 0);
  }
  StereoFrame psvs;
  psvs.left = numberedFrame(0);
  PairRecorder psvs_recorder(dir / "psvs");
  ASSERT_TRUE(psvs_recorder.write(psvs));
  EXPECT_TRUE(fs::exists(dir / "psvs" / "complex" / "000000.png"));
  EXPECT_THAT(recorder.write(StereoFrame{}).message(), HasSubstr("empty frame"));
}

}  // namespace
}  // namespace seampilot
