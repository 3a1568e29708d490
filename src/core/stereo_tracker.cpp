#include "seampilot/core/stereo_tracker.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "seampilot/core/uncertainty.h"

namespace seampilot {

std::string toString(TargetState state) {
  switch (state) {
    case TargetState::kTracked:
      return "tracked";
    case TargetState::kUntrustworthy:
      return "untrustworthy";
    case TargetState::kLost:
      return "lost";
    case TargetState::kReleased:
      return "released";
  }
  return "unknown";
}

std::string toString(TargetColour colour) {
  switch (colour) {
    case TargetColour::kGreen:
      return "green";
    case TargetColour::kBlue:
      return "blue";
    case TargetColour::kYellow:
      return "yellow";
    case TargetColour::kRed:
      return "red";
  }
  return "unknown";
}

cv::Scalar toBgr(TargetColour colour) {
  switch (colour) {
    case TargetColour::kGreen:
      return {0, 200, 0};
    case TargetColour::kBlue:
      return {255, 80, 0};
    case TargetColour::kYellow:
      return {0, 220, 255};
    case TargetColour::kRed:
      return {0, 0, 255};
  }
  return {255, 255, 255};
}

Status TrackerOptions::validate() const {
  auto error = [](const char* field, auto value, const char* rule) {
    return Status::error(detail::concat("tracker option ", field, " must be ", rule, ", got ", value));
  };
  if (window_half < 1 || window_half > 30) return error("window_half", window_half, "in [1, 30]");
  if (lk_window_half < 0 || lk_window_half > 30) return error("lk_window_half", lk_window_half, "in [0, 30]");
  if (search_half < 1) return error("search_half", search_half, ">= 1");
  if (!(nominal_distance_mm > 0) || !std::isfinite(nominal_distance_mm)) {
    return error("nominal_distance_mm", nominal_distance_mm, "> 0");
  }
  if (!(dy_threshold_px > 0) || !std::isfinite(dy_threshold_px))
    return error("dy_threshold_px", dy_threshold_px, "> 0");
  if (!(grasp_distance_mm >= 0) || !std::isfinite(grasp_distance_mm)) {
    return error("grasp_distance_mm", grasp_distance_mm, ">= 0");
  }
  if (min_corners < 0) return error("min_corners", min_corners, ">= 0");
  if (!(harris_threshold >= 0)) return error("harris_threshold", harris_threshold, ">= 0");
  if (pyramid_levels < 0 || pyramid_levels > 8) return error("pyramid_levels", pyramid_levels, "in [0, 8]");
  if (lk_iterations < 1) return error("lk_iterations", lk_iterations, ">= 1");
  if (!(lk_epsilon > 0)) return error("lk_epsilon", lk_epsilon, "> 0");
  if (!(max_track_error > 0)) return error("max_track_error", max_track_error, "> 0");
  if (!(pixel_sigma > 0) || !std::isfinite(pixel_sigma)) return error("pixel_sigma", pixel_sigma, "> 0");
  return Status::ok();
}

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Vector2d idealPixel(const PinholeCamera& camera, const cv::Point2d& pixel) {
  const Eigen::Vector3d ray = camera.unproject(Eigen::Vector2d(pixel.x, pixel.y));
  const Eigen::Vector3d ideal = camera.cameraMatrix() * ray;
  return ideal.hnormalized();
}

cv::Mat toGrey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

}  // namespace

Result<StereoTracker> StereoTracker::create(const StereoRig& rig, const TrackerOptions& options) {
  if (Status status = options.validate(); !status) return status;
  if (Status status = rig.validate(); !status) return Status::error("tracker rig: " + status.message());
  if (rig.left.width <= 0 || rig.left.height <= 0) {
    return Status::error("tracker rig: the image size must be known (image_width / image_height)");
  }
  Result<StereoTriangulator> triangulator = StereoTriangulator::create(rig.leftProjection(), rig.rightProjection());
  if (!triangulator) return Status::error("tracker rig: " + triangulator.message());
  StereoTracker tracker;
  tracker.rig_ = rig;
  tracker.options_ = options;
  tracker.triangulator_ = std::move(triangulator).value();
  const Eigen::Matrix3d rotation = rig.right_from_left.linear();
  const Eigen::Vector3d translation = rig.right_from_left.translation();
  tracker.fundamental_ =
      rig.right.cameraMatrix().inverse().transpose() * skew(translation) * rotation * rig.left.cameraMatrix().inverse();
  return tracker;
}

Status StereoTracker::processFrame(const cv::Mat& left, const cv::Mat& right) {
  const cv::Size size(rig_.left.width, rig_.left.height);
  for (const auto& [image, name] : {std::pair{&left, "left"}, std::pair{&right, "right"}}) {
    if (image->empty()) return Status::error(detail::concat(name, " image is empty"));
    if (image->depth() != CV_8U)
      return Status::error(detail::concat(name, " image must be 8-bit, got type ", image->type()));
    if (image->size() != size) {
      return Status::error(detail::concat(name, " image is ", image->cols, "x", image->rows,
                                          " but the rig is calibrated for ", size.width, "x", size.height));
    }
  }
  const cv::Size window = lkWindow();
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options_.lk_iterations,
                                  options_.lk_epsilon);
  cv::Mat left_grey = toGrey(left).clone();
  std::vector<cv::Mat> left_pyramid, right_pyramid;
  cv::buildOpticalFlowPyramid(left_grey, left_pyramid, window, options_.pyramid_levels, true);
  cv::buildOpticalFlowPyramid(toGrey(right), right_pyramid, window, options_.pyramid_levels, false);

  // Released targets were reported for one frame.
  std::erase_if(targets_, [](const Target& target) { return target.state == TargetState::kReleased; });

  // Step 7: the live targets into the new left image.
  points_.clear();
  std::vector<std::size_t> moving;
  for (std::size_t i = 0; i < targets_.size(); ++i) {
    if (targets_[i].state == TargetState::kLost) continue;
    moving.push_back(i);
    points_.emplace_back(float(targets_[i].left.x), float(targets_[i].left.y));
  }
  if (!points_.empty() && !left_pyramid_.empty()) {
    moved_ = points_;
    cv::calcOpticalFlowPyrLK(left_pyramid_, left_pyramid, points_, moved_, status_, errors_, window,
                             options_.pyramid_levels, criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
    const double margin = options_.window_half;
    for (std::size_t k = 0; k < moving.size(); ++k) {
      Target& target = targets_[moving[k]];
      const cv::Point2d position(moved_[k].x, moved_[k].y);
      const bool inside = position.x >= margin && position.y >= margin && position.x < size.width - 1 - margin &&
                          position.y < size.height - 1 - margin;
      if (!status_[k] || !inside || errors_[k] > options_.max_track_error) {
        target.state = TargetState::kLost;
        target.colour = TargetColour::kRed;
        target.right.reset();
        target.note = !status_[k] ? "left track failed" : !inside ? "left the image" : "left track error too high";
        continue;
      }
      target.left = position;
    }
  }
  left_pyramid_ = std::move(left_pyramid);
  right_pyramid_ = std::move(right_pyramid);
  left_grey_ = std::move(left_grey);
  ++frame_index_;

  // Steps 2-6 for every live target.
  for (Target& target : targets_) {
    if (target.state != TargetState::kLost) measure(target);
  }
  return Status::ok();
}

cv::Size StereoTracker::lkWindow() const {
  const int half = options_.lk_window_half > 0 ? options_.lk_window_half : options_.window_half;
  return {2 * half + 1, 2 * half + 1};
}

int StereoTracker::countCorners(const cv::Point2d& centre) const {
  // Harris response over the window plus a margin (the response's own support), then the
  // local maxima inside the window above the absolute threshold.
  const int w = options_.window_half;
  const int margin = 3;
  const cv::Rect image_rect(0, 0, left_grey_.cols, left_grey_.rows);
  const cv::Point corner(int(std::lround(centre.x)) - w - margin, int(std::lround(centre.y)) - w - margin);
  const cv::Rect patch_rect = cv::Rect(corner, cv::Size(2 * (w + margin) + 1, 2 * (w + margin) + 1)) & image_rect;
  if (patch_rect.width < 3 || patch_rect.height < 3) return 0;
  cv::Mat response;
  cv::cornerHarris(left_grey_(patch_rect), response, 3, 3, options_.harris_k, cv::BORDER_REPLICATE);
  int count = 0;
  const cv::Point centre_in_patch(int(std::lround(centre.x)) - patch_rect.x, int(std::lround(centre.y)) - patch_rect.y);
  for (int y = std::max(1, centre_in_patch.y - w); y <= std::min(response.rows - 2, centre_in_patch.y + w); ++y) {
    for (int x = std::max(1, centre_in_patch.x - w); x <= std::min(response.cols - 2, centre_in_patch.x + w); ++x) {
      const float value = response.at<float>(y, x);
      if (value <= options_.harris_threshold) continue;
      bool maximum = true;
      for (int dy = -1; dy <= 1 && maximum; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if ((dx != 0 || dy != 0) && response.at<float>(y + dy, x + dx) > value) {
            maximum = false;
            break;
          }
        }
      }
      count += maximum;
    }
  }
  return count;
}

cv::Point2d StereoTracker::predictedRight(const Target& target) const {
  if (options_.follow_disparity && target.offset_known) return target.left + target.stereo_offset;
  // The rig's offset for a point at the nominal distance along the left pixel's ray.
  const Eigen::Vector3d ray = rig_.left.unproject(Eigen::Vector2d(target.left.x, target.left.y));
  const Eigen::Vector3d point = ray.normalized() * options_.nominal_distance_mm;
  const Eigen::Vector3d in_right = rig_.right_from_left * point;
  if (in_right.z() <= 0) return target.left;
  const Eigen::Vector2d pixel = rig_.right.project(in_right);
  return {pixel.x(), pixel.y()};
}

TargetColour StereoTracker::colourOf(const Target& target) const {
  switch (target.state) {
    case TargetState::kTracked:
      return target.distance_mm && *target.distance_mm < options_.grasp_distance_mm ? TargetColour::kBlue
                                                                                    : TargetColour::kGreen;
    case TargetState::kUntrustworthy:
      return TargetColour::kYellow;
    case TargetState::kLost:
    case TargetState::kReleased:
      return TargetColour::kRed;
  }
  return TargetColour::kRed;
}

void StereoTracker::measure(Target& target) {
  auto untrustworthy = [&](std::string why) {
    target.state = TargetState::kUntrustworthy;
    target.note = std::move(why);
    target.colour = colourOf(target);
  };
  // Steps 2-3: the corners are counted every frame for the pilot's information; only a new
  // target is cancelled for want of them (a window that drifts onto a weaker corner keeps
  // being tracked as long as Lucas-Kanade converges).
  target.corners = countCorners(target.left);
  // Steps 4-5.
  const cv::Point2d predicted = predictedRight(target);
  const cv::Size window = lkWindow();
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, options_.lk_iterations,
                                  options_.lk_epsilon);
  std::vector<cv::Point2f> from{cv::Point2f(float(target.left.x), float(target.left.y))};
  std::vector<cv::Point2f> to{cv::Point2f(float(predicted.x), float(predicted.y))};
  cv::calcOpticalFlowPyrLK(left_pyramid_, right_pyramid_, from, to, status_, errors_, window, options_.pyramid_levels,
                           criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
  target.right.reset();
  if (!status_[0] || errors_[0] > options_.max_track_error) {
    untrustworthy("stereo match failed");
    return;
  }
  const cv::Point2d match(to[0].x, to[0].y);
  if (std::abs(match.x - predicted.x) > options_.search_half ||
      std::abs(match.y - predicted.y) > options_.search_half) {
    untrustworthy("stereo match outside the search window");
    return;
  }
  target.right = match;
  // Step 6.
  const Eigen::Vector2d left_ideal = idealPixel(rig_.left, target.left);
  const Eigen::Vector2d right_ideal = idealPixel(rig_.right, match);
  const Eigen::Vector3d line = fundamental_ * left_ideal.homogeneous();
  target.dy_px = std::abs(line.dot(right_ideal.homogeneous())) / line.head<2>().norm();
  if (target.dy_px > options_.dy_threshold_px) {
    untrustworthy(detail::concat("|d_y| = ", target.dy_px, " px > ", options_.dy_threshold_px));
    return;
  }
  const Result<TriangulatedPoint> point = triangulator_->triangulate(left_ideal, right_ideal);
  if (!point) {
    untrustworthy("triangulation: " + point.message());
    return;
  }
  target.camera_point = point->position;
  target.robot_point = robot_from_camera_ * point->position;
  target.distance_mm = point->position.norm();
  const Result<Eigen::Matrix3d> covariance = triangulationCovariance(
      triangulator_->leftProjection(), triangulator_->rightProjection(), left_ideal, right_ideal, options_.pixel_sigma);
  target.sigma_mm = covariance ? sigmaAlongAxis(*covariance, point->position) : 0.0;
  target.measured_frame = frame_index_;
  target.stereo_offset = match - target.left;
  target.offset_known = true;
  target.state = TargetState::kTracked;
  target.note.clear();
  target.colour = colourOf(target);
}

Result<int> StereoTracker::addTarget(const cv::Point2d& left_pixel) {
  if (left_pyramid_.empty()) return Status::error("no frame yet: a target needs an image");
  const double margin = options_.window_half;
  if (!(left_pixel.x >= margin && left_pixel.y >= margin && left_pixel.x < rig_.left.width - 1 - margin &&
        left_pixel.y < rig_.left.height - 1 - margin)) {
    return Status::error(detail::concat("(", left_pixel.x, ", ", left_pixel.y, ") is outside the image (or within ",
                                        options_.window_half, " px of its border)"));
  }
  const int corners = countCorners(left_pixel);
  if (corners < options_.min_corners) {
    return Status::error(detail::concat("cancelled: ", corners, " Harris corner", corners == 1 ? "" : "s",
                                        " in the window (at least ", options_.min_corners, " needed)"));
  }
  Target target;
  target.id = next_id_++;
  target.left = left_pixel;
  measure(target);
  targets_.push_back(target);
  return target.id;
}

bool StereoTracker::releaseTarget(int id) {
  for (Target& target : targets_) {
    if (target.id == id && target.state != TargetState::kReleased) {
      target.state = TargetState::kReleased;
      target.colour = TargetColour::kRed;
      target.right.reset();
      return true;
    }
  }
  return false;
}

StereoTracker::ClickResult StereoTracker::click(const cv::Point2d& left_pixel) {
  ClickResult result;
  // The newest target wins where windows overlap.
  for (auto it = targets_.rbegin(); it != targets_.rend(); ++it) {
    if (it->state == TargetState::kReleased) continue;
    if (std::abs(left_pixel.x - it->left.x) <= options_.window_half + 0.5 &&
        std::abs(left_pixel.y - it->left.y) <= options_.window_half + 0.5) {
      releaseTarget(it->id);
      result.kind = ClickResult::Kind::kReleased;
      result.id = it->id;
      return result;
    }
  }
  const Result<int> added = addTarget(left_pixel);
  if (!added) {
    result.kind = ClickResult::Kind::kCancelled;
    result.reason = added.message();
    return result;
  }
  result.kind = ClickResult::Kind::kAdded;
  result.id = *added;
  return result;
}

void StereoTracker::drawOverlay(cv::Mat& image) const {
  SP_CHECK(image.type() == CV_8UC3, "overlay needs a BGR image, got type ", image.type());
  const int w = options_.window_half;
  int row = 0;
  for (const Target& target : targets_) {
    if (target.state == TargetState::kReleased) continue;
    const cv::Scalar colour = toBgr(target.colour);
    const cv::Point centre(int(std::lround(target.left.x)), int(std::lround(target.left.y)));
    cv::rectangle(image, centre - cv::Point(w + 1, w + 1), centre + cv::Point(w + 1, w + 1), colour, 1, cv::LINE_AA);
    char text[96];
    if (target.distance_mm) {
      std::snprintf(text, sizeof text, "%.2f m", *target.distance_mm / 1000.0);
      cv::putText(image, text, centre + cv::Point(-w - 1, -w - 4), cv::FONT_HERSHEY_SIMPLEX, 0.4, colour, 1,
                  cv::LINE_AA);
    }
    std::snprintf(text, sizeof text, "%d", target.id);
    cv::putText(image, text, centre + cv::Point(w + 3, w + 3), cv::FONT_HERSHEY_SIMPLEX, 0.35, colour, 1, cv::LINE_AA);
    // The list at the bottom: number and robot-frame position with sigma.
    if (target.distance_mm) {
      std::snprintf(text, sizeof text, "%d: (%.0f, %.0f, %.0f) mm +-%.0f", target.id, target.robot_point.x(),
                    target.robot_point.y(), target.robot_point.z(), target.sigma_mm);
    } else {
      std::snprintf(text, sizeof text, "%d: %s", target.id, toString(target.state).c_str());
    }
    const cv::Point origin(6, image.rows - 8 - 14 * row++);
    cv::putText(image, text, origin, cv::FONT_HERSHEY_SIMPLEX, 0.4, colour, 1, cv::LINE_AA);
  }
}

}  // namespace seampilot
