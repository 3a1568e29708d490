#include "seampilot/core/seam_graph.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "seampilot/core/pipeline.h"
#include "sparse_rows.h"

namespace seampilot {
namespace {

// Ring order N, NE, E, SE, S, SW, W, NW.
constexpr int kRingDx[8] = {0, 1, 1, 1, 0, -1, -1, -1};
constexpr int kRingDy[8] = {-1, -1, 0, 1, 1, 1, 0, -1};
constexpr int kMinSpurLength = 10;  // end branches shorter than this are skeleton or texture noise

struct Raster {
  cv::Mat1b mask;    // 255 = seam pixel, with a 1-pixel empty border
  cv::Point origin;  // image position of mask(0, 0)

  bool at(int x, int y) const { return mask(y, x) != 0; }
};

Raster rasterize(const std::vector<cv::Point>& pixels) {
  cv::Rect box = cv::boundingRect(pixels);
  Raster raster;
  raster.origin = box.tl() - cv::Point(1, 1);
  raster.mask = cv::Mat1b::zeros(box.height + 2, box.width + 2);
  for (const cv::Point& p : pixels) raster.mask(p.y - raster.origin.y, p.x - raster.origin.x) = 255;
  return raster;
}

bool isThick(const cv::Mat1b& mask) {
  for (int y = 0; y + 1 < mask.rows; ++y) {
    const uchar* row = mask.ptr<uchar>(y);
    const uchar* next = mask.ptr<uchar>(y + 1);
    for (int x = 0; x + 1 < mask.cols; ++x) {
      if (row[x] && row[x + 1] && next[x] && next[x + 1]) return true;
    }
  }
  return false;
}

// The eight neighbours of (x, y) as bits, bit k for ring position k (kRingDx, kRingDy).
unsigned ringCode(const Raster& raster, int x, int y) {
  const uchar* above = raster.mask.ptr<uchar>(y - 1) + x;
  const uchar* here = raster.mask.ptr<uchar>(y) + x;
  const uchar* below = raster.mask.ptr<uchar>(y + 1) + x;
  return static_cast<unsigned>(above[0] != 0) | static_cast<unsigned>(above[1] != 0) << 1 |
         static_cast<unsigned>(here[1] != 0) << 2 | static_cast<unsigned>(below[1] != 0) << 3 |
         static_cast<unsigned>(below[0] != 0) << 4 | static_cast<unsigned>(below[-1] != 0) << 5 |
         static_cast<unsigned>(here[-1] != 0) << 6 | static_cast<unsigned>(above[-1] != 0) << 7;
}

// Transitions from unset to set going once around the ring.
int crossingNumber(unsigned code) {
  const unsigned next = ((code >> 1) | (code << 7)) & 0xFFu;  // bit k: ring position k + 1
  return std::popcount(~code & next & 0xFFu);
}

int neighbourCount(unsigned code) {
  return std::popcount(code);
}

// Neighbours of (x, y) that are set, 4-neighbours first so walks visit the corner pixel of
// L-shaped steps instead of cutting it.
int orderedNeighbours(const Raster& raster, int x, int y, cv::Point out[8]) {
  const unsigned code = ringCode(raster, x, y);
  int count = 0;
  for (int k : {0, 2, 4, 6, 1, 3, 5, 7}) {
    if (code >> k & 1u) out[count++] = {x + kRingDx[k], y + kRingDy[k]};
  }
  return count;
}

SeamGraph buildFromRaster(const Raster& raster) {
  SeamGraph graph;
  const cv::Mat1b& mask = raster.mask;
  cv::Mat1i node_of(mask.size(), -1);

  // The set pixels in raster order (the order fixes node and branch numbering); the
  // loops below visit only them, not the whole bounding box.
  std::vector<cv::Point> set_pixels;
  for (int y = 1; y + 1 < mask.rows; ++y) {
    const uchar* row = mask.ptr<uchar>(y);
    for (int x = detail::nextSetByte(row, 1, mask.cols - 1); x < mask.cols - 1;
         x = detail::nextSetByte(row, x + 1, mask.cols - 1)) {
      set_pixels.emplace_back(x, y);
    }
  }

  // 1. Classify pixels; end points become nodes, junction pixels are clustered below.
  constexpr int kJunction = -2;
  std::vector<cv::Point> junction_pixels;
  for (const cv::Point& p : set_pixels) {
    const unsigned code = ringCode(raster, p.x, p.y);
    const int neighbours = neighbourCount(code);
    const int crossings = crossingNumber(code);
    if (neighbours == 0 || crossings == 1) {
      node_of(p.y, p.x) = static_cast<int>(graph.nodes.size());
      graph.nodes.push_back({cv::Point2d(p), {p}, true});
    } else if (crossings >= 3) {
      node_of(p.y, p.x) = kJunction;
      junction_pixels.push_back(p);
    }
  }
  // 8-connected clusters of junction pixels, numbered in raster order of their first pixel.
  std::vector<cv::Point> stack;
  for (const cv::Point& seed : junction_pixels) {
    if (node_of(seed.y, seed.x) != kJunction) continue;
    const int node = static_cast<int>(graph.nodes.size());
    graph.nodes.push_back({{0, 0}, {}, false});
    node_of(seed.y, seed.x) = node;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const cv::Point p = stack.back();
      stack.pop_back();
      for (int k = 0; k < 8; ++k) {
        const int x = p.x + kRingDx[k], y = p.y + kRingDy[k];
        if (node_of(y, x) != kJunction) continue;
        node_of(y, x) = node;
        stack.emplace_back(x, y);
      }
    }
  }
  for (const cv::Point& p : junction_pixels) graph.nodes[static_cast<size_t>(node_of(p.y, p.x))].pixels.push_back(p);
  for (auto& node : graph.nodes) {
    cv::Point2d sum(0, 0);
    for (const cv::Point& p : node.pixels) sum += cv::Point2d(p);
    node.position = sum / static_cast<double>(node.pixels.size());
  }

  // 2. Walk the chains leaving each node.
  cv::Mat1b visited = cv::Mat1b::zeros(mask.size());
  std::vector<std::pair<int, int>> direct_links;
  cv::Point neighbours[8];       // of the anchor
  cv::Point walk_neighbours[8];  // of the walk's current pixel (the anchor's must outlive a walk)
  for (int node = 0; node < static_cast<int>(graph.nodes.size()); ++node) {
    // A copy: a walk below can add a node, which may move the node list.
    const std::vector<cv::Point> anchors = graph.nodes[static_cast<size_t>(node)].pixels;
    for (const cv::Point anchor : anchors) {
      const int count = orderedNeighbours(raster, anchor.x, anchor.y, neighbours);
      for (int i = 0; i < count; ++i) {
        const cv::Point start = neighbours[i];
        const int start_node = node_of(start.y, start.x);
        if (start_node == node) continue;
        if (start_node >= 0) {  // two nodes touching: a branch of two pixels, recorded once
          const std::pair<int, int> link(std::min(node, start_node), std::max(node, start_node));
          if (std::find(direct_links.begin(), direct_links.end(), link) != direct_links.end()) continue;
          direct_links.push_back(link);
          graph.branches.push_back({node, start_node, {anchor, start}});
          continue;
        }
        if (visited(start.y, start.x)) continue;
        SeamBranch branch{node, -1, {anchor, start}};
        visited(start.y, start.x) = 255;
        cv::Point current = start;
        while (true) {
          const int n = orderedNeighbours(raster, current.x, current.y, walk_neighbours);
          int end_node = -1;
          cv::Point end_pixel;
          cv::Point next(-1, -1);
          for (int k = 0; k < n; ++k) {
            const cv::Point q = walk_neighbours[k];
            const int q_node = node_of(q.y, q.x);
            if (q_node >= 0) {
              // Returning to the start node right away is the anchor itself, not a loop.
              if (q_node != node || branch.pixels.size() > 3) {
                if (end_node < 0) {
                  end_node = q_node;
                  end_pixel = q;
                }
              }
            } else if (!visited(q.y, q.x) && next.x < 0) {
              next = q;
            }
          }
          if (end_node >= 0) {
            branch.to_node = end_node;
            branch.pixels.push_back(end_pixel);
            break;
          }
          if (next.x < 0 && branch.pixels.size() == 2) {
            // A redundant corner pixel beside the node (the node's other neighbour next to it
            // carries the seam on): no branch.
            branch.pixels.clear();
            break;
          }
          if (next.x < 0) {  // a dead end the crossing number missed: make it an end node
            branch.to_node = static_cast<int>(graph.nodes.size());
            graph.nodes.push_back({cv::Point2d(current), {current}, true});
            node_of(current.y, current.x) = branch.to_node;
            break;
          }
          visited(next.y, next.x) = 255;
          branch.pixels.push_back(next);
          current = next;
        }
        if (!branch.pixels.empty()) graph.branches.push_back(std::move(branch));
      }
    }
  }

  // 3. What is left are loops without any node.
  for (const cv::Point& start : set_pixels) {
    if (visited(start.y, start.x) || node_of(start.y, start.x) >= 0) continue;
    SeamBranch loop{-1, -1, {start}};
    visited(start.y, start.x) = 255;
    cv::Point current = start;
    while (true) {
      const int n = orderedNeighbours(raster, current.x, current.y, neighbours);
      cv::Point next(-1, -1);
      for (int k = 0; k < n; ++k) {
        if (!visited(neighbours[k].y, neighbours[k].x)) {
          next = neighbours[k];
          break;
        }
      }
      if (next.x < 0) break;
      visited(next.y, next.x) = 255;
      loop.pixels.push_back(next);
      current = next;
    }
    graph.branches.push_back(std::move(loop));
  }
  return graph;
}

void toImageCoordinates(SeamGraph& graph, cv::Point origin) {
  for (auto& node : graph.nodes) {
    node.position += cv::Point2d(origin);
    for (cv::Point& p : node.pixels) p += origin;
  }
  for (auto& branch : graph.branches) {
    for (cv::Point& p : branch.pixels) p += origin;
  }
}

// Direction leaving `node` along `branch` (a few pixels in, to average out the steps).
cv::Point2d leavingDirection(const SeamBranch& branch, bool from_start) {
  const auto& pixels = branch.pixels;
  const size_t reach = std::min<size_t>(6, pixels.size() - 1);
  const cv::Point2d a = from_start ? cv::Point2d(pixels.front()) : cv::Point2d(pixels.back());
  const cv::Point2d b = from_start ? cv::Point2d(pixels[reach]) : cv::Point2d(pixels[pixels.size() - 1 - reach]);
  cv::Point2d d = b - a;
  const double norm = std::hypot(d.x, d.y);
  return norm > 0 ? d / norm : cv::Point2d(0, 0);
}

double squaredDistance(cv::Point2d a, cv::Point2d b) {
  return (a - b).dot(a - b);
}

}  // namespace

SeamGraph buildSeamGraph(const std::vector<cv::Point>& pixels) {
  if (pixels.empty()) return {};
  Raster raster = rasterize(pixels);
  if (isThick(raster.mask)) {
    cv::Mat thinned;
    zhangSuenThin(raster.mask, thinned);
    raster.mask = thinned;
  }
  SeamGraph graph = buildFromRaster(raster);
  // Prune short spurs (end node - junction) left by skeletonization, then rebuild. Where a
  // junction has several and one is clearly the longest, that one is the seam's end and a
  // side spur made the junction (Canny's 2 px thick edge at a step's end): it is kept.
  auto isSpur = [&](const SeamBranch& branch) {
    if (branch.from_node < 0 || branch.to_node < 0) return false;
    const auto& from = graph.nodes[static_cast<size_t>(branch.from_node)];
    const auto& to = graph.nodes[static_cast<size_t>(branch.to_node)];
    return static_cast<int>(branch.pixels.size()) < kMinSpurLength && from.is_end != to.is_end;
  };
  auto junctionOf = [&](const SeamBranch& branch) {
    return graph.nodes[static_cast<size_t>(branch.from_node)].is_end ? branch.to_node : branch.from_node;
  };
  for (int round = 0; round < 3; ++round) {
    bool pruned = false;
    for (const auto& branch : graph.branches) {
      if (!isSpur(branch)) continue;
      const auto& from = graph.nodes[static_cast<size_t>(branch.from_node)];
      const auto& to = graph.nodes[static_cast<size_t>(branch.to_node)];
      // The junction's other spurs: this one is kept when at least twice the longest of them.
      const int junction = junctionOf(branch);
      size_t longest_other = 0;
      bool has_other = false;
      for (const auto& other : graph.branches) {
        if (&other == &branch || !isSpur(other) || junctionOf(other) != junction) continue;
        longest_other = std::max(longest_other, other.pixels.size());
        has_other = true;
      }
      if (has_other && branch.pixels.size() >= 2 * longest_other) continue;
      for (const cv::Point& p : branch.pixels) {
        const bool on_junction =
            (!from.is_end && std::find(from.pixels.begin(), from.pixels.end(), p) != from.pixels.end()) ||
            (!to.is_end && std::find(to.pixels.begin(), to.pixels.end(), p) != to.pixels.end());
        if (!on_junction) raster.mask(p.y, p.x) = 0;
      }
      pruned = true;
    }
    if (!pruned) break;
    graph = buildFromRaster(raster);
  }
  toImageCoordinates(graph, raster.origin);
  return graph;
}

std::vector<OrderedPolyline> orderSeam(const std::vector<cv::Point>& pixels, const SeamOrderOptions& options) {
  std::vector<OrderedPolyline> result;
  if (pixels.empty()) return result;
  const SeamGraph graph = buildSeamGraph(pixels);

  // A single isolated pixel (or a skeleton that collapsed to one).
  if (graph.branches.empty()) {
    for (const auto& node : graph.nodes) result.push_back({{node.pixels.front()}, false});
    return result;
  }

  std::vector<bool> used(graph.branches.size(), false);
  auto nodeHasFreeBranch = [&](int node) {
    for (size_t i = 0; i < graph.branches.size(); ++i) {
      if (!used[i] && (graph.branches[i].from_node == node || graph.branches[i].to_node == node)) return true;
    }
    return false;
  };

  // Start node: the end point nearest the hint, else the leftmost (then topmost) end point.
  auto better_start = [&](const SeamGraphNode& a, const SeamGraphNode& b) {
    if (options.start_hint)
      return squaredDistance(a.position, *options.start_hint) < squaredDistance(b.position, *options.start_hint);
    return std::tie(a.position.x, a.position.y) < std::tie(b.position.x, b.position.y);
  };
  int current = -1;
  for (int pass = 0; pass < 2 && current < 0; ++pass) {
    for (int i = 0; i < static_cast<int>(graph.nodes.size()); ++i) {
      const auto& node = graph.nodes[static_cast<size_t>(i)];
      if ((pass == 0 && !node.is_end) || !nodeHasFreeBranch(i)) continue;
      if (current < 0 || better_start(node, graph.nodes[static_cast<size_t>(current)])) current = i;
    }
  }

  cv::Point2d last_position = current >= 0 ? graph.nodes[static_cast<size_t>(current)].position : cv::Point2d(0, 0);
  while (current >= 0) {
    OrderedPolyline polyline;
    cv::Point2d incoming(0, 0);
    while (true) {
      // The straightest free branch at this node (largest dot with the incoming direction);
      // at a polyline's start, the branch whose direction has the smallest angle from +x.
      int best = -1;
      bool best_forward = true;
      double best_score = -std::numeric_limits<double>::infinity();
      for (size_t i = 0; i < graph.branches.size(); ++i) {
        if (used[i]) continue;
        const auto& branch = graph.branches[i];
        for (bool forward : {true, false}) {
          if ((forward ? branch.from_node : branch.to_node) != current) continue;
          const cv::Point2d direction = leavingDirection(branch, forward);
          const double score = (incoming.x == 0 && incoming.y == 0) ? std::atan2(-std::abs(direction.y), direction.x)
                                                                    : direction.dot(incoming);
          if (score > best_score + 1e-12) {
            best_score = score;
            best = static_cast<int>(i);
            best_forward = forward;
          }
        }
      }
      if (best < 0) break;
      used[static_cast<size_t>(best)] = true;
      const auto& branch = graph.branches[static_cast<size_t>(best)];
      std::vector<cv::Point> stretch = branch.pixels;
      if (!best_forward) std::reverse(stretch.begin(), stretch.end());
      const size_t skip = (!polyline.pixels.empty() && polyline.pixels.back() == stretch.front()) ? 1 : 0;
      polyline.pixels.insert(polyline.pixels.end(), stretch.begin() + static_cast<long>(skip), stretch.end());
      const cv::Point2d arriving = leavingDirection(branch, !best_forward);
      incoming = -arriving;
      current = best_forward ? branch.to_node : branch.from_node;
    }
    if (polyline.pixels.size() > 2) {
      const cv::Point d = polyline.pixels.front() - polyline.pixels.back();
      polyline.closed = std::max(std::abs(d.x), std::abs(d.y)) <= 1;
    }
    last_position = cv::Point2d(polyline.pixels.back());
    result.push_back(std::move(polyline));
    // Continue at the node nearest to where we stopped that still has free branches.
    current = -1;
    double best_distance = std::numeric_limits<double>::infinity();
    for (int i = 0; i < static_cast<int>(graph.nodes.size()); ++i) {
      if (!nodeHasFreeBranch(i)) continue;
      const double distance = squaredDistance(graph.nodes[static_cast<size_t>(i)].position, last_position);
      if (distance < best_distance) {
        best_distance = distance;
        current = i;
      }
    }
  }

  // Loops without nodes, nearest first; each starts at its pixel nearest the hint (or the
  // previous end), else its leftmost-topmost pixel.
  std::vector<size_t> loops;
  for (size_t i = 0; i < graph.branches.size(); ++i) {
    if (!used[i] && graph.branches[i].from_node < 0) loops.push_back(i);
  }
  bool first = result.empty();
  while (!loops.empty()) {
    const cv::Point2d reference =
        first ? (options.start_hint ? *options.start_hint : cv::Point2d(-1e9, -1e9)) : last_position;
    size_t best_loop = 0, best_pixel = 0;
    double best_distance = std::numeric_limits<double>::infinity();
    for (size_t l = 0; l < loops.size(); ++l) {
      const auto& loop_pixels = graph.branches[loops[l]].pixels;
      for (size_t p = 0; p < loop_pixels.size(); ++p) {
        const cv::Point2d q(loop_pixels[p]);
        double distance = squaredDistance(q, reference);
        if (first && !options.start_hint) distance = q.x * 1e6 + q.y;  // leftmost, then topmost
        if (distance < best_distance) {
          best_distance = distance;
          best_loop = l;
          best_pixel = p;
        }
      }
    }
    std::vector<cv::Point> loop_pixels = graph.branches[loops[best_loop]].pixels;
    std::rotate(loop_pixels.begin(), loop_pixels.begin() + static_cast<long>(best_pixel), loop_pixels.end());
    OrderedPolyline polyline{std::move(loop_pixels), true};
    last_position = cv::Point2d(polyline.pixels.back());
    result.push_back(std::move(polyline));
    loops.erase(loops.begin() + static_cast<long>(best_loop));
    first = false;
  }
  return result;
}

}  // namespace seampilot
