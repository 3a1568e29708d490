#include "seampilot/core/drawn_segment.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <string>

namespace seampilot {

Status EndpointMatchOptions::validate() const {
  if (half_window < 2 || half_window > 50)
    return Status::error(detail::concat("half window = ", half_window, ": must be in 2..50"));
  if (!(min_score > 0 && min_score < 1))
    return Status::error(detail::concat("minimum score = ", min_score, ": must be in (0, 1)"));
  if (!(min_score_shared_image > 0 && min_score_shared_image < 1)) {
    return Status::error(
        detail::concat("minimum score (shared image) = ", min_score_shared_image, ": must be in (0, 1)"));
  }
  if (!(max_second_ratio > 0 && max_second_ratio <= 1))
    return Status::error(detail::concat("second peak ratio = ", max_second_ratio, ": must be in (0, 1]"));
  if (!(sigma_offset_px > 0)) return Status::error("offset sigma must be > 0");
  if (edge_profile && *edge_profile == SeamProfile::kAuto)
    return Status::error("edge profile must be resolved (not auto)");
  return Status::ok();
}

namespace {

// The best unique peak of one role's search; nullopt with `why` when there is none.
struct RoleSearch {
  std::optional<EndpointMatch> match;
  std::string why;
};

RoleSearch searchRole(const cv::Mat& reference, const cv::Mat& other, const cv::Point2d& pixel, ViewRole role,
                      const MatchGeometry& geometry, const EndpointMatchOptions& options) {
  const cv::Point at(cvRound(pixel.x), cvRound(pixel.y));
  RoleSearch search;
  const int w = options.half_window;
  auto [low, high] = geometry.offsetRange(role, cv::Point2d(at));
  if (!std::isfinite(low) || !std::isfinite(high)) {
    search.why = "the rig gives no offset range";
    return search;
  }
  // The other view's row at the middle of the range (rows differ only with refraction terms).
  const double row = geometry.otherRow(role, cv::Point2d(at), at.x + 0.5 * (low + high));
  const int centre_row = cvRound(row);
  int first_column = static_cast<int>(std::floor(at.x + low)) - 1;
  int last_column = static_cast<int>(std::ceil(at.x + high)) + 1;
  first_column = std::max(first_column, w);
  last_column = std::min(last_column, other.cols - 1 - w);
  if (centre_row - w < 0 || centre_row + w >= other.rows || last_column - first_column < 2) {
    search.why = "its offset range leaves the image";
    return search;
  }
  const cv::Mat strip =
      other(cv::Range(centre_row - w, centre_row + w + 1), cv::Range(first_column - w, last_column + w + 1));
  const cv::Mat patch = reference(cv::Range(at.y - w, at.y + w + 1), cv::Range(at.x - w, at.x + w + 1));
  cv::Mat scores;
  cv::matchTemplate(strip, patch, scores, cv::TM_CCOEFF_NORMED);
  const float* score = scores.ptr<float>(0);
  const int count = scores.cols;  // score[i] is the window centred at column first_column + i
  // In one shared image the template's own position (and its overlap) is not a match.
  auto excluded = [&](int i) { return geometry.sharedImage() && std::abs(first_column + i - at.x) <= 2 * w; };
  int best = -1;
  for (int i = 0; i < count; ++i) {
    if (excluded(i) || !std::isfinite(score[i])) continue;
    if (best < 0 || score[i] > score[best]) best = i;
  }
  if (best < 0) {
    search.why = "nothing to compare within its offset range";
    return search;
  }
  double second = -1;
  for (int i = 0; i < count; ++i) {
    if (excluded(i) || std::abs(i - best) <= 2 || !std::isfinite(score[i])) continue;
    // Only peaks count: a slope next to the best peak is the same peak.
    const bool peak = (i == 0 || score[i] >= score[i - 1]) && (i + 1 == count || score[i] >= score[i + 1]);
    if (peak) second = std::max(second, static_cast<double>(score[i]));
  }
  EndpointMatch match;
  match.role = role;
  match.reference = pixel;
  match.score = score[best];
  match.second_score = second;
  double sub = 0;
  if (best > 0 && best + 1 < count) {
    const double a = score[best - 1], b = score[best], c = score[best + 1];
    const double curvature = a - 2 * b + c;
    if (curvature < 0) sub = std::clamp(0.5 * (a - c) / curvature, -0.5, 0.5);
  }
  // The window sits on the whole pixel; the clicked point's fraction carries over (the offset
  // is locally constant).
  const double other_u = first_column + best + sub + (pixel.x - at.x);
  match.other = {other_u, geometry.otherRow(role, pixel, other_u)};
  search.match = match;
  return search;
}

}  // namespace

Result<EndpointMatch> matchEndpoint(const cv::Mat& reference_grey, const cv::Mat& other_grey, cv::Point2d pixel,
                                    const MatchGeometry& geometry, const EndpointMatchOptions& options) {
  if (Status status = options.validate(); !status) return status;
  if (reference_grey.empty() || other_grey.empty()) return Status::error("an input image is empty");
  if (reference_grey.size() != other_grey.size()) {
    return Status::error(detail::concat("image sizes differ: ", reference_grey.cols, "x", reference_grey.rows, " vs ",
                                        other_grey.cols, "x", other_grey.rows));
  }
  if (reference_grey.channels() != 1 || other_grey.channels() != 1) return Status::error("images must be grey");
  // cv::matchTemplate reads 8-bit or float images directly (only the window and the strip are
  // touched), as long as both have the same depth.
  if (reference_grey.depth() != other_grey.depth() ||
      (reference_grey.depth() != CV_8U && reference_grey.depth() != CV_32F)) {
    return Status::error("images must both be 8-bit or both 32-bit float");
  }
  const int w = options.half_window;
  const cv::Point at(cvRound(pixel.x), cvRound(pixel.y));
  if (at.x - w < 0 || at.y - w < 0 || at.x + w >= reference_grey.cols || at.y + w >= reference_grey.rows) {
    return Status::error(
        detail::concat("(", pixel.x, ", ", pixel.y, ") is within ", w, " px of the image border: no window to match"));
  }
  const cv::Mat& reference = reference_grey;
  const cv::Mat& other = geometry.sharedImage() ? reference_grey : other_grey;
  const std::vector<ViewRole> roles = candidateRoles(geometry, options.reference_role);
  std::optional<EndpointMatch> best;
  std::string why;
  for (ViewRole role : roles) {
    RoleSearch search = searchRole(reference, other, pixel, role, geometry, options);
    if (!search.match) {
      if (why.empty()) why = search.why;
      continue;
    }
    if (!best || search.match->score > best->score) {
      // The other role's best score also competes with this one: keep the larger as "second".
      if (best) search.match->second_score = std::max(search.match->second_score, best->score);
      best = search.match;
    } else {
      best->second_score = std::max(best->second_score, search.match->score);
    }
  }
  if (!best) return Status::error(detail::concat("(", pixel.x, ", ", pixel.y, "): ", why));
  const double min_score = geometry.sharedImage() ? options.min_score_shared_image : options.min_score;
  if (best->score < min_score) {
    return Status::error(detail::concat("(", pixel.x, ", ", pixel.y, ") has no match in the other view: best score ",
                                        best->score, " < ", min_score,
                                        " (put the end point on a feature both views show)"));
  }
  if (best->second_score > options.max_second_ratio * best->score) {
    return Status::error(detail::concat("(", pixel.x, ", ", pixel.y, ") matches ambiguously: two peaks ", best->score,
                                        " and ", best->second_score,
                                        " (a repeated pattern along the row; pick a distinct feature)"));
  }
  if (options.edge_profile) {
    // Both crossings on whole rows (rows differ only with PSVS refraction terms).
    const int reference_row = cvRound(best->reference.y), other_row = cvRound(best->other.y);
    const auto u_reference = refineAlongRow(reference_grey, reference_row, best->reference.x, *options.edge_profile);
    const auto u_other = refineAlongRow(other_grey, other_row, best->other.x, *options.edge_profile);
    if (u_reference && u_other && std::abs(*u_reference - best->reference.x) <= 1.5 &&
        std::abs(*u_other - best->other.x) <= 1.5) {
      best->reference = {*u_reference, static_cast<double>(reference_row)};
      best->other = {*u_other, geometry.otherRow(best->role, best->reference, *u_other)};
      best->edge_refined = true;
    }
  }
  return *best;
}

namespace {

// The points of a drawn shape matched in one view role (the first point's), into a one-polyline
// correspondence; `name(k)` prefixes point k's errors.
Result<SeamCorrespondence> correspondDrawnPoints(const cv::Mat& reference_grey, const cv::Mat& other_grey,
                                                 const std::vector<cv::Point2d>& points,
                                                 const std::function<std::string(size_t)>& name,
                                                 const MatchGeometry& geometry, const EndpointMatchOptions& options) {
  auto first = matchEndpoint(reference_grey, other_grey, points[0], geometry, options);
  if (!first) return Status::error(name(0) + first.message());
  std::vector<EndpointMatch> matches{*first};
  EndpointMatchOptions same_role = options;
  same_role.reference_role = first->role;
  EndpointMatchOptions other_role = options;
  other_role.reference_role = first->role == ViewRole::kLeft ? ViewRole::kRight : ViewRole::kLeft;
  for (size_t k = 1; k < points.size(); ++k) {
    auto match = matchEndpoint(reference_grey, other_grey, points[k], geometry, same_role);
    if (!match) return Status::error(name(k) + match.message());
    if (!options.reference_role && geometry.sharedImage()) {
      // Drawn in the other copy, the point would score better in the other role.
      auto alternative = matchEndpoint(reference_grey, other_grey, points[k], geometry, other_role);
      if (alternative && alternative->score > match->score) {
        return Status::error(
            "the drawn points match from different views of the complex image: draw all of them in the same copy");
      }
    }
    matches.push_back(*match);
  }
  SeamCorrespondence result;
  result.reference_role = first->role;
  std::vector<MatchedPoint> polyline;
  for (const EndpointMatch& match : matches) {
    MatchedPoint point;
    point.reference = match.reference;
    point.other = match.other;
    point.offset = point.measured_offset = match.other.x - match.reference.x;
    point.sigma_offset_px = options.sigma_offset_px;
    point.confidence = match.score;
    polyline.push_back(point);
    result.other_pixels.emplace_back(cvRound(match.other.x), cvRound(match.other.y));
  }
  result.polylines.push_back(std::move(polyline));
  result.seed_count = static_cast<int>(matches.size());
  result.seed_offset = first->other.x - first->reference.x;
  return result;
}

}  // namespace

Result<SeamCorrespondence> correspondDrawnPolyline(const cv::Mat& reference_grey, const cv::Mat& other_grey,
                                                   const std::vector<cv::Point2d>& vertices,
                                                   const MatchGeometry& geometry, const EndpointMatchOptions& options) {
  if (vertices.size() < 2) return Status::error("a drawn line needs at least two points");
  for (size_t k = 1; k < vertices.size(); ++k) {
    if (cv::norm(vertices[k] - vertices[k - 1]) < 1.0) {
      return Status::error(detail::concat("points ", k, " and ", k + 1, " of the drawn line are the same pixel"));
    }
  }
  const bool segment = vertices.size() == 2;
  auto name = [&](size_t k) -> std::string {
    if (segment) return k == 0 ? "start point " : "end point ";
    return detail::concat("point ", k + 1, " ");
  };
  return correspondDrawnPoints(reference_grey, other_grey, vertices, name, geometry, options);
}

Result<SeamCorrespondence> correspondDrawnArc(const cv::Mat& reference_grey, const cv::Mat& other_grey,
                                              cv::Point2d start, cv::Point2d through, cv::Point2d end,
                                              const MatchGeometry& geometry, const EndpointMatchOptions& options) {
  const std::vector<cv::Point2d> points{start, through, end};
  static const char* const kNames[] = {"start point ", "through point ", "end point "};
  for (size_t a = 0; a < 3; ++a) {
    for (size_t b = a + 1; b < 3; ++b) {
      if (cv::norm(points[a] - points[b]) < 1.0) {
        // Start = end would be a full circle, which three points do not define.
        return Status::error(detail::concat("the arc's ", kNames[a], "(", points[a].x, ", ", points[a].y, ") and ",
                                            kNames[b], "(", points[b].x, ", ", points[b].y, ") are the same pixel"));
      }
    }
  }
  auto result = correspondDrawnPoints(
      reference_grey, other_grey, points, [](size_t k) { return std::string(kNames[k]); }, geometry, options);
  if (result) result->shape = SeamCorrespondence::Shape::kArc;
  return result;
}

Result<SeamCorrespondence> correspondDrawnSegment(const cv::Mat& reference_grey, const cv::Mat& other_grey,
                                                  cv::Point2d start, cv::Point2d end, const MatchGeometry& geometry,
                                                  const EndpointMatchOptions& options) {
  if (cv::norm(start - end) < 1.0) return Status::error("the segment's end points are the same pixel");
  return correspondDrawnPolyline(reference_grey, other_grey, {start, end}, geometry, options);
}

}  // namespace seampilot
