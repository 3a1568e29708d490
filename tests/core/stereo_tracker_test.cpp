#include "seampilot/core/stereo_tracker.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <map>

#include "planar_stereo_sequence.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

struct Frame {
  cv::Mat left, right;
  Isometry3 world_from_left;
};

// Five seconds at 20 fps of an approach from 1.2 m to 0.75 m (crossing the 1 m grasp
// distance) with a strong shake: +-0.8 deg and +-4 mm per frame, drawn independently, so
// the image jumps by up to ~20 px between frames.
struct ShakingSequence {
  StereoRig rig = test::idealVergedRig();
  test::PlateScene scene = test::makePlateScene();
  std::vector<Frame> frames;
};

const ShakingSequence& shakingSequence() {
  static const ShakingSequence sequence = [] {
    ShakingSequence s;
    const std::vector<Isometry3> poses = test::shakingApproach(100, 450.0, 0.8, 4.0);
    for (const Isometry3& world_from_left : poses) {
      Frame frame;
      frame.world_from_left = world_from_left;
      frame.left = s.scene.render(s.rig.left, world_from_left);
      frame.right = s.scene.render(s.rig.right, world_from_left * s.rig.right_from_left.inverse());
      s.frames.push_back(frame);
    }
    return s;
  }();
  return sequence;
}

StereoTracker makeTracker(const StereoRig& rig, TrackerOptions options = {}) {
  options.nominal_distance_mm = 1200;
  Result<StereoTracker> tracker = StereoTracker::create(rig, options);
  EXPECT_TRUE(tracker) << tracker.message();
  return std::move(tracker).value();
}

// As a pilot does: a click on a visible feature near the wanted point (the first accepted
// click within +-6 px, nearest first).
StereoTracker::ClickResult clickNear(StereoTracker& tracker, const cv::Point2d& wanted, cv::Point2d* where = nullptr) {
  StereoTracker::ClickResult result;
  for (int radius = 0; radius <= 6; ++radius) {
    for (int dy = -radius; dy <= radius; ++dy) {
      for (int dx = -radius; dx <= radius; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != radius) continue;
        const cv::Point2d point = wanted + cv::Point2d(dx, dy);
        result = tracker.click(point);
        if (result.kind == StereoTracker::ClickResult::Kind::kAdded) {
          if (where) *where = point;
          return result;
        }
      }
    }
  }
  return result;
}

TEST(StereoTracker, OptionsAndRigErrorsNameTheProblem) {
  const StereoRig rig = test::idealVergedRig();
  TrackerOptions options;
  options.window_half = 0;
  EXPECT_THAT(StereoTracker::create(rig, options).message(), HasSubstr("window_half"));
  options = {};
  options.pixel_sigma = 0;
  EXPECT_THAT(StereoTracker::create(rig, options).message(), HasSubstr("pixel_sigma"));
  options = {};
  options.dy_threshold_px = -1;
  EXPECT_THAT(StereoTracker::create(rig, options).message(), HasSubstr("dy_threshold_px"));
  StereoRig no_size = rig;
  no_size.left.width = no_size.left.height = no_size.right.width = no_size.right.height = 0;
  EXPECT_THAT(StereoTracker::create(no_size).message(), HasSubstr("image size"));
  StereoRig no_baseline = rig;
  no_baseline.right_from_left.translation().setZero();
  EXPECT_FALSE(StereoTracker::create(no_baseline));
}

TEST(StereoTracker, FrameAndClickErrors) {
  const ShakingSequence& s = shakingSequence();
  StereoTracker tracker = makeTracker(s.rig);
  EXPECT_THAT(tracker.addTarget({320, 240}).message(), HasSubstr("no frame yet"));
  EXPECT_THAT(tracker.processFrame(s.frames[0].left, cv::Mat()).message(), HasSubstr("right image is empty"));
  EXPECT_THAT(tracker.processFrame(s.frames[0].left(cv::Rect(0, 0, 320, 240)), s.frames[0].right).message(),
              HasSubstr("left image is 320x240 but the rig is calibrated for 640x480"));
  cv::Mat wrong_depth;
  s.frames[0].right.convertTo(wrong_depth, CV_16U);
  EXPECT_THAT(tracker.processFrame(s.frames[0].left, wrong_depth).message(), HasSubstr("8-bit"));
  ASSERT_TRUE(tracker.processFrame(s.frames[0].left, s.frames[0].right));
  EXPECT_THAT(tracker.addTarget({2, 240}).message(), HasSubstr("outside the image"));
  EXPECT_FALSE(tracker.releaseTarget(42));
}

TEST(StereoTracker, ClickOnAFlatPatchIsCancelledForWantOfCorners) {
  const ShakingSequence& s = shakingSequence();
  StereoTracker tracker = makeTracker(s.rig);
  ASSERT_TRUE(tracker.processFrame(s.frames[0].left, s.frames[0].right));
  // The centre of the flat texture patch, seen in the first left image.
  const cv::Rect flat = s.scene.flat_texels;
  const double tx = (flat.x + flat.width / 2.0 - 0.5 * (s.scene.texture.cols - 1)) * s.scene.mm_per_texel;
  const double ty = (flat.y + flat.height / 2.0 - 0.5 * (s.scene.texture.rows - 1)) * s.scene.mm_per_texel;
  const Eigen::Vector3d point = s.scene.world_from_plate * Eigen::Vector3d(tx, ty, 0);
  const Eigen::Vector2d pixel = s.rig.left.project(s.frames[0].world_from_left.inverse() * point);
  const StereoTracker::ClickResult click = tracker.click({pixel.x(), pixel.y()});
  EXPECT_EQ(click.kind, StereoTracker::ClickResult::Kind::kCancelled);
  EXPECT_THAT(click.reason, HasSubstr("0 Harris corners in the window (at least 3 needed)"));
  EXPECT_TRUE(tracker.targets().empty());
  // A textured point is accepted and numbered from 1.
  const StereoTracker::ClickResult textured = clickNear(tracker, {200, 200});
  EXPECT_EQ(textured.kind, StereoTracker::ClickResult::Kind::kAdded) << textured.reason;
  EXPECT_EQ(textured.id, 1);
}

struct Truth {
  Eigen::Vector3d world_point;
};

TEST(StereoTracker, ShakingApproachKeepsTargetsDistancesWithinTheStereoBoundAndColoursByTheRules) {
  const ShakingSequence& s = shakingSequence();
  StereoTracker tracker = makeTracker(s.rig);
  ASSERT_TRUE(tracker.processFrame(s.frames[0].left, s.frames[0].right));
  const std::vector<cv::Point2d> clicks{{180, 150}, {460, 140}, {320, 250}, {200, 340}, {470, 330}};
  std::map<int, Truth> truth;
  for (const cv::Point2d& wanted : clicks) {
    cv::Point2d click;
    const StereoTracker::ClickResult result = clickNear(tracker, wanted, &click);
    ASSERT_EQ(result.kind, StereoTracker::ClickResult::Kind::kAdded) << result.reason;
    Truth t;
    ASSERT_TRUE(s.scene.intersect(s.rig.left, s.frames[0].world_from_left, click, t.world_point));
    truth[result.id] = t;
  }
  int measurements = 0, trusted = 0, within_bound = 0, blue = 0, green = 0;
  double worst_drift = 0, worst_ratio = 0;
  for (std::size_t k = 1; k < s.frames.size(); ++k) {
    ASSERT_TRUE(tracker.processFrame(s.frames[k].left, s.frames[k].right));
    const Isometry3 left_from_world = s.frames[k].world_from_left.inverse();
    for (const Target& target : tracker.targets()) {
      ASSERT_NE(target.state, TargetState::kLost)
          << "target " << target.id << " lost at frame " << k << ": " << target.note;
      ++measurements;
      // Drift of the track from the material point it started on.
      const Eigen::Vector2d expected = s.rig.left.project(left_from_world * truth[target.id].world_point);
      const double drift = std::hypot(target.left.x - expected.x(), target.left.y - expected.y());
      worst_drift = std::max(worst_drift, drift);
      if (target.state != TargetState::kTracked) {
        EXPECT_EQ(target.colour, TargetColour::kYellow);
        continue;
      }
      ++trusted;
      // The stereo error: against the plate point under the tracked left pixel.
      Eigen::Vector3d under;
      ASSERT_TRUE(s.scene.intersect(s.rig.left, s.frames[k].world_from_left, target.left, under));
      const double true_distance = (left_from_world * under).norm();
      const double error = std::abs(*target.distance_mm - true_distance);
      ASSERT_GT(target.sigma_mm, 0);
      worst_ratio = std::max(worst_ratio, error / target.sigma_mm);
      within_bound += error <= 3.0 * target.sigma_mm;
      // Colours: blue within grasp distance, green beyond (the rule on the measured distance).
      EXPECT_EQ(target.colour, *target.distance_mm < 1000.0 ? TargetColour::kBlue : TargetColour::kGreen);
      // And the measured side of 1 m agrees with the truth wherever the truth is clear of it.
      if (true_distance < 1000.0 - 3 * target.sigma_mm) {
        EXPECT_EQ(target.colour, TargetColour::kBlue);
      }
      if (true_distance > 1000.0 + 3 * target.sigma_mm) {
        EXPECT_EQ(target.colour, TargetColour::kGreen);
      }
      blue += target.colour == TargetColour::kBlue;
      green += target.colour == TargetColour::kGreen;
    }
  }
  std::printf(
      "shaking approach: %d measurements, %d trusted, %d within 3 sigma (worst %.2f sigma), worst drift %.2f px, "
      "%d blue, %d green\n",
      measurements, trusted, within_bound, worst_ratio, worst_drift, blue, green);
  EXPECT_EQ(measurements, 99 * 5);
  EXPECT_GE(trusted, 0.95 * measurements);
  EXPECT_GE(within_bound, 0.99 * trusted);
  // Not lost: the track stays within its own 9 x 9 window around the material point it was
  // set on (measured 2.1 px after 5 s, the scale having grown 1.6 x).
  EXPECT_LE(worst_drift, 4.0);
  EXPECT_GT(blue, 50);  // the approach crosses 1 m: both colours occur
  EXPECT_GT(green, 50);
}

TEST(StereoTracker, HiddenRightViewTurnsYellowAndRecovers) {
  const ShakingSequence& s = shakingSequence();
  StereoTracker tracker = makeTracker(s.rig);
  ASSERT_TRUE(tracker.processFrame(s.frames[0].left, s.frames[0].right));
  ASSERT_EQ(clickNear(tracker, {320, 250}).kind, StereoTracker::ClickResult::Kind::kAdded);
  int yellow_while_hidden = 0, tracked_after = 0;
  for (std::size_t k = 1; k < 40; ++k) {
    cv::Mat right = s.frames[k].right.clone();
    const bool hidden = k >= 10 && k < 20;
    if (hidden) {
      // Something covers the right camera's view around the match.
      const Target& target = tracker.targets().front();
      const cv::Point2d centre = target.left + target.stereo_offset;
      right(cv::Rect(int(centre.x) - 40, int(centre.y) - 40, 80, 80) & cv::Rect(0, 0, 640, 480)).setTo(cv::Scalar(0));
    }
    ASSERT_TRUE(tracker.processFrame(s.frames[k].left, right));
    const Target& target = tracker.targets().front();
    ASSERT_NE(target.state, TargetState::kLost);
    if (hidden) {
      yellow_while_hidden += target.colour == TargetColour::kYellow;
      EXPECT_FALSE(target.note.empty());
    }
    if (k >= 25) tracked_after += target.state == TargetState::kTracked;
  }
  EXPECT_EQ(yellow_while_hidden, 10);
  EXPECT_EQ(tracked_after, 15);
}

TEST(StereoTracker, SecondClickReleasesTheTarget) {
  const ShakingSequence& s = shakingSequence();
  StereoTracker tracker = makeTracker(s.rig);
  ASSERT_TRUE(tracker.processFrame(s.frames[0].left, s.frames[0].right));
  ASSERT_EQ(clickNear(tracker, {180, 150}).id, 1);
  ASSERT_EQ(clickNear(tracker, {460, 140}).id, 2);
  for (std::size_t k = 1; k < 10; ++k) ASSERT_TRUE(tracker.processFrame(s.frames[k].left, s.frames[k].right));
  const cv::Point2d where = tracker.targets()[0].left + cv::Point2d(2, -3);  // inside the 9 x 9 window
  const StereoTracker::ClickResult second = tracker.click(where);
  EXPECT_EQ(second.kind, StereoTracker::ClickResult::Kind::kReleased);
  EXPECT_EQ(second.id, 1);
  ASSERT_EQ(tracker.targets().size(), 2u);
  EXPECT_EQ(tracker.targets()[0].state, TargetState::kReleased);  // reported for this frame
  ASSERT_TRUE(tracker.processFrame(s.frames[10].left, s.frames[10].right));
  ASSERT_EQ(tracker.targets().size(), 1u);
  EXPECT_EQ(tracker.targets()[0].id, 2);
  EXPECT_NE(tracker.targets()[0].state, TargetState::kLost);
  // A new target takes the next number.
  EXPECT_EQ(clickNear(tracker, {320, 250}).id, 3);
}

TEST(StereoTracker, RobotFrameAndOverlay) {
  const ShakingSequence& s = shakingSequence();
  StereoTracker tracker = makeTracker(s.rig);
  const Isometry3 robot_from_camera =
      makeIsometry(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(100, -50, 700));
  tracker.setRobotFromCamera(robot_from_camera);
  ASSERT_TRUE(tracker.processFrame(s.frames[0].left, s.frames[0].right));
  ASSERT_EQ(clickNear(tracker, {320, 250}).kind, StereoTracker::ClickResult::Kind::kAdded);
  const Target& target = tracker.targets().front();
  ASSERT_EQ(target.state, TargetState::kTracked);
  EXPECT_MATRIX_NEAR(target.robot_point, robot_from_camera * target.camera_point, 1e-9);
  cv::Mat overlay;
  cv::cvtColor(s.frames[0].left, overlay, cv::COLOR_GRAY2BGR);
  const cv::Mat before = overlay.clone();
  tracker.drawOverlay(overlay);
  // The window frame is drawn in the target's colour.
  const cv::Point corner(int(std::lround(target.left.x)) - 5, int(std::lround(target.left.y)));
  EXPECT_GT(cv::norm(overlay(cv::Rect(corner, cv::Size(1, 1))), before(cv::Rect(corner, cv::Size(1, 1)))), 50);
  cv::Mat grey = s.frames[0].left.clone();
  EXPECT_THROW(tracker.drawOverlay(grey), ContractError);
}

}  // namespace
}  // namespace seampilot
