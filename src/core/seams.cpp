#include "seampilot/core/seams.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <optional>

namespace seampilot {
namespace {

std::string pointText(cv::Point p) {
  return detail::concat("(", p.x, ", ", p.y, ")");
}
std::string sizeText(cv::Size s) {
  return detail::concat(s.width, "x", s.height);
}
std::string rectText(const cv::Rect& r) {
  return detail::concat("(", r.x, ", ", r.y, ", ", r.width, " x ", r.height, ")");
}

int chebyshev(cv::Point a, cv::Point b) {
  return std::max(std::abs(a.x - b.x), std::abs(a.y - b.y));
}

// Appends `p` to an 8-connected path, dropping the previous pixel when it only made an L
// corner (its predecessor already touches `p`): keeps the path 1 px thick. The first pixel is
// never dropped; a pixel the path returns to (p equal to the one before last) is kept.
void appendThin(std::vector<cv::Point>& path, cv::Point p) {
  if (!path.empty() && path.back() == p) return;
  if (path.size() >= 2 && path[path.size() - 2] != p && chebyshev(path[path.size() - 2], p) == 1) path.pop_back();
  path.push_back(p);
}

cv::Point roundPoint(double x, double y) {
  return {static_cast<int>(std::floor(x + 0.5)), static_cast<int>(std::floor(y + 0.5))};
}

// Samples every <= 0.25 px along the arc, rounded to pixels (consecutive ones touch).
std::vector<cv::Point> arcSamples(cv::Point2d center, double radius, double start_rad, double sweep_rad) {
  const auto steps = static_cast<int>(std::ceil(std::abs(sweep_rad) * radius / 0.25));
  std::vector<cv::Point> samples;
  samples.reserve(static_cast<std::size_t>(steps) + 1);
  for (int i = 0; i <= std::max(steps, 1); ++i) {
    const double angle = start_rad + sweep_rad * i / std::max(steps, 1);
    samples.push_back(roundPoint(center.x + radius * std::cos(angle), center.y + radius * std::sin(angle)));
  }
  return samples;
}

// Joins samples (touching or equal neighbours, or any points) into a thin 8-connected path.
std::vector<cv::Point> joinThin(const std::vector<cv::Point>& samples) {
  std::vector<cv::Point> path;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (i == 0) {
      appendThin(path, samples[0]);
      continue;
    }
    const std::vector<cv::Point> segment = rasterizeLine(samples[i - 1], samples[i]);
    for (std::size_t k = 1; k < segment.size(); ++k) appendThin(path, segment[k]);
  }
  return path;
}

// Square distance from `p` to the segment a-b.
double squaredDistanceToSegment(cv::Point2d p, cv::Point2d a, cv::Point2d b) {
  const cv::Point2d ab = b - a;
  const double length_squared = ab.dot(ab);
  double t = length_squared > 0 ? (p - a).dot(ab) / length_squared : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  const cv::Point2d d = p - (a + t * ab);
  return d.dot(d);
}

// A per-thread image-sized work mask (reused: a fresh one costs page faults).
cv::Mat& workMask(cv::Size size) {
  thread_local cv::Mat mask;
  mask.create(size, CV_8UC1);
  mask.setTo(0);
  return mask;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

bool Seam::contains(cv::Point pixel) const {
  return std::binary_search(pixels.begin(), pixels.end(), pixel, rowMajorLess);
}

cv::Rect Seam::boundingBox() const {
  if (pixels.empty()) return {};
  int min_x = pixels.front().x;
  int max_x = min_x;
  for (const cv::Point& p : pixels) {
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
  }
  return {min_x, pixels.front().y, max_x - min_x + 1, pixels.back().y - pixels.front().y + 1};
}

// Shapes are rasterised in one canonical direction and reversed when drawn the other way, so
// that drawing A -> B and B -> A gives the same pixels.
std::vector<cv::Point> rasterizeLine(cv::Point p0, cv::Point p1) {
  const bool reversed = rowMajorLess(p1, p0);
  cv::LineIterator it(reversed ? p1 : p0, reversed ? p0 : p1, 8);
  std::vector<cv::Point> pixels;
  pixels.reserve(static_cast<std::size_t>(it.count));
  for (int i = 0; i < it.count; ++i, ++it) pixels.push_back(it.pos());
  if (reversed) std::reverse(pixels.begin(), pixels.end());
  return pixels;
}

std::vector<cv::Point> rasterizePolyline(const std::vector<cv::Point>& points) {
  SP_CHECK(!points.empty(), "a polyline needs at least one point");
  if (!rowMajorLess(points.back(), points.front())) return joinThin(points);
  std::vector<cv::Point> path = joinThin(std::vector<cv::Point>(points.rbegin(), points.rend()));
  std::reverse(path.begin(), path.end());
  return path;
}

std::vector<cv::Point> rasterizeArc(cv::Point2d center, double radius, double start_deg, double end_deg) {
  SP_CHECK(radius > 0 && std::isfinite(radius), "radius ", radius);
  SP_CHECK(std::isfinite(start_deg) && std::isfinite(end_deg) && std::isfinite(center.x) && std::isfinite(center.y));
  const double sweep_deg = std::clamp(end_deg - start_deg, -360.0, 360.0);
  constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;
  if (sweep_deg >= 0)
    return joinThin(arcSamples(center, radius, start_deg * kRadiansPerDegree, sweep_deg * kRadiansPerDegree));
  std::vector<cv::Point> path =
      joinThin(arcSamples(center, radius, (start_deg + sweep_deg) * kRadiansPerDegree, -sweep_deg * kRadiansPerDegree));
  std::reverse(path.begin(), path.end());
  return path;
}

// ---------------------------------------------------------------------------------------------

const std::vector<cv::Scalar>& SeamSet::palette() {
  // Sasha Trubetskoy's distinct colours (RGB hex in the comments), as BGR.
  static const std::vector<cv::Scalar> colours = {
      {75, 25, 230},    // e6194b red
      {75, 180, 60},    // 3cb44b green
      {216, 99, 67},    // 4363d8 blue
      {49, 130, 245},   // f58231 orange
      {180, 30, 145},   // 911eb4 purple
      {244, 212, 66},   // 42d4f4 cyan
      {230, 50, 240},   // f032e6 magenta
      {25, 225, 255},   // ffe119 yellow
      {69, 239, 191},   // bfef45 lime
      {212, 190, 250},  // fabed4 pink
      {144, 153, 70},   // 469990 teal
      {36, 99, 154},    // 9a6324 brown
  };
  return colours;
}

SeamSet::SeamSet() : seams_(std::make_shared<const std::vector<Seam>>()) {}
SeamSet::SeamSet(cv::Size image_size) : SeamSet() {
  image_size_ = image_size;
}

const Seam* SeamSet::find(int id) const {
  for (const Seam& seam : *seams_) {
    if (seam.id == id) return &seam;
  }
  return nullptr;
}

Status SeamSet::checkEdges(const cv::Mat& edges) const {
  if (image_size_.empty()) return Status::error("the seam set has no image size");
  if (edges.empty()) return Status::error("the edge image is empty");
  if (edges.type() != CV_8UC1) {
    return Status::error(detail::concat("the edge image must be 8-bit with one channel (it has ", edges.channels(),
                                        edges.depth() == CV_8U ? " 8-bit channels)" : " channels of another depth)"));
  }
  if (edges.size() != image_size_) {
    return Status::error("the edge image is " + sizeText(edges.size()) + " but the seams are on a " +
                         sizeText(image_size_) + " image");
  }
  return Status::ok();
}

Status SeamSet::checkInside(cv::Point pixel, const char* what) const {
  if (image_size_.empty()) return Status::error("the seam set has no image size");
  if (!cv::Rect(cv::Point(), image_size_).contains(pixel)) {
    return Status::error(std::string(what) + " " + pointText(pixel) + " is outside the " + sizeText(image_size_) +
                         " image");
  }
  return Status::ok();
}

cv::Mat SeamSet::takenMask() const {
  cv::Mat& mask = workMask(image_size_);
  for (const Seam& seam : *seams_) {
    if (seam.origin != Seam::Origin::Edge) continue;
    for (const cv::Point& p : seam.pixels) mask.at<std::uint8_t>(p) = 255;
  }
  return mask;
}

void SeamSet::commit(std::vector<Seam> seams) {
  undo_.push_back(seams_);
  if (undo_.size() > kMaxUndoSteps) undo_.erase(undo_.begin());
  redo_.clear();
  seams_ = std::make_shared<const std::vector<Seam>>(std::move(seams));
}

Status SeamSet::addSeam(std::vector<cv::Point> pixels, Seam::Origin origin, std::vector<cv::Point> vertices,
                        std::vector<cv::Point> path, int* new_id) {
  SP_CHECK(!pixels.empty());
  Seam seam;
  seam.id = next_id_++;
  seam.origin = origin;
  seam.pixels = std::move(pixels);
  seam.vertices = std::move(vertices);
  seam.path = std::move(path);
  const std::vector<cv::Scalar>& colours = palette();
  seam.color = colours[static_cast<std::size_t>(seam.id - 1) % colours.size()];
  for (const cv::Scalar& colour : colours) {
    if (std::none_of(seams_->begin(), seams_->end(), [&](const Seam& s) { return s.color == colour; })) {
      seam.color = colour;
      break;
    }
  }
  std::vector<Seam> seams = *seams_;
  seams.push_back(std::move(seam));
  if (new_id != nullptr) *new_id = seams.back().id;
  commit(std::move(seams));
  return Status::ok();
}

namespace {

// The 8-connected free edge pixels reachable from the pixels already in `pixels` (from index
// `from` on), appended to it; `in_seam` and `blocked` are updated.
void floodFill(const cv::Mat& edges, std::vector<cv::Point>& pixels, std::size_t from, cv::Mat& blocked,
               cv::Mat& in_seam) {
  for (std::size_t next = from; next < pixels.size(); ++next) {
    const cv::Point p = pixels[next];
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = p.y + dy;
      if (y < 0 || y >= edges.rows) continue;
      const std::uint8_t* edge_row = edges.ptr<std::uint8_t>(y);
      std::uint8_t* blocked_row = blocked.ptr<std::uint8_t>(y);
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = p.x + dx;
        if (x < 0 || x >= edges.cols || edge_row[x] == 0 || blocked_row[x] != 0) continue;
        blocked_row[x] = 1;
        in_seam.at<std::uint8_t>(y, x) = 1;
        pixels.emplace_back(x, y);
      }
    }
  }
}

bool inImage(const cv::Mat& image, cv::Point p) {
  return p.x >= 0 && p.y >= 0 && p.x < image.cols && p.y < image.rows;
}

// A free end: a seam pixel whose seam neighbours all touch each other (one neighbour, or two
// of a staircase step).
bool isFreeEnd(const cv::Mat& in_seam, cv::Point p) {
  std::array<cv::Point, 8> neighbours;
  int count = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const cv::Point q(p.x + dx, p.y + dy);
      if ((dx != 0 || dy != 0) && inImage(in_seam, q) && in_seam.at<std::uint8_t>(q) != 0) neighbours[count++] = q;
    }
  }
  if (count == 0) return false;
  for (int i = 0; i < count; ++i)
    for (int j = i + 1; j < count; ++j)
      if (chebyshev(neighbours[i], neighbours[j]) > 1) return false;
  return true;
}

// The outward direction at a free end: from the seam's pixels kSeedDirectionPx steps back
// along it (8-connected steps) to the end. Nothing when the seam is shorter than that or
// branches (the pixels that far back spread over more than 2 px).
std::optional<cv::Point2d> endDirection(const cv::Mat& in_seam, cv::Point end) {
  std::vector<cv::Point> frontier{end}, visited{end};
  for (int step = 0; step < kSeedDirectionPx; ++step) {
    std::vector<cv::Point> next;
    for (const cv::Point p : frontier) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const cv::Point q(p.x + dx, p.y + dy);
          if (!inImage(in_seam, q) || in_seam.at<std::uint8_t>(q) == 0) continue;
          if (std::find(visited.begin(), visited.end(), q) != visited.end()) continue;
          visited.push_back(q);
          next.push_back(q);
        }
      }
    }
    if (next.empty()) return std::nullopt;
    frontier = std::move(next);
  }
  cv::Point2d back(0, 0);
  for (const cv::Point p : frontier) {
    for (const cv::Point q : frontier)
      if (chebyshev(p, q) > 2) return std::nullopt;
    back += cv::Point2d(p);
  }
  back /= static_cast<double>(frontier.size());
  const cv::Point2d direction = cv::Point2d(end) - back;
  return direction / std::hypot(direction.x, direction.y);
}

}  // namespace

std::vector<cv::Point> traceSeedSeam(const cv::Mat& edges, cv::Point start, const cv::Mat& blocked_pixels) {
  SP_CHECK(edges.type() == CV_8UC1);
  SP_CHECK(cv::Rect(cv::Point(), edges.size()).contains(start) && edges.at<std::uint8_t>(start) != 0);
  SP_CHECK(blocked_pixels.empty() || (blocked_pixels.size() == edges.size() && blocked_pixels.type() == CV_8UC1));
  // `blocked` marks taken and visited pixels, `in_seam` the seam's pixels (bridges included).
  cv::Mat blocked = blocked_pixels.empty() ? cv::Mat::zeros(edges.size(), CV_8UC1) : blocked_pixels.clone();
  cv::Mat in_seam = cv::Mat::zeros(edges.size(), CV_8UC1);
  std::vector<cv::Point> pixels{start};
  blocked.at<std::uint8_t>(start) = 1;
  in_seam.at<std::uint8_t>(start) = 1;
  floodFill(edges, pixels, 0, blocked, in_seam);

  // Bridges: from each free end, the nearest free edge pixel ahead. Canny breaks a step seam
  // where the texture weakens it or at a sharp corner, and the operator means the whole seam.
  const double min_cosine = std::cos(kSeedBridgeConeDeg * std::numbers::pi / 180.0);
  // One pass over the growing list: a bridge's pixels and the piece it reaches are appended,
  // so their ends come up later in the same pass (a pixel that is not a free end never
  // becomes one as the seam grows).
  int bridges = 0;
  for (std::size_t i = 0; i < pixels.size() && bridges < kMaxSeedBridges; ++i) {
    const cv::Point end = pixels[i];
    if (!isFreeEnd(in_seam, end)) continue;
    const auto direction = endDirection(in_seam, end);
    if (!direction) continue;
    cv::Point target(-1, -1);
    int best = kSeedBridgePx * kSeedBridgePx + 1;
    for (int y = std::max(0, end.y - kSeedBridgePx); y <= std::min(edges.rows - 1, end.y + kSeedBridgePx); ++y) {
      for (int x = std::max(0, end.x - kSeedBridgePx); x <= std::min(edges.cols - 1, end.x + kSeedBridgePx); ++x) {
        if (edges.at<std::uint8_t>(y, x) == 0 || blocked.at<std::uint8_t>(y, x) != 0) continue;
        const int dx = x - end.x, dy = y - end.y, d2 = dx * dx + dy * dy;
        // Two pixels apart is a gap, not a bridge (a touching pixel is already in the seam).
        if (d2 >= best || d2 <= 2) continue;
        if (dx * direction->x + dy * direction->y < min_cosine * std::sqrt(static_cast<double>(d2))) continue;
        best = d2;
        target = {x, y};
      }
    }
    if (target.x < 0) continue;
    // The bridge's pixels (not edge pixels) join the seam, so it stays one 8-connected
    // curve; a bridge through a taken pixel is not built.
    const std::vector<cv::Point> bridge = rasterizeLine(end, target);
    if (std::any_of(bridge.begin() + 1, bridge.end() - 1, [&](cv::Point q) {
          return blocked.at<std::uint8_t>(q) != 0 && in_seam.at<std::uint8_t>(q) == 0;
        })) {
      continue;
    }
    const std::size_t from = pixels.size();
    for (auto q = bridge.begin() + 1; q != bridge.end(); ++q) {
      if (in_seam.at<std::uint8_t>(*q) != 0) continue;
      blocked.at<std::uint8_t>(*q) = 1;
      in_seam.at<std::uint8_t>(*q) = 1;
      pixels.push_back(*q);
    }
    floodFill(edges, pixels, from, blocked, in_seam);
    ++bridges;
  }
  sortUnique(pixels);
  return pixels;
}

Status SeamSet::addBySeed(const cv::Mat& edges, cv::Point click, int radius, int* new_id) {
  if (Status status = checkEdges(edges); !status) return status;
  if (Status status = checkInside(click, "click"); !status) return status;
  if (radius < 0) return Status::error(detail::concat("the seed radius must be >= 0 px (got ", radius, ")"));

  // Nearest edge pixel within the radius; ties go to the first in row-major order.
  const cv::Rect window =
      cv::Rect(click.x - radius, click.y - radius, 2 * radius + 1, 2 * radius + 1) & cv::Rect(cv::Point(), image_size_);
  const long long radius_squared = static_cast<long long>(radius) * radius;
  long long best = radius_squared + 1;
  cv::Point start(-1, -1);
  for (int y = window.y; y < window.y + window.height; ++y) {
    const std::uint8_t* row = edges.ptr<std::uint8_t>(y);
    for (int x = window.x; x < window.x + window.width; ++x) {
      if (row[x] == 0) continue;
      const long long d =
          static_cast<long long>(x - click.x) * (x - click.x) + static_cast<long long>(y - click.y) * (y - click.y);
      if (d < best) {
        best = d;
        start = {x, y};
      }
    }
  }
  if (start.x < 0) return Status::error(detail::concat("no edge pixel within ", radius, " px of ", pointText(click)));
  for (const Seam& seam : *seams_) {
    if (seam.origin == Seam::Origin::Edge && seam.contains(start)) {
      return Status::error(
          detail::concat("the edge pixel ", pointText(start), " nearest the click already belongs to seam ", seam.id));
    }
  }

  std::vector<cv::Point> pixels = traceSeedSeam(edges, start, takenMask());
  return addSeam(std::move(pixels), Seam::Origin::Edge, {}, {}, new_id);
}

Status SeamSet::addByArea(const cv::Mat& edges, const cv::Rect& area, int* new_id) {
  if (Status status = checkEdges(edges); !status) return status;
  if (area.width <= 0 || area.height <= 0) return Status::error("the rectangle " + rectText(area) + " is empty");
  if ((area & cv::Rect(cv::Point(), image_size_)) != area) {
    return Status::error("the rectangle " + rectText(area) + " is not inside the " + sizeText(image_size_) + " image");
  }
  const cv::Mat taken = takenMask();
  std::vector<cv::Point> pixels;
  bool any_edge = false;
  for (int y = area.y; y < area.y + area.height; ++y) {
    const std::uint8_t* edge_row = edges.ptr<std::uint8_t>(y);
    const std::uint8_t* taken_row = taken.ptr<std::uint8_t>(y);
    for (int x = area.x; x < area.x + area.width; ++x) {
      if (edge_row[x] == 0) continue;
      any_edge = true;
      if (taken_row[x] == 0) pixels.emplace_back(x, y);
    }
  }
  if (pixels.empty()) {
    return Status::error(any_edge ? "every edge pixel in the rectangle " + rectText(area) + " already belongs to a seam"
                                  : "no edge pixel in the rectangle " + rectText(area));
  }
  return addSeam(std::move(pixels), Seam::Origin::Edge, {}, {}, new_id);
}

Status SeamSet::addByPolygon(const cv::Mat& edges, const std::vector<cv::Point>& polygon, int* new_id) {
  if (Status status = checkEdges(edges); !status) return status;
  if (polygon.size() < 3) {
    return Status::error(detail::concat("a polygon needs at least 3 vertices (got ", polygon.size(), ")"));
  }
  for (const cv::Point& vertex : polygon) {
    if (Status status = checkInside(vertex, "polygon vertex"); !status) return status;
  }
  const cv::Rect box = cv::boundingRect(polygon);
  cv::Mat inside = cv::Mat::zeros(box.size(), CV_8UC1);
  std::vector<cv::Point> local;
  local.reserve(polygon.size());
  for (const cv::Point& vertex : polygon) local.push_back(vertex - box.tl());
  cv::fillPoly(inside, std::vector<std::vector<cv::Point>>{local}, cv::Scalar(255), cv::LINE_8);
  const cv::Mat taken = takenMask();
  std::vector<cv::Point> pixels;
  bool any_edge = false;
  for (int y = 0; y < box.height; ++y) {
    const std::uint8_t* inside_row = inside.ptr<std::uint8_t>(y);
    const std::uint8_t* edge_row = edges.ptr<std::uint8_t>(y + box.y);
    const std::uint8_t* taken_row = taken.ptr<std::uint8_t>(y + box.y);
    for (int x = 0; x < box.width; ++x) {
      if (inside_row[x] == 0 || edge_row[x + box.x] == 0) continue;
      any_edge = true;
      if (taken_row[x + box.x] == 0) pixels.emplace_back(x + box.x, y + box.y);
    }
  }
  if (pixels.empty()) {
    return Status::error(any_edge ? std::string("every edge pixel in the polygon already belongs to a seam")
                                  : std::string("no edge pixel in the polygon"));
  }
  return addSeam(std::move(pixels), Seam::Origin::Edge, {}, {}, new_id);
}

Status SeamSet::addDrawn(std::vector<cv::Point> path, std::vector<cv::Point> vertices, int* new_id) {
  for (const cv::Point& p : path) {
    if (!cv::Rect(cv::Point(), image_size_).contains(p)) {
      return Status::error("the shape leaves the " + sizeText(image_size_) + " image at " + pointText(p));
    }
  }
  std::vector<cv::Point> pixels = path;
  sortUnique(pixels);
  return addSeam(std::move(pixels), Seam::Origin::Drawn, std::move(vertices), std::move(path), new_id);
}

Status SeamSet::addLine(cv::Point p0, cv::Point p1, int* new_id) {
  if (Status status = checkInside(p0, "line end"); !status) return status;
  if (Status status = checkInside(p1, "line end"); !status) return status;
  return addDrawn(rasterizeLine(p0, p1), {p0, p1}, new_id);
}

Status SeamSet::addPolyline(const std::vector<cv::Point>& points, int* new_id) {
  if (points.size() < 2) {
    return Status::error(detail::concat("a polyline needs at least 2 points (got ", points.size(), ")"));
  }
  for (const cv::Point& p : points) {
    if (Status status = checkInside(p, "polyline point"); !status) return status;
  }
  return addDrawn(rasterizePolyline(points), points, new_id);
}

Status SeamSet::addArc(cv::Point2d center, double radius, double start_deg, double end_deg, int* new_id) {
  if (image_size_.empty()) return Status::error("the seam set has no image size");
  if (!(radius > 0) || !std::isfinite(radius)) {
    return Status::error(detail::concat("the arc radius must be > 0 px (got ", radius, ")"));
  }
  if (!std::isfinite(start_deg) || !std::isfinite(end_deg) || !std::isfinite(center.x) || !std::isfinite(center.y)) {
    return Status::error("the arc's centre and angles must be finite numbers");
  }
  std::vector<cv::Point> path = rasterizeArc(center, radius, start_deg, end_deg);
  std::vector<cv::Point> vertices{path.front(), path.back()};
  return addDrawn(std::move(path), std::move(vertices), new_id);
}

Status SeamSet::addArcThrough(cv::Point p0, cv::Point p1, cv::Point p2, int* new_id) {
  for (const cv::Point& p : {p0, p1, p2}) {
    if (Status status = checkInside(p, "arc point"); !status) return status;
  }
  // Circumcentre of the three points.
  const double ax = p0.x, ay = p0.y, bx = p1.x, by = p1.y, cx = p2.x, cy = p2.y;
  const double d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by));
  if (std::abs(d) < 1e-9) {
    return Status::error("the arc points " + pointText(p0) + ", " + pointText(p1) + ", " + pointText(p2) +
                         " are collinear or not distinct");
  }
  const double a2 = ax * ax + ay * ay, b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
  const cv::Point2d center((a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d,
                           (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d);
  const double radius = std::hypot(ax - center.x, ay - center.y);
  auto angle = [&](cv::Point p) { return std::atan2(p.y - center.y, p.x - center.x); };
  auto positive = [](double a) {
    return std::fmod(std::fmod(a, 2 * std::numbers::pi) + 2 * std::numbers::pi, 2 * std::numbers::pi);
  };
  const double start = angle(p0);
  const double to_end = positive(angle(p2) - start);
  const double to_through = positive(angle(p1) - start);
  const double sweep = to_through < to_end ? to_end : to_end - 2 * std::numbers::pi;  // the way that passes p1
  // Increasing angles (canonical), exact end points whatever the rounding.
  const bool reversed = sweep < 0;
  std::vector<cv::Point> samples = arcSamples(center, radius, reversed ? start + sweep : start, std::abs(sweep));
  samples.front() = reversed ? p2 : p0;
  samples.back() = reversed ? p0 : p2;
  std::vector<cv::Point> path = joinThin(samples);
  if (reversed) std::reverse(path.begin(), path.end());
  return addDrawn(std::move(path), {p0, p1, p2}, new_id);
}

Status SeamSet::eraseMask(const cv::Mat& mask) {
  std::vector<Seam> seams;
  seams.reserve(seams_->size());
  bool changed = false;
  auto erased = [&](const cv::Point& p) { return mask.at<std::uint8_t>(p) != 0; };
  for (const Seam& seam : *seams_) {
    if (std::none_of(seam.pixels.begin(), seam.pixels.end(), erased)) {
      seams.push_back(seam);
      continue;
    }
    changed = true;
    Seam kept = seam;
    std::erase_if(kept.pixels, erased);
    std::erase_if(kept.path, erased);
    if (!kept.pixels.empty()) seams.push_back(std::move(kept));
  }
  if (changed) commit(std::move(seams));
  return Status::ok();
}

Status SeamSet::erase(const cv::Rect& area) {
  if (image_size_.empty()) return Status::error("the seam set has no image size");
  const cv::Rect clipped = area & cv::Rect(cv::Point(), image_size_);
  cv::Mat& mask = workMask(image_size_);
  if (clipped.area() > 0) mask(clipped).setTo(255);
  return eraseMask(mask);
}

Status SeamSet::erase(const std::vector<cv::Point>& stroke, int radius) {
  if (image_size_.empty()) return Status::error("the seam set has no image size");
  if (stroke.empty()) return Status::error("the brush stroke has no points");
  if (radius < 0) return Status::error(detail::concat("the brush radius must be >= 0 px (got ", radius, ")"));
  cv::Mat& mask = workMask(image_size_);
  const cv::Rect image(cv::Point(), image_size_);
  const double radius_squared = static_cast<double>(radius) * radius;
  // One segment per pair of consecutive points; a single point is a dab.
  for (std::size_t i = 0; i + 1 < std::max<std::size_t>(stroke.size(), 2); ++i) {
    const cv::Point a = stroke[i];
    const cv::Point b = stroke[std::min(i + 1, stroke.size() - 1)];
    const cv::Rect box = cv::Rect(cv::Point(std::min(a.x, b.x) - radius, std::min(a.y, b.y) - radius),
                                  cv::Point(std::max(a.x, b.x) + radius + 1, std::max(a.y, b.y) + radius + 1)) &
                         image;
    for (int y = box.y; y < box.y + box.height; ++y) {
      std::uint8_t* row = mask.ptr<std::uint8_t>(y);
      for (int x = box.x; x < box.x + box.width; ++x) {
        if (squaredDistanceToSegment(cv::Point2d(x, y), a, b) <= radius_squared) row[x] = 255;
      }
    }
  }
  return eraseMask(mask);
}

Status SeamSet::remove(int id) {
  if (find(id) == nullptr) return Status::error(detail::concat("no seam with id ", id));
  std::vector<Seam> seams = *seams_;
  std::erase_if(seams, [&](const Seam& s) { return s.id == id; });
  commit(std::move(seams));
  return Status::ok();
}

Status SeamSet::recolor(int id, const cv::Scalar& color) {
  const Seam* seam = find(id);
  if (seam == nullptr) return Status::error(detail::concat("no seam with id ", id));
  for (int c = 0; c < 3; ++c) {
    if (!(color[c] >= 0 && color[c] <= 255)) {
      return Status::error(
          detail::concat("colour (", color[0], ", ", color[1], ", ", color[2], ") must have B, G, R in 0..255"));
    }
  }
  const cv::Scalar bgr(color[0], color[1], color[2]);
  if (seam->color == bgr) return Status::ok();
  std::vector<Seam> seams = *seams_;
  for (Seam& s : seams) {
    if (s.id == id) s.color = bgr;
  }
  commit(std::move(seams));
  return Status::ok();
}

Status SeamSet::clear() {
  if (!seams_->empty()) commit({});
  return Status::ok();
}

Status SeamSet::undo() {
  if (undo_.empty()) return Status::error("nothing to undo");
  redo_.push_back(seams_);
  seams_ = undo_.back();
  undo_.pop_back();
  return Status::ok();
}

Status SeamSet::redo() {
  if (redo_.empty()) return Status::error("nothing to redo");
  undo_.push_back(seams_);
  seams_ = redo_.back();
  redo_.pop_back();
  return Status::ok();
}

void SeamSet::clearHistory() {
  undo_.clear();
  redo_.clear();
}

void SeamSet::restore(const Snapshot& snapshot) {
  seams_ = snapshot.seams_ ? snapshot.seams_ : std::make_shared<const std::vector<Seam>>();
  for (const Seam& seam : *seams_) next_id_ = std::max(next_id_, seam.id + 1);
}

cv::Mat SeamSet::seamMask(int id) const {
  const Seam* seam = find(id);
  SP_CHECK(seam != nullptr, "no seam with id ", id);
  cv::Mat mask = cv::Mat::zeros(image_size_, CV_8UC1);
  for (const cv::Point& p : seam->pixels) mask.at<std::uint8_t>(p) = 255;
  return mask;
}

cv::Mat SeamSet::labelImage(cv::Size size) const {
  cv::Mat labels = cv::Mat::zeros(size, CV_32SC1);
  const cv::Rect inside(cv::Point(), size);
  for (const Seam& seam : *seams_) {
    for (const cv::Point& p : seam.pixels) {
      if (inside.contains(p)) labels.at<std::int32_t>(p) = seam.id;
    }
  }
  return labels;
}

cv::Mat renderOverlay(const cv::Mat& background, const SeamSet& seams) {
  SP_CHECK(background.empty() || background.size() == seams.imageSize(), "background ", background.cols, "x",
           background.rows, " vs seams ", seams.imageSize().width, "x", seams.imageSize().height);
  cv::Mat overlay;
  if (background.empty()) {
    overlay = cv::Mat::zeros(seams.imageSize(), CV_8UC3);
  } else {
    cv::Mat eight_bit = background;
    if (background.depth() == CV_16U) background.convertTo(eight_bit, CV_8U, 1.0 / 256.0);
    SP_CHECK(eight_bit.depth() == CV_8U, "background depth ", background.depth());
    switch (eight_bit.channels()) {
      case 1:
        cv::cvtColor(eight_bit, overlay, cv::COLOR_GRAY2BGR);
        break;
      case 3:
        overlay = eight_bit.clone();
        break;
      case 4:
        cv::cvtColor(eight_bit, overlay, cv::COLOR_BGRA2BGR);
        break;
      default:
        SP_CHECK(false, "background with ", eight_bit.channels(), " channels");
    }
  }
  for (const Seam& seam : seams.seams()) {
    const cv::Vec3b colour(cv::saturate_cast<uchar>(seam.color[0]), cv::saturate_cast<uchar>(seam.color[1]),
                           cv::saturate_cast<uchar>(seam.color[2]));
    for (const cv::Point& p : seam.pixels) overlay.at<cv::Vec3b>(p) = colour;
  }
  return overlay;
}

}  // namespace seampilot
