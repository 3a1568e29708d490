// seampilot-cli disparity and track, run in process: outputs against ground truth, errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../core/planar_stereo_sequence.h"
#include "cli_runner.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/stereo_tracker.h"
#include "test_support.h"

namespace seampilot {
namespace {

using test::runCli;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

// A left / right pair of a textured plane at a constant disparity (right(r) = left(r + shift)).
struct ShiftedPair {
  fs::path left, right;
};

ShiftedPair writeShiftedPair(const fs::path& dir, int shift) {
  cv::Mat noise(240, 320 + shift, CV_32F);
  for (int y = 0; y < noise.rows; ++y) {
    for (int x = 0; x < noise.cols; ++x) noise.at<float>(y, x) = float(test::uniform(0, 255));
  }
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::normalize(noise, noise, 20, 235, cv::NORM_MINMAX);
  cv::Mat wide;
  noise.convertTo(wide, CV_8U);
  ShiftedPair pair{dir / "left.png", dir / "right.png"};
  EXPECT_TRUE(cv::imwrite(pair.left.string(), wide(cv::Rect(0, 0, 320, 240))));
  EXPECT_TRUE(cv::imwrite(pair.right.string(), wide(cv::Rect(shift, 0, 320, 240))));
  return pair;
}

// An ideal parallel rig (already rectified), 320 x 240, f = 400 px, baseline 100 mm.
StereoRig parallelRig(int width, int height, double focal) {
  StereoRig rig;
  for (PinholeCamera* camera : {&rig.left, &rig.right}) {
    camera->width = width;
    camera->height = height;
    camera->fx = camera->fy = focal;
    camera->cx = (width - 1) / 2.0;
    camera->cy = (height - 1) / 2.0;
  }
  rig.right_from_left = makeIsometry(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-100, 0, 0));
  return rig;
}

double shareAt(const cv::Mat& disparity16, int value16, int from_x) {
  int hits = 0, counted = 0;
  for (int y = 0; y < disparity16.rows; ++y) {
    for (int x = from_x; x < disparity16.cols; ++x) {
      ++counted;
      hits += std::abs(int(disparity16.at<std::uint16_t>(y, x)) - value16) <= 16;
    }
  }
  return double(hits) / counted;
}

TEST(PilotCli, DisparityWritesSixteenBitDisparityTimesSixteenForBothMethods) {
  const fs::path dir = test::tempDir();
  const ShiftedPair pair = writeShiftedPair(dir, 12);
  for (const std::string method : {"bt", "sgbm"}) {
    const fs::path out = dir / ("disparity_" + method + ".png");
    const test::CliRun run = runCli({"disparity", "--left", pair.left.string(), "--right", pair.right.string(),
                                     "--method", method, "--max-disparity", "31", "--out", out.string(), "--colour",
                                     (dir / ("colour_" + method + ".png")).string()});
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_THAT(run.out, HasSubstr("disparity: " + method + " 320x240, disparities 0..31"));
    EXPECT_THAT(run.out, HasSubstr("12 px at the centre"));
    const cv::Mat disparity = cv::imread(out.string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(disparity.type(), CV_16UC1);
    EXPECT_GE(shareAt(disparity, 12 * 16, 40), 0.95) << method;
    EXPECT_EQ(cv::imread((dir / ("colour_" + method + ".png")).string()).type(), CV_8UC3);
  }
}

TEST(PilotCli, DisparityWithARigRectifiesAndGivesTheDistance) {
  const fs::path dir = test::tempDir();
  const ShiftedPair pair = writeShiftedPair(dir, 10);
  fs::create_directories(dir / "rig");
  ASSERT_TRUE(writeStereoRig(dir / "rig", parallelRig(320, 240, 400)));
  const test::CliRun run = runCli({"disparity", "--left", pair.left.string(), "--right", pair.right.string(), "--rig",
                                   (dir / "rig").string(), "--max-disparity", "31", "--out", (dir / "d.png").string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("rectified"));
  // Z = f B / d = 400 * 100 / 10.
  EXPECT_THAT(run.out, HasSubstr("10 px at the centre, distance 4000 mm"));
}

// The execution options do not change the result; the unfilled output leaves the strip that
// only the left camera sees (x < 12 for a 12 px shift) unknown.
TEST(PilotCli, DisparityThreadsLeftRightCheckAndUnfilledOutput) {
  const fs::path dir = test::tempDir();
  const ShiftedPair pair = writeShiftedPair(dir, 12);
  const auto run = [&](const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> arguments = {
        "disparity", "--left", pair.left.string(),   "--right", pair.right.string(), "--max-disparity",
        "31",        "--out",  (dir / name).string()};
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    const test::CliRun result = runCli(arguments);
    EXPECT_EQ(result.code, 0) << result.err;
    return cv::imread((dir / name).string(), cv::IMREAD_UNCHANGED);
  };
  const cv::Mat one = run("one.png", {"--threads", "1"});
  const cv::Mat two = run("two.png", {"--threads", "2"});
  ASSERT_EQ(one.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(one != two), 0);
  const cv::Mat unfilled = run("unfilled.png", {"--no-fill", "--left-right-check"});
  ASSERT_EQ(unfilled.type(), CV_16UC1);
  EXPECT_GE(shareAt(unfilled, 12 * 16, 40), 0.95);
  const cv::Mat strip = unfilled.colRange(0, 12);
  EXPECT_GE(1.0 - double(cv::countNonZero(strip)) / double(strip.total()), 0.9);
  EXPECT_EQ(runCli({"disparity", "--left", pair.left.string(), "--right", pair.right.string(), "--threads", "-1",
                    "--out", (dir / "bad.png").string()})
                .code,
            2);
}

TEST(PilotCli, DisparityErrors) {
  const fs::path dir = test::tempDir();
  const ShiftedPair pair = writeShiftedPair(dir, 5);
  test::CliRun run = runCli({"disparity", "--left", (dir / "none.png").string(), "--right", pair.right.string(),
                             "--out", (dir / "d.png").string()});
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("none.png: no such file"));
  run = runCli({"disparity", "--left", pair.left.string(), "--right", pair.right.string(), "--method", "bm", "--out",
                (dir / "d.png").string()});
  EXPECT_EQ(run.code, 2);
  run = runCli({"disparity", "--left", pair.left.string(), "--right", pair.right.string(), "--cost-window", "4",
                "--out", (dir / "d.png").string()});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("cost_window"));
  run = runCli({"disparity", "--left", pair.left.string(), "--right", pair.right.string(), "--rig",
                (dir / "norig").string(), "--out", (dir / "d.png").string()});
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("intrinsics.yml"));
  EXPECT_FALSE(fs::exists(dir / "d.png"));
}

// A recorded shaking approach: left/ and right/ folders plus the rig's files.
fs::path writeRecordedSequence(const fs::path& dir, int frames) {
  const StereoRig rig = test::idealVergedRig();
  const test::PlateScene scene = test::makePlateScene();
  const std::vector<Isometry3> poses = test::shakingApproach(frames, 150.0, 0.5, 3.0);
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  for (int k = 0; k < frames; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "%04d.png", k);
    EXPECT_TRUE(cv::imwrite((dir / "left" / name).string(), scene.render(rig.left, poses[std::size_t(k)])));
    EXPECT_TRUE(cv::imwrite((dir / "right" / name).string(),
                            scene.render(rig.right, poses[std::size_t(k)] * rig.right_from_left.inverse())));
  }
  fs::create_directories(dir / "rig");
  EXPECT_TRUE(writeStereoRig(dir / "rig", rig));
  return dir;
}

// Pixels near the wanted ones where a click is accepted (enough Harris corners), as a pilot
// would pick them on the first frame.
std::vector<std::string> acceptedClicks(const fs::path& dir, const std::vector<cv::Point>& wanted) {
  StereoTracker tracker = StereoTracker::create(test::idealVergedRig()).value();
  EXPECT_TRUE(tracker.processFrame(cv::imread((dir / "left" / "0000.png").string(), cv::IMREAD_GRAYSCALE),
                                   cv::imread((dir / "right" / "0000.png").string(), cv::IMREAD_GRAYSCALE)));
  std::vector<std::string> clicks;
  for (const cv::Point& point : wanted) {
    for (int d = 0; d < 12; ++d) {
      const cv::Point candidate = point + cv::Point(d, d / 2);
      if (tracker.addTarget(candidate)) {
        clicks.push_back(std::to_string(candidate.x) + "," + std::to_string(candidate.y));
        break;
      }
    }
  }
  EXPECT_EQ(clicks.size(), wanted.size());
  return clicks;
}

TEST(PilotCli, TrackReplaysASequenceAndWritesEveryFrame) {
  const fs::path dir = writeRecordedSequence(test::tempDir(), 20);
  const std::vector<std::string> clicks = acceptedClicks(dir, {{180, 150}, {330, 250}});
  ASSERT_EQ(clicks.size(), 2u);
  const test::CliRun run =
      runCli({"track", "--left", (dir / "left").string(), "--right", (dir / "right").string(), "--rig",
              (dir / "rig").string(), "--target", clicks[0], "--target", clicks[1], "--target", "2,2",
              "--nominal-distance", "1200", "--release", "2:12", "--out", (dir / "tracks.json").string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("track: 20 frames"));
  std::ifstream in(dir / "tracks.json");
  const nlohmann::json tracks = nlohmann::json::parse(in);
  ASSERT_EQ(tracks["frames"].size(), 20u);
  ASSERT_EQ(tracks["cancelled"].size(), 1u);  // (2, 2) is at the border
  EXPECT_THAT(tracks["cancelled"][0]["reason"].get<std::string>(), HasSubstr("outside the image"));
  const test::PlateScene scene = test::makePlateScene();
  const StereoRig rig = test::idealVergedRig();
  const std::vector<Isometry3> poses = test::shakingApproach(20, 150.0, 0.5, 3.0);
  int measured = 0;
  for (const nlohmann::json& frame : tracks["frames"]) {
    const int index = frame["index"].get<int>();
    for (const nlohmann::json& target : frame["targets"]) {
      const std::string state = target["state"].get<std::string>();
      EXPECT_NE(state, "lost");
      if (target["id"] == 2 && index == 12) {
        EXPECT_EQ(state, "released");
      }
      if (target["id"] == 2) {
        EXPECT_LE(index, 12);  // gone after the frame it was released in
      }
      if (state != "tracked") continue;
      // The distance against the plate under the tracked pixel, within 3 sigma.
      const cv::Point2d pixel(target["left_px"][0].get<double>(), target["left_px"][1].get<double>());
      Eigen::Vector3d under;
      ASSERT_TRUE(scene.intersect(rig.left, poses[std::size_t(index)], pixel, under));
      const double truth = (poses[std::size_t(index)].inverse() * under).norm();
      EXPECT_NEAR(target["distance_mm"].get<double>(), truth, 3 * target["sigma_mm"].get<double>());
      EXPECT_EQ(target["colour"].get<std::string>(), target["distance_mm"].get<double>() < 1000 ? "blue" : "green");
      ++measured;
    }
  }
  EXPECT_GE(measured, 20 + 12 - 2);
}

TEST(PilotCli, TrackErrors) {
  const fs::path dir = test::tempDir();
  test::CliRun run = runCli({"track", "--left", (dir / "none").string(), "--right", (dir / "none").string(), "--rig",
                             (dir / "rig").string(), "--target", "10,10", "--out", (dir / "t.json").string()});
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("none"));
  run = runCli({"track", "--left", "a", "--right", "b", "--rig", "r", "--target", "10;10", "--out", "t.json"});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("expected X,Y"));
  run = runCli(
      {"track", "--left", "a", "--right", "b", "--rig", "r", "--target", "1,1", "--release", "x", "--out", "t.json"});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("ID:FRAME"));
  run = runCli({"track", "--left", "a", "--right", "b", "--rig", "r", "--out", "t.json"});
  EXPECT_EQ(run.code, 2);
  EXPECT_THAT(run.err, HasSubstr("at least one --target"));
}

}  // namespace
}  // namespace seampilot
