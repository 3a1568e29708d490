// Test fixtures over the scene synthesizer: edge images, picking a seam's copy by its
// ground truth, and the 3D error of points against the ground-truth centreline.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "seampilot/core/scene_synth.h"

namespace seampilot::test {

// Binary 1-px edges of dark lines (threshold below the plate, thinned) or of step edges
// (Canny on a blurred image, thresholds set for a step of 30+ grey levels over a texture of
// 15 grey levels RMS), on an 8-bit image.
cv::Mat1b edgesForStyle(const cv::Mat& grey8, SeamStyle style);

// The plate's outline in the scene's camera frame, closed, every <= spacing_mm.
std::vector<Eigen::Vector3d> plateOutline(const Scene& scene, double spacing_mm = 0.5);

// What a user does with the erase tool before clicking a step seam (the seam ends on the
// plate's outline, a stronger edge): clears edge pixels within `radius` px of the closed
// image polyline.
void eraseNear(cv::Mat1b& edges, const std::vector<cv::Point2d>& outline, int radius);

// The seam a seed click on the edge pixel nearest to `pixel` (within `radius`) picks
// (traceSeedSeam).
std::vector<cv::Point> componentNear(const cv::Mat1b& edges, cv::Point2d pixel, int radius = 6);

// Distance (mm) from `point` to the polyline (closed joins the ends).
double distanceToPolyline(const Eigen::Vector3d& point, const std::vector<Eigen::Vector3d>& polyline, bool closed);

struct ErrorStats {
  double rms = 0;
  double max = 0;
  size_t count = 0;
  double coverage = 0;  // coverageOf the seam (of all the seams together)
};
ErrorStats errorAgainst(const std::vector<Eigen::Vector3d>& points, const SeamGroundTruth& truth);
// Distance to the nearest of several seams: the truth of a junction, whose branches are
// separate ground-truth seams but one connected edge (one click picks them all).
ErrorStats errorAgainst(const std::vector<Eigen::Vector3d>& points, const std::vector<SeamGroundTruth>& seams);

// Share of a ground-truth seam's samples with a point within 1 mm: how much of the seam a
// set of output points covers.
double coverageOf(const SeamGroundTruth& truth, const std::vector<Eigen::Vector3d>& points);

}  // namespace seampilot::test
