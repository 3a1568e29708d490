#include "seampilot/core/seam_graph.h"

#include <gtest/gtest.h>

#include <functional>
#include <opencv2/imgproc.hpp>
#include <set>

namespace seampilot {
namespace {

std::vector<cv::Point> drawn(const std::function<void(cv::Mat1b&)>& draw, cv::Size size = {200, 200}) {
  cv::Mat1b image = cv::Mat1b::zeros(size);
  draw(image);
  std::vector<cv::Point> pixels;
  cv::findNonZero(image, pixels);
  return pixels;
}

size_t totalPixels(const std::vector<OrderedPolyline>& polylines) {
  size_t count = 0;
  for (const auto& p : polylines) count += p.pixels.size();
  return count;
}

void expectContinuous(const OrderedPolyline& polyline) {
  for (size_t i = 1; i < polyline.pixels.size(); ++i) {
    const cv::Point d = polyline.pixels[i] - polyline.pixels[i - 1];
    ASSERT_LE(std::max(std::abs(d.x), std::abs(d.y)), 1) << "gap at " << i;
  }
}

TEST(SeamGraph, StraightLineIsOneBranchBetweenTwoEnds) {
  const auto pixels = drawn([](cv::Mat1b& m) { cv::line(m, {20, 30}, {170, 120}, 255, 1, cv::LINE_8); });
  const SeamGraph graph = buildSeamGraph(pixels);
  ASSERT_EQ(graph.nodes.size(), 2u);
  EXPECT_TRUE(graph.nodes[0].is_end && graph.nodes[1].is_end);
  ASSERT_EQ(graph.branches.size(), 1u);
  EXPECT_EQ(graph.branches[0].pixels.size(), pixels.size());
  const auto ordered = orderSeam(pixels);
  ASSERT_EQ(ordered.size(), 1u);
  EXPECT_EQ(ordered[0].pixels.front(), cv::Point(20, 30));  // leftmost end first by default
  EXPECT_EQ(ordered[0].pixels.back(), cv::Point(170, 120));
  EXPECT_FALSE(ordered[0].closed);
  expectContinuous(ordered[0]);
}

// An end pixel with a redundant corner pixel beside it (both its neighbours touch each
// other): the walk from the other end takes the diagonal and never visits the corner, and
// the walk from this end found the corner a dead end. It used to make the corner an end
// node while iterating over the node list it grew (the held-out PSVS step arc of texture 11:
// a polyline then jumped 26 px between two pixels, and a point came out 6.6 mm off).
TEST(SeamGraph, ARedundantCornerAtAnEndIsNoBranch) {
  const std::vector<cv::Point> pixels = {{9, 1}, {8, 2}, {7, 3}, {6, 4}, {5, 5}, {5, 4}};
  const SeamGraph graph = buildSeamGraph(pixels);
  ASSERT_EQ(graph.nodes.size(), 2u);
  ASSERT_EQ(graph.branches.size(), 1u);
  const auto ordered = orderSeam(pixels);
  ASSERT_EQ(ordered.size(), 1u);
  EXPECT_EQ(ordered[0].pixels.front(), cv::Point(5, 5));
  EXPECT_EQ(ordered[0].pixels.back(), cv::Point(9, 1));
  expectContinuous(ordered[0]);
}

// Canny's 2 px thick edge at a step seam's end: a 2 px side spur 6 px before the end. The
// spur is pruned and the 6 px beyond it stay the seam's (both went while every end branch
// under 10 px was pruned); a symmetric fork of two short branches is pruned whole.
TEST(SeamGraph, ASideSpurNearTheEndKeepsTheEndBeyondIt) {
  const auto pixels = drawn([](cv::Mat1b& m) {
    cv::line(m, {100, 20}, {100, 150}, 255, 1, cv::LINE_8);
    m(27, 101) = 255;
    m(28, 102) = 255;
  });
  const auto ordered = orderSeam(pixels);
  ASSERT_EQ(ordered.size(), 1u);
  expectContinuous(ordered[0]);
  EXPECT_EQ(ordered[0].pixels.front(), cv::Point(100, 20));
  EXPECT_EQ(ordered[0].pixels.back(), cv::Point(100, 150));
  for (const cv::Point& p : ordered[0].pixels) EXPECT_EQ(p.x, 100) << "the spur is pruned";

  const auto forked = drawn([](cv::Mat1b& m) {
    cv::line(m, {100, 30}, {100, 150}, 255, 1, cv::LINE_8);
    cv::line(m, {100, 30}, {96, 26}, 255, 1, cv::LINE_8);
    cv::line(m, {100, 30}, {104, 26}, 255, 1, cv::LINE_8);
  });
  const auto ordered_fork = orderSeam(forked);
  ASSERT_EQ(ordered_fork.size(), 1u);
  EXPECT_EQ(ordered_fork[0].pixels.front().y, 30);  // neither branch of the fork kept
  EXPECT_EQ(ordered_fork[0].pixels.back(), cv::Point(100, 150));
}

TEST(SeamGraph, StartHintChoosesTheEnd) {
  const auto pixels = drawn([](cv::Mat1b& m) { cv::line(m, {20, 30}, {170, 120}, 255, 1, cv::LINE_8); });
  SeamOrderOptions options;
  options.start_hint = cv::Point2d(180, 125);
  const auto ordered = orderSeam(pixels, options);
  ASSERT_EQ(ordered.size(), 1u);
  EXPECT_EQ(ordered[0].pixels.front(), cv::Point(170, 120));
}

TEST(SeamGraph, PolylineWithCornersStaysOnePolylineInOrder) {
  const auto pixels = drawn([](cv::Mat1b& m) {
    const std::vector<cv::Point> corners{{10, 150}, {60, 40}, {110, 150}, {190, 60}};
    cv::polylines(m, corners, false, 255, 1, cv::LINE_8);
  });
  const auto ordered = orderSeam(pixels);
  ASSERT_EQ(ordered.size(), 1u);
  EXPECT_EQ(ordered[0].pixels.front(), cv::Point(10, 150));
  EXPECT_EQ(ordered[0].pixels.back(), cv::Point(190, 60));
  // Sharp corners drawn by OpenCV leave 2x2 blocks that thinning removes; every input
  // pixel stays within one pixel of the ordered skeleton.
  EXPECT_GE(totalPixels(ordered), pixels.size() - 4);
  for (const cv::Point& p : pixels) {
    int nearest = 1000;
    for (const cv::Point& q : ordered[0].pixels)
      nearest = std::min(nearest, std::max(std::abs(p.x - q.x), std::abs(p.y - q.y)));
    ASSERT_LE(nearest, 1);
  }
  expectContinuous(ordered[0]);
}

TEST(SeamGraph, ClosedSquareIsALoop) {
  const auto pixels = drawn([](cv::Mat1b& m) { cv::rectangle(m, cv::Rect(40, 50, 80, 80), 255, 1, cv::LINE_8); });
  const auto ordered = orderSeam(pixels);
  ASSERT_EQ(ordered.size(), 1u);
  EXPECT_TRUE(ordered[0].closed);
  EXPECT_EQ(ordered[0].pixels.size(), pixels.size());
  EXPECT_EQ(ordered[0].pixels.front(), cv::Point(40, 50));  // leftmost, then topmost
  expectContinuous(ordered[0]);
  std::set<std::pair<int, int>> unique;
  for (const auto& p : ordered[0].pixels) unique.insert({p.x, p.y});
  EXPECT_EQ(unique.size(), pixels.size());
}

TEST(SeamGraph, TJunctionGivesTwoPolylinesCoveringEveryBranchOnce) {
  const auto pixels = drawn([](cv::Mat1b& m) {
    cv::line(m, {20, 100}, {180, 100}, 255, 1, cv::LINE_8);
    cv::line(m, {100, 101}, {100, 180}, 255, 1, cv::LINE_8);
  });
  const SeamGraph graph = buildSeamGraph(pixels);
  int ends = 0, junctions = 0;
  for (const auto& n : graph.nodes) (n.is_end ? ends : junctions)++;
  EXPECT_EQ(ends, 3);
  EXPECT_EQ(junctions, 1);
  EXPECT_EQ(graph.branches.size(), 3u);
  const auto ordered = orderSeam(pixels);
  ASSERT_EQ(ordered.size(), 2u);
  // Straight through the junction first, then the stem from the junction.
  EXPECT_EQ(ordered[0].pixels.front(), cv::Point(20, 100));
  EXPECT_EQ(ordered[0].pixels.back(), cv::Point(180, 100));
  EXPECT_EQ(ordered[1].pixels.back(), cv::Point(100, 180));
  EXPECT_LE(std::abs(ordered[1].pixels.front().x - 100) + std::abs(ordered[1].pixels.front().y - 100), 2);
  for (const auto& p : ordered) expectContinuous(p);
  std::set<std::pair<int, int>> covered;
  for (const auto& p : ordered)
    for (const auto& q : p.pixels) covered.insert({q.x, q.y});
  EXPECT_EQ(covered.size(), pixels.size());
}

TEST(SeamGraph, ThickSeamIsThinnedToItsCentreline) {
  const auto pixels = drawn([](cv::Mat1b& m) { cv::line(m, {20, 60}, {180, 60}, 255, 5, cv::LINE_8); });
  const auto ordered = orderSeam(pixels);
  ASSERT_EQ(ordered.size(), 1u);
  for (const auto& p : ordered[0].pixels) EXPECT_NEAR(p.y, 60, 1);
  EXPECT_GT(ordered[0].pixels.size(), 150u);
}

TEST(SeamGraph, ArcAndSinglePixel) {
  const auto arc = drawn([](cv::Mat1b& m) { cv::ellipse(m, {100, 100}, {60, 60}, 0, 200, 340, 255, 1, cv::LINE_8); });
  const auto ordered = orderSeam(arc);
  ASSERT_EQ(ordered.size(), 1u);
  EXPECT_EQ(totalPixels(ordered), arc.size());
  expectContinuous(ordered[0]);
  const auto single = orderSeam({cv::Point(5, 5)});
  ASSERT_EQ(single.size(), 1u);
  EXPECT_EQ(single[0].pixels.size(), 1u);
  EXPECT_TRUE(orderSeam({}).empty());
}

TEST(SeamGraph, SeparatePiecesAreOrderedNearestFirst) {
  const auto pixels = drawn([](cv::Mat1b& m) {
    cv::line(m, {10, 20}, {60, 20}, 255, 1, cv::LINE_8);
    cv::line(m, {150, 20}, {190, 20}, 255, 1, cv::LINE_8);
    cv::line(m, {70, 22}, {120, 22}, 255, 1, cv::LINE_8);
  });
  const auto ordered = orderSeam(pixels);
  ASSERT_EQ(ordered.size(), 3u);
  EXPECT_EQ(ordered[0].pixels.front().x, 10);
  EXPECT_EQ(ordered[1].pixels.front().x, 70);
  EXPECT_EQ(ordered[2].pixels.front().x, 150);
}

}  // namespace
}  // namespace seampilot
