// Ordering a seam's pixels into polylines (seed 000 §2.3.1, steps 1-2): find the end
// points and cross points, then walk the pixels between them.
//
// The seam is first reduced to a 1-pixel skeleton (Zhang-Suen, only when it is thicker).
// End points and junctions are found by the crossing number of the 8-neighbourhood
// (CN = 1 end, CN >= 3 junction), which, unlike a neighbour count, is not fooled by the
// L-shaped steps of 8-connected skeletons. Adjacent junction pixels merge into one node.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

namespace seampilot {

struct SeamGraphNode {
  cv::Point2d position;  // centroid of the node's pixels
  std::vector<cv::Point> pixels;
  bool is_end = false;  // false: a junction (cross point)
};

struct SeamBranch {
  int from_node = -1;  // -1 for a closed loop without nodes
  int to_node = -1;
  std::vector<cv::Point> pixels;  // ordered, from from_node to to_node, node pixels included
};

struct SeamGraph {
  std::vector<SeamGraphNode> nodes;
  std::vector<SeamBranch> branches;
};

// Builds the graph of a seam given as a pixel set (any order, duplicates allowed).
SeamGraph buildSeamGraph(const std::vector<cv::Point>& pixels);

// One continuous stretch of the path, pixels in travel order.
struct OrderedPolyline {
  std::vector<cv::Point> pixels;
  bool closed = false;  // a loop: the last pixel neighbours the first
};

struct SeamOrderOptions {
  // Where the path starts: the end point (or, for a loop, the pixel) nearest to it.
  // Default: the end point with the smallest column, then row (leftmost).
  std::optional<cv::Point2d> start_hint;
};

// Orders the seam into polylines: from the start end point, follow branches, at each
// junction continuing along the straightest unvisited branch; when stuck, start a new
// polyline at the node nearest to the current end that still has unvisited branches.
// Every branch is traversed exactly once; the result is deterministic.
std::vector<OrderedPolyline> orderSeam(const std::vector<cv::Point>& pixels, const SeamOrderOptions& options = {});

}  // namespace seampilot
