// A shape drawn in one view has no edge in the other (seed 000 Fig. 6 draws lines from the
// torch to the seam). A drawn straight segment whose two end points lie on features the other
// view also shows (the torch tip, a seam end, texture) is matched end point by end point:
//  - a (2 w + 1)^2 window around each end point is searched along the other view's epipolar
//    row over the rig's offset range by normalised cross-correlation (cv::matchTemplate,
//    TM_CCOEFF_NORMED), the peak refined to sub-pixel by a parabola;
//  - a match needs a high score and a unique peak (the best peak clearly above any other one
//    more than two pixels away), else it is refused with the reason;
//  - in a PSVS complex image both copies are searched (either view may be the one drawn in),
//    the template's own position excluded, and both end points must agree on the view.
// The result is a two-point SeamCorrespondence: computeSeamPath triangulates the two end
// points and spaces the path's points along the 3D segment between them. A drawn arc is
// matched by three of its points and built as the 3D circle through them.
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "seampilot/core/correspondence.h"
#include "seampilot/core/error.h"
#include "seampilot/core/subpixel.h"

namespace seampilot {

struct EndpointMatchOptions {
  int half_window = 7;     // w: the template is (2w+1) x (2w+1)
  double min_score = 0.8;  // normalised cross-correlation of the best peak (two cameras)
  // In a PSVS complex image both views are superimposed: a window holds its own view's patch
  // plus an unrelated patch of the other view, so even a true match scores lower.
  double min_score_shared_image = 0.6;
  double max_second_ratio = 0.95;          // second peak / best peak above this: ambiguous
  double sigma_offset_px = 0.1;            // reported standard deviation of a matched offset (see docs)
  std::optional<ViewRole> reference_role;  // empty: both for a PSVS, left for two cameras
  // An end point on a seam (a line or a step crossing the row): both positions are then
  // refined along their rows as the seam correspondence does (subpixel.h), which removes the
  // correlation's bias on a tilted plate. Empty, or a failed refinement: the NCC peak stands.
  std::optional<SeamProfile> edge_profile;
  [[nodiscard]] Status validate() const;
};

struct EndpointMatch {
  ViewRole role = ViewRole::kLeft;  // the view the end point was drawn in
  cv::Point2d reference;            // as given
  cv::Point2d other;                // sub-pixel, in the other view
  double score = 0;                 // NCC of the best peak
  double second_score = -1;         // NCC of the best other peak (-1 when there is none)
  bool edge_refined = false;        // positions refined on the edge (options.edge_profile)
};

// Errors (Status): grey images empty, of different sizes or not one channel; the window off
// the image; no offset range inside the image; no peak above min_score; an ambiguous peak.
Result<EndpointMatch> matchEndpoint(const cv::Mat& reference_grey, const cv::Mat& other_grey, cv::Point2d pixel,
                                    const MatchGeometry& geometry, const EndpointMatchOptions& options = {});

// Both end points of a drawn segment, matched in the same view role; the correspondence holds
// one polyline of the two points (interpolated = false, confidence = the smaller score).
// Errors: as matchEndpoint, prefixed with "start point" / "end point"; the two points equal;
// the end points matched from different views (PSVS).
Result<SeamCorrespondence> correspondDrawnSegment(const cv::Mat& reference_grey, const cv::Mat& other_grey,
                                                  cv::Point2d start, cv::Point2d end, const MatchGeometry& geometry,
                                                  const EndpointMatchOptions& options = {});

// A drawn polyline, vertex by vertex (each vertex on a feature), straight in 3D between them.
// Errors: fewer than two vertices, two consecutive vertices equal, a vertex not matched
// ("vertex K: ..."), vertices matched from different PSVS views.
Result<SeamCorrespondence> correspondDrawnPolyline(const cv::Mat& reference_grey, const cv::Mat& other_grey,
                                                   const std::vector<cv::Point2d>& vertices,
                                                   const MatchGeometry& geometry,
                                                   const EndpointMatchOptions& options = {});

// A drawn arc by three points on features both views show: its start, a point on the arc
// (`through`, anywhere between the ends; the middle is best) and its end, matched as the
// polyline's vertices are. The correspondence is marked SeamCorrespondence::Shape::kArc, its
// one polyline holds the three points in that order, and computeSeamPath builds the 3D circle
// through them. An arc drawn by centre and angles: its rasterised start, middle and end pixels.
// Errors: as matchEndpoint, prefixed with "start point" / "through point" / "end point"; two
// of the points the same pixel; the points matched from different PSVS views. Points on one
// image line are matched (the arc's plane may pass through the camera); computeSeamPath
// decides on their 3D positions.
Result<SeamCorrespondence> correspondDrawnArc(const cv::Mat& reference_grey, const cv::Mat& other_grey,
                                              cv::Point2d start, cv::Point2d through, cv::Point2d end,
                                              const MatchGeometry& geometry, const EndpointMatchOptions& options = {});

}  // namespace seampilot
