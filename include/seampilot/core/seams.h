// Seam picking (seed 000 §3 step 5): on the final binary edge image the operator picks seams by
// a seed click, an area (rectangle or polygon) or draws them (line, polyline, arc); each seam
// gets its own colour; erase removes pixels; every edit can be undone.
//
// Coordinates are pixels of the image the seams were picked on (the left or complex image),
// x right, y down. An edge pixel is a nonzero pixel of a CV_8UC1 edge image. A pixel belongs
// to at most one picked (Origin::Edge) seam: picking skips pixels already taken. Drawn seams
// may cross other seams.
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "seampilot/core/error.h"

namespace seampilot {

// Row-major order (y, then x): the order of Seam::pixels, the scanline order of the
// correspondence.
inline bool rowMajorLess(const cv::Point& a, const cv::Point& b) {
  return a.y != b.y ? a.y < b.y : a.x < b.x;
}

// Sorts `pixels` by rowMajorLess and removes the duplicates.
inline void sortUnique(std::vector<cv::Point>& pixels) {
  std::sort(pixels.begin(), pixels.end(), rowMajorLess);
  pixels.erase(std::unique(pixels.begin(), pixels.end()), pixels.end());
}

// The inline namespace gives this Seam its own mangled name: scene_synth.h declares another
// seampilot::Seam (a synthetic scene's seam), and two classes of one name in different files
// break the one-definition rule silently (the linker merges their std::vector code).
inline namespace picking {

struct Seam {
  // Edge: taken from the edge image (and a seed click's bridges across its gaps), so the other
  // view has a matching edge. Drawn: rasterised
  // from a shape the operator drew; the other view has no edge for it.
  enum class Origin { Edge, Drawn };

  int id = 0;                     // stable; never reused within a SeamSet
  cv::Scalar color;               // BGR, 0..255
  std::vector<cv::Point> pixels;  // sorted by rowMajorLess, unique, never empty
  Origin origin = Origin::Edge;
  // Drawn only: the points the operator gave (line ends, polyline vertices, arc start /
  // [through] / end; arcs by centre: the rasterised start and end pixels), and the pixels in
  // drawing order from the first to the last. Erasing removes pixels from `path` too, so it
  // can have gaps.
  std::vector<cv::Point> vertices;
  std::vector<cv::Point> path;

  [[nodiscard]] bool contains(cv::Point pixel) const;  // binary search
  [[nodiscard]] cv::Rect boundingBox() const;
};

}  // namespace picking

// 8-connected 1 px rasterisations, end points included (free functions for previews).
// Bresenham line from p0 to p1 (cv::LineIterator, 8-connected), in order.
std::vector<cv::Point> rasterizeLine(cv::Point p0, cv::Point p1);
// Segments joined, in order; corner pixels that would make the line 2 px thick are dropped
// (never the first or last point). Throws ContractError when points is empty.
std::vector<cv::Point> rasterizePolyline(const std::vector<cv::Point>& points);
// Circle of `radius` px about `center`, from angle start_deg to end_deg (degrees, measured as
// image angles: 0 = +x, 90 = +y, i.e. clockwise on screen), sweeping through increasing angles
// when end_deg > start_deg and decreasing otherwise; |end - start| >= 360 gives the full
// circle. Throws ContractError when radius <= 0 or an angle is not finite.
std::vector<cv::Point> rasterizeArc(cv::Point2d center, double radius, double start_deg, double end_deg);

// A seed click's seam from `start` (an edge pixel): the 8-connected edge pixels reached from
// it, and across gaps: from a free end (a pixel with one seam neighbour, the seam straight
// for kSeedDirectionPx before it), the nearest free edge pixel ahead (within kSeedBridgePx,
// at most kSeedBridgeConeDeg off the end's direction) is joined by a line, whose pixels join
// the seam, and its edge is followed in turn. Pixels nonzero in `blocked` (CV_8UC1 of the
// edges' size, or empty) are never taken. Sorted by rowMajorLess.
inline constexpr int kSeedBridgePx = 8;
inline constexpr double kSeedBridgeConeDeg = 35.0;
inline constexpr int kSeedDirectionPx = 6;
inline constexpr int kMaxSeedBridges = 200;
std::vector<cv::Point> traceSeedSeam(const cv::Mat& edges, cv::Point start, const cv::Mat& blocked = cv::Mat());

class SeamSet {
 public:
  static constexpr std::size_t kMaxUndoSteps = 200;

  // An immutable state of the set, cheap to copy (shared), for an external undo stack.
  class Snapshot {
   public:
    Snapshot() = default;
    bool operator==(const Snapshot& other) const { return seams_ == other.seams_; }

   private:
    friend class SeamSet;
    explicit Snapshot(std::shared_ptr<const std::vector<Seam>> seams) : seams_(std::move(seams)) {}
    std::shared_ptr<const std::vector<Seam>> seams_;
  };

  // A set without an image size: every add fails until one is given.
  SeamSet();
  explicit SeamSet(cv::Size image_size);

  [[nodiscard]] cv::Size imageSize() const { return image_size_; }
  // In pick order.
  [[nodiscard]] const std::vector<Seam>& seams() const { return *seams_; }
  [[nodiscard]] std::size_t size() const { return seams_->size(); }
  [[nodiscard]] bool empty() const { return seams_->empty(); }
  // nullptr when there is no seam with this id.
  [[nodiscard]] const Seam* find(int id) const;

  // Every add makes one new seam with the next id and the first palette colour no seam uses;
  // `new_id` (optional) receives its id. Edge images must be CV_8UC1 of imageSize().
  //
  // traceSeedSeam from the edge pixel nearest `click` (Euclidean, within `radius` px; ties:
  // the first in row-major order), over pixels no Edge seam has taken. Errors: "no edge pixel within R px
  // of (x, y)", a click outside the image, the nearest edge pixel already in a seam.
  Status addBySeed(const cv::Mat& edges, cv::Point click, int radius, int* new_id = nullptr);
  // The free edge pixels inside the rectangle (which must lie inside the image).
  Status addByArea(const cv::Mat& edges, const cv::Rect& area, int* new_id = nullptr);
  // The free edge pixels inside the polygon or on its outline (cv::fillPoly's rasterisation);
  // at least 3 vertices, all inside the image.
  Status addByPolygon(const cv::Mat& edges, const std::vector<cv::Point>& polygon, int* new_id = nullptr);
  // Drawn shapes (Origin::Drawn), rasterised as the free functions above; every pixel must lie
  // inside the image.
  Status addLine(cv::Point p0, cv::Point p1, int* new_id = nullptr);
  Status addPolyline(const std::vector<cv::Point>& points, int* new_id = nullptr);
  Status addArc(cv::Point2d center, double radius, double start_deg, double end_deg, int* new_id = nullptr);
  // The arc of the circle through three points, from p0 through p1 to p2 (end points exact).
  Status addArcThrough(cv::Point p0, cv::Point p1, cv::Point p2, int* new_id = nullptr);

  // Remove pixels from every seam: inside a rectangle (clipped to the image), or within
  // `radius` px of a brush stroke (the segments between consecutive points). A seam left empty
  // is removed. Erasing nothing is ok and records no undo step.
  Status erase(const cv::Rect& area);
  Status erase(const std::vector<cv::Point>& stroke, int radius);
  Status remove(int id);
  Status recolor(int id, const cv::Scalar& color);
  Status clear();

  // Built-in history of every edit above (at most kMaxUndoSteps).
  [[nodiscard]] bool canUndo() const { return !undo_.empty(); }
  [[nodiscard]] bool canRedo() const { return !redo_.empty(); }
  Status undo();
  Status redo();
  void clearHistory();

  // For an external undo stack (QUndoStack): snapshot() before and after an edit, restore()
  // either. restore() leaves the built-in history alone and never reuses ids.
  [[nodiscard]] Snapshot snapshot() const { return Snapshot(seams_); }
  void restore(const Snapshot& snapshot);

  // CV_8UC1 of imageSize(), 255 on the seam's pixels. Throws ContractError for an unknown id.
  [[nodiscard]] cv::Mat seamMask(int id) const;
  // CV_32SC1: the seam id on its pixels, 0 elsewhere; where drawn seams cross, the later seam.
  // Pixels outside `size` are left out.
  [[nodiscard]] cv::Mat labelImage(cv::Size size) const;
  [[nodiscard]] cv::Mat labelImage() const { return labelImage(image_size_); }

  // The default colours (BGR), well apart from each other and from black, white and grey.
  static const std::vector<cv::Scalar>& palette();

 private:
  using State = std::shared_ptr<const std::vector<Seam>>;
  Status checkEdges(const cv::Mat& edges) const;
  Status checkInside(cv::Point pixel, const char* what) const;
  cv::Mat takenMask() const;  // 255 on the pixels of Edge seams
  Status addSeam(std::vector<cv::Point> pixels, Seam::Origin origin, std::vector<cv::Point> vertices,
                 std::vector<cv::Point> path, int* new_id);
  Status addDrawn(std::vector<cv::Point> path, std::vector<cv::Point> vertices, int* new_id);
  Status eraseMask(const cv::Mat& mask);
  void commit(std::vector<Seam> seams);

  cv::Size image_size_;
  State seams_;
  std::vector<State> undo_;
  std::vector<State> redo_;
  int next_id_ = 1;
};

// The background (grey, BGR, BGRA or 16-bit; empty: black) as BGR with every seam's pixels in
// its colour, later seams on top. Throws ContractError when the sizes differ.
cv::Mat renderOverlay(const cv::Mat& background, const SeamSet& seams);

}  // namespace seampilot
