#include "seampilot/core/seams.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>
#include <vector>

#include "test_support.h"

namespace seampilot {
namespace {

const cv::Size kSize(100, 80);

int chebyshev(cv::Point a, cv::Point b) {
  return std::max(std::abs(a.x - b.x), std::abs(a.y - b.y));
}

std::vector<cv::Point> sorted(std::vector<cv::Point> pixels) {
  std::sort(pixels.begin(), pixels.end(), rowMajorLess);
  pixels.erase(std::unique(pixels.begin(), pixels.end()), pixels.end());
  return pixels;
}

// Nonzero pixels of a mask, row-major.
std::vector<cv::Point> pixelsOf(const cv::Mat& mask) {
  std::vector<cv::Point> pixels;
  cv::findNonZero(mask, pixels);
  return sorted(pixels);
}

// The pixels of a line drawn by OpenCV (8-connected), row-major.
std::vector<cv::Point> drawnLine(cv::Point a, cv::Point b) {
  cv::Mat mask = cv::Mat::zeros(kSize, CV_8UC1);
  cv::line(mask, a, b, cv::Scalar(255), 1, cv::LINE_8);
  return pixelsOf(mask);
}

// Every consecutive pair touches (8-connected) and is distinct.
::testing::AssertionResult isConnectedPath(const std::vector<cv::Point>& path) {
  for (std::size_t i = 1; i < path.size(); ++i) {
    if (chebyshev(path[i - 1], path[i]) != 1) {
      return ::testing::AssertionFailure()
             << "pixels " << i - 1 << " and " << i << " (" << path[i - 1] << ", " << path[i] << ") do not touch";
    }
  }
  return ::testing::AssertionSuccess();
}

// 1 px thick: within the set, the ends have one 8-neighbour and every other pixel two (a
// closed curve: every pixel two).
::testing::AssertionResult isThinCurve(const std::vector<cv::Point>& pixels, bool closed) {
  const std::set<std::pair<int, int>> set = [&] {
    std::set<std::pair<int, int>> s;
    for (const cv::Point& p : pixels) s.insert({p.x, p.y});
    return s;
  }();
  int ends = 0;
  for (const cv::Point& p : pixels) {
    int neighbours = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx != 0 || dy != 0) && set.count({p.x + dx, p.y + dy})) ++neighbours;
      }
    }
    if (neighbours == 1) {
      ++ends;
    } else if (neighbours != 2) {
      return ::testing::AssertionFailure() << p << " has " << neighbours << " neighbours";
    }
  }
  if (ends != (closed ? 0 : 2)) return ::testing::AssertionFailure() << ends << " end pixels";
  return ::testing::AssertionSuccess();
}

// ---------------------------------------------------------------------------------------------
// Rasterisation

TEST(SeamRaster, LinesAreBresenhamWithBothEnds) {
  const std::vector<std::pair<cv::Point, cv::Point>> fixed = {{{3, 4}, {3, 4}}, {{0, 0}, {9, 0}}, {{5, 9}, {5, 0}},
                                                              {{0, 0}, {7, 7}}, {{9, 2}, {0, 5}}, {{2, 1}, {4, 17}}};
  std::vector<std::pair<cv::Point, cv::Point>> cases = fixed;
  std::uniform_int_distribution<int> coordinate(0, 79);
  for (int i = 0; i < 200; ++i) {
    cases.push_back(
        {{coordinate(test::rng()), coordinate(test::rng())}, {coordinate(test::rng()), coordinate(test::rng())}});
  }
  for (const auto& [a, b] : cases) {
    const std::vector<cv::Point> line = rasterizeLine(a, b);
    ASSERT_FALSE(line.empty());
    EXPECT_EQ(line.front(), a);
    EXPECT_EQ(line.back(), b);
    EXPECT_TRUE(isConnectedPath(line)) << a << " " << b;
    EXPECT_EQ(line.size(), static_cast<std::size_t>(chebyshev(a, b) + 1)) << a << " " << b;  // minimal
    std::vector<cv::Point> back = rasterizeLine(b, a);
    std::reverse(back.begin(), back.end());
    EXPECT_EQ(back, line) << "the same pixels either way " << a << " " << b;
    // Bresenham: along the major axis one pixel per step, within half a pixel of the true line.
    const bool x_major = std::abs(b.x - a.x) >= std::abs(b.y - a.y);
    for (const cv::Point& p : line) {
      const double t = x_major ? (a.x == b.x ? 0.0 : double(p.x - a.x) / (b.x - a.x)) : double(p.y - a.y) / (b.y - a.y);
      const double minor = x_major ? a.y + t * (b.y - a.y) : a.x + t * (b.x - a.x);
      EXPECT_LE(std::abs((x_major ? p.y : p.x) - minor), 0.5 + 1e-9) << a << " " << b << " " << p;
    }
  }
}

TEST(SeamRaster, PolylinesJoinSegmentsWithoutThickCorners) {
  const std::vector<cv::Point> zigzag = {{5, 5}, {20, 5}, {20, 20}, {8, 30}, {8, 45}, {30, 46}};
  const std::vector<cv::Point> path = rasterizePolyline(zigzag);
  EXPECT_EQ(path.front(), zigzag.front());
  EXPECT_EQ(path.back(), zigzag.back());
  EXPECT_TRUE(isConnectedPath(path));
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    EXPECT_EQ(chebyshev(path[i - 1], path[i + 1]), 2) << "redundant corner pixel " << path[i];
  }
  EXPECT_TRUE(isThinCurve(sorted(path), false));
  // Every vertex is on the path or, at a corner whose pixel was dropped, next to it.
  for (const cv::Point& vertex : zigzag) {
    EXPECT_TRUE(std::any_of(path.begin(), path.end(), [&](cv::Point p) { return chebyshev(p, vertex) <= 1; }));
  }
  EXPECT_EQ(std::find(path.begin(), path.end(), cv::Point(20, 5)), path.end()) << "a right-angle corner pixel goes";
  std::vector<cv::Point> back = rasterizePolyline(std::vector<cv::Point>(zigzag.rbegin(), zigzag.rend()));
  std::reverse(back.begin(), back.end());
  EXPECT_EQ(back, path) << "the same pixels either way";
  EXPECT_EQ(rasterizePolyline({{4, 4}}), std::vector<cv::Point>{cv::Point(4, 4)});
  EXPECT_THROW((void)rasterizePolyline({}), ContractError);
}

TEST(SeamRaster, ArcsAreThinConnectedAndOnTheCircle) {
  const cv::Point2d center(40, 40);
  for (double radius : {3.0, 7.5, 10.0, 25.0}) {
    const std::vector<cv::Point> quarter = rasterizeArc(center, radius, 0, 90);
    EXPECT_EQ(quarter.front(), cv::Point(static_cast<int>(std::floor(40 + radius + 0.5)), 40)) << radius;
    EXPECT_EQ(quarter.back(), cv::Point(40, static_cast<int>(std::floor(40 + radius + 0.5)))) << radius;  // +90 = +y
    EXPECT_TRUE(isConnectedPath(quarter)) << radius;
    EXPECT_TRUE(isThinCurve(sorted(quarter), false)) << radius;
    for (const cv::Point& p : quarter) {
      EXPECT_NEAR(std::hypot(p.x - center.x, p.y - center.y), radius, 0.75) << radius << " " << p;
      EXPECT_GE(p.x, 40);
      EXPECT_GE(p.y, 40);
    }
    // The same arc the other way round.
    std::vector<cv::Point> reverse = rasterizeArc(center, radius, 90, 0);
    std::reverse(reverse.begin(), reverse.end());
    EXPECT_EQ(reverse, quarter) << radius;

    const std::vector<cv::Point> circle = rasterizeArc(center, radius, 30, 390);
    EXPECT_EQ(circle.front(), circle.back()) << "closed";
    EXPECT_TRUE(isConnectedPath(circle)) << radius;
    EXPECT_TRUE(isThinCurve(sorted(circle), true)) << radius;
    EXPECT_EQ(sorted(rasterizeArc(center, radius, 30, 1000)), sorted(circle)) << "sweeps beyond 360 clamp";
  }
  EXPECT_THROW((void)rasterizeArc(center, 0, 0, 90), ContractError);
  EXPECT_THROW((void)rasterizeArc(center, 5, std::nan(""), 90), ContractError);
}

// ---------------------------------------------------------------------------------------------
// Picking on an edge image

// Edge image with: A a horizontal line; B touching C only diagonally (one 8-connected
// component); D and E separated by one background pixel.
struct Scene {
  cv::Mat edges = cv::Mat::zeros(kSize, CV_8UC1);
  std::vector<cv::Point> a = drawnLine({10, 10}, {40, 10});
  std::vector<cv::Point> b = drawnLine({10, 30}, {20, 30});
  std::vector<cv::Point> c = drawnLine({21, 31}, {30, 40});
  std::vector<cv::Point> d = drawnLine({60, 20}, {60, 40});
  std::vector<cv::Point> e = drawnLine({62, 20}, {62, 40});
  Scene() {
    for (const auto* line : {&a, &b, &c, &d, &e}) {
      for (const cv::Point& p : *line) edges.at<uchar>(p) = 255;
    }
  }
};

TEST(SeamSetSeed, FloodFillsTheEightConnectedEdgeNearestTheClick) {
  const Scene scene;
  SeamSet seams(kSize);
  int id = 0;
  ASSERT_TRUE(seams.addBySeed(scene.edges, {25, 10}, 0, &id).isOk());
  EXPECT_EQ(id, 1);
  ASSERT_EQ(seams.size(), 1u);
  EXPECT_EQ(seams.seams()[0].pixels, scene.a);
  EXPECT_EQ(seams.seams()[0].origin, Seam::Origin::Edge);

  // B and C touch diagonally: one seam.
  ASSERT_TRUE(seams.addBySeed(scene.edges, {12, 32}, 3, &id).isOk());
  EXPECT_EQ(id, 2);
  std::vector<cv::Point> bc = scene.b;
  bc.insert(bc.end(), scene.c.begin(), scene.c.end());
  EXPECT_EQ(seams.find(2)->pixels, sorted(bc));

  // D and E are one pixel apart: separate seams, and the click goes to the nearer one.
  ASSERT_TRUE(seams.addBySeed(scene.edges, {61, 30}, 2).isOk());  // equidistant: first in row order is D (x 60)
  EXPECT_EQ(seams.seams().back().pixels, scene.d);
  ASSERT_TRUE(seams.addBySeed(scene.edges, {64, 25}, 2).isOk());
  EXPECT_EQ(seams.seams().back().pixels, scene.e);

  // Distinct palette colours in pick order, stable ids.
  ASSERT_EQ(seams.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(seams.seams()[i].id, static_cast<int>(i) + 1);
    EXPECT_EQ(seams.seams()[i].color, SeamSet::palette()[i]);
  }
}

TEST(SeamSetSeed, RadiusLimitsTheSearch) {
  const Scene scene;
  SeamSet seams(kSize);
  const Status far = seams.addBySeed(scene.edges, {25, 14}, 3);
  ASSERT_FALSE(far.isOk());
  EXPECT_EQ(far.message(), "no edge pixel within 3 px of (25, 14)");
  EXPECT_EQ(seams.addBySeed(scene.edges, {25, 11}, 0).message(), "no edge pixel within 0 px of (25, 11)");
  // (25, 10) is exactly 4 px straight up.
  ASSERT_TRUE(seams.addBySeed(scene.edges, {25, 14}, 4).isOk());
  EXPECT_EQ(seams.seams().back().pixels, scene.a);
  // A corner of the search square is outside the radius circle.
  cv::Mat single = cv::Mat::zeros(kSize, CV_8UC1);
  single.at<uchar>(50, 50) = 255;
  SeamSet other(kSize);
  EXPECT_FALSE(other.addBySeed(single, {53, 53}, 4).isOk());  // 4.24 px away
  EXPECT_TRUE(other.addBySeed(single, {53, 53}, 5).isOk());
  EXPECT_EQ(other.seams().back().pixels, std::vector<cv::Point>{cv::Point(50, 50)});
}

TEST(SeamSetSeed, AnyNonzeroPixelIsAnEdge) {
  cv::Mat edges = cv::Mat::zeros(kSize, CV_8UC1);
  edges(cv::Rect(5, 5, 4, 1)).setTo(1);
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(edges, {6, 5}, 0).isOk());
  EXPECT_EQ(seams.seams()[0].pixels.size(), 4u);
}

TEST(SeamSetSeed, ErrorsSayWhatIsWrong) {
  const Scene scene;
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(scene.edges, {25, 10}, 0).isOk());
  EXPECT_EQ(seams.addBySeed(scene.edges, {26, 11}, 2).message(),
            "the edge pixel (26, 10) nearest the click already belongs to seam 1");
  EXPECT_EQ(seams.addBySeed(scene.edges, {100, 5}, 2).message(), "click (100, 5) is outside the 100x80 image");
  EXPECT_EQ(seams.addBySeed(scene.edges, {-1, 5}, 2).message(), "click (-1, 5) is outside the 100x80 image");
  EXPECT_EQ(seams.addBySeed(scene.edges, {5, 5}, -1).message(), "the seed radius must be >= 0 px (got -1)");
  EXPECT_EQ(seams.addBySeed(cv::Mat(), {5, 5}, 1).message(), "the edge image is empty");
  EXPECT_EQ(seams.addBySeed(cv::Mat(kSize, CV_8UC3, cv::Scalar(0)), {5, 5}, 1).message(),
            "the edge image must be 8-bit with one channel (it has 3 8-bit channels)");
  EXPECT_EQ(seams.addBySeed(cv::Mat(kSize, CV_16UC1, cv::Scalar(0)), {5, 5}, 1).message(),
            "the edge image must be 8-bit with one channel (it has 1 channels of another depth)");
  EXPECT_EQ(seams.addBySeed(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), {5, 5}, 1).message(),
            "the edge image is 10x10 but the seams are on a 100x80 image");
  EXPECT_EQ(SeamSet().addBySeed(scene.edges, {5, 5}, 1).message(), "the seam set has no image size");
  EXPECT_EQ(SeamSet().addLine({1, 1}, {2, 2}).message(), "the seam set has no image size");
  EXPECT_EQ(seams.size(), 1u);
  EXPECT_EQ(seams.addBySeed(scene.edges, {25, 14}, 1).message(), "no edge pixel within 1 px of (25, 14)");
}

// Canny breaks a step seam where the texture weakens it: the click follows the seam across
// gaps of up to kSeedBridgePx along its direction, and the bridge joins the seam.
TEST(SeamSetSeed, BridgesGapsAlongTheSeamsDirection) {
  cv::Mat edges = cv::Mat::zeros(kSize, CV_8UC1);
  const std::vector<cv::Point> first = drawnLine({10, 20}, {30, 30});   // slope 1/2
  const std::vector<cv::Point> second = drawnLine({36, 33}, {60, 45});  // 6.7 px on, in line
  const std::vector<cv::Point> third =
      drawnLine({60, 54}, {60, 70});  // 9 px below the end: too far, and off the direction
  for (const auto* line : {&first, &second, &third})
    for (const cv::Point& p : *line) edges.at<uchar>(p) = 255;
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(edges, {12, 21}, 2).isOk());
  const std::vector<cv::Point>& picked = seams.seams().back().pixels;
  for (const auto* line : {&first, &second}) {
    for (const cv::Point& p : *line) EXPECT_TRUE(seams.seams().back().contains(p)) << p;
  }
  for (const cv::Point& p : third) EXPECT_FALSE(seams.seams().back().contains(p)) << p;
  // The bridge's pixels make the seam one 8-connected curve.
  const std::vector<cv::Point> bridge = rasterizeLine({30, 30}, {36, 33});
  for (const cv::Point& p : bridge) EXPECT_TRUE(seams.seams().back().contains(p)) << p;
  EXPECT_EQ(picked.size(), first.size() + second.size() + bridge.size() - 2);

  // The same from the other end: the click on the second piece takes the first too.
  SeamSet again(kSize);
  ASSERT_TRUE(again.addBySeed(edges, {59, 45}, 2).isOk());
  for (const auto* line : {&first, &second}) {
    for (const cv::Point& p : *line) EXPECT_TRUE(again.seams().back().contains(p)) << p;
  }
  EXPECT_EQ(again.seams().back().pixels.size(), picked.size());
}

TEST(SeamSetSeed, DoesNotBridgeSidewaysShortPiecesOrTakenPixels) {
  cv::Mat edges = cv::Mat::zeros(kSize, CV_8UC1);
  const std::vector<cv::Point> seam = drawnLine({10, 40}, {30, 40});
  const std::vector<cv::Point> beside = drawnLine({33, 43}, {33, 60});  // 45 deg off the seam's direction
  const std::vector<cv::Point> stub = drawnLine({50, 10}, {52, 10});    // too short to have a direction
  const std::vector<cv::Point> stub_next = drawnLine({56, 10}, {70, 10});
  for (const auto* line : {&seam, &beside, &stub, &stub_next})
    for (const cv::Point& p : *line) edges.at<uchar>(p) = 255;
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(edges, {20, 40}, 0).isOk());
  EXPECT_EQ(seams.seams().back().pixels, seam);
  ASSERT_TRUE(seams.addBySeed(edges, {51, 10}, 0).isOk());
  EXPECT_EQ(seams.seams().back().pixels, stub);
  // From the long piece's end the short one is ahead, 4 px away: bridged, as far as the
  // other end of the short piece (which has no direction of its own; the seam ends there).
  SeamSet from_long(kSize);
  ASSERT_TRUE(from_long.addBySeed(edges, {65, 10}, 0).isOk());
  std::vector<cv::Point> joined = stub_next;
  for (const cv::Point& p : rasterizeLine({56, 10}, {52, 10})) joined.push_back(p);
  joined.insert(joined.end(), stub.begin(), stub.end());
  EXPECT_EQ(from_long.seams().back().pixels, sorted(joined));

  // A bridge never goes through a pixel another seam has: picking the gap's pixel first as a
  // seam of its own keeps the two pieces apart.
  cv::Mat gapped = cv::Mat::zeros(kSize, CV_8UC1);
  const std::vector<cv::Point> left = drawnLine({10, 60}, {30, 60});
  const std::vector<cv::Point> right = drawnLine({34, 60}, {50, 60});
  for (const auto* line : {&left, &right})
    for (const cv::Point& p : *line) gapped.at<uchar>(p) = 255;
  SeamSet blocked(kSize);
  ASSERT_TRUE(blocked.addLine({32, 58}, {32, 62}).isOk());  // drawn seams never block
  ASSERT_TRUE(blocked.addBySeed(gapped, {20, 60}, 0).isOk());
  EXPECT_EQ(blocked.seams().back().pixels.size(), left.size() + right.size() + 3);
  cv::Mat with_pixel = gapped.clone();
  with_pixel.at<uchar>(60, 32) = 255;
  SeamSet taken(kSize);
  ASSERT_TRUE(taken.addBySeed(with_pixel, {32, 60}, 0).isOk());
  ASSERT_TRUE(taken.addBySeed(with_pixel, {20, 60}, 0).isOk());
  EXPECT_EQ(taken.seams().back().pixels, left);
}

TEST(SeamSetArea, TakesTheFreeEdgePixelsInsideTheRectangle) {
  const Scene scene;
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(scene.edges, {60, 30}, 0).isOk());  // D
  const cv::Rect area(30, 5, 33, 30);                             // right part of A, D (taken) and part of E
  ASSERT_TRUE(seams.addByArea(scene.edges, area).isOk());
  std::vector<cv::Point> expected;
  for (const cv::Point& p : pixelsOf(scene.edges)) {
    if (area.contains(p) && !seams.find(1)->contains(p)) expected.push_back(p);
  }
  EXPECT_EQ(seams.seams().back().pixels, expected);
  EXPECT_EQ(seams.seams().back().origin, Seam::Origin::Edge);
  EXPECT_EQ(expected.size(), 11u + 15u);  // A x 30..40, E y 20..34

  EXPECT_EQ(seams.addByArea(scene.edges, area).message(),
            "every edge pixel in the rectangle (30, 5, 33 x 30) already belongs to a seam");
  EXPECT_EQ(seams.addByArea(scene.edges, {70, 50, 10, 10}).message(),
            "no edge pixel in the rectangle (70, 50, 10 x 10)");
  EXPECT_EQ(seams.addByArea(scene.edges, {95, 5, 10, 10}).message(),
            "the rectangle (95, 5, 10 x 10) is not inside the 100x80 image");
  EXPECT_EQ(seams.addByArea(scene.edges, {5, 5, 0, 10}).message(), "the rectangle (5, 5, 0 x 10) is empty");
}

TEST(SeamSetArea, PolygonTakesTheEdgePixelsInsideIt) {
  cv::Mat edges(kSize, CV_8UC1);
  cv::randu(edges, 0, 2);  // about half the pixels are edges
  const std::vector<cv::Point> triangle = {{10, 10}, {80, 20}, {30, 70}};
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addByPolygon(edges, triangle).isOk());
  const Seam& seam = seams.seams().back();
  std::vector<cv::Point2f> contour(triangle.begin(), triangle.end());
  int inside_edges = 0;
  for (int y = 0; y < kSize.height; ++y) {
    for (int x = 0; x < kSize.width; ++x) {
      const double distance = cv::pointPolygonTest(contour, cv::Point2f(x, y), true);
      const bool edge = edges.at<uchar>(y, x) != 0;
      if (distance > 1.0 && edge) {
        ++inside_edges;
        EXPECT_TRUE(seam.contains({x, y})) << x << "," << y;
      }
      if (distance < -1.0 || !edge) {
        EXPECT_FALSE(seam.contains({x, y})) << x << "," << y;
      }
    }
  }
  EXPECT_GT(inside_edges, 500);
  EXPECT_EQ(seams.addByPolygon(edges, {{1, 1}, {5, 5}}).message(), "a polygon needs at least 3 vertices (got 2)");
  EXPECT_EQ(seams.addByPolygon(edges, {{1, 1}, {5, 5}, {1, 80}}).message(),
            "polygon vertex (1, 80) is outside the 100x80 image");
  EXPECT_EQ(seams.addByPolygon(cv::Mat::zeros(kSize, CV_8UC1), triangle).message(), "no edge pixel in the polygon");
  EXPECT_EQ(seams.addByPolygon(edges, triangle).message(), "every edge pixel in the polygon already belongs to a seam");
}

// ---------------------------------------------------------------------------------------------
// Drawn shapes

TEST(SeamSetDrawn, LinesPolylinesAndArcsAreDrawnSeams) {
  SeamSet seams(kSize);
  int id = 0;
  ASSERT_TRUE(seams.addLine({5, 70}, {60, 12}, &id).isOk());
  const Seam& line = *seams.find(id);
  EXPECT_EQ(line.origin, Seam::Origin::Drawn);
  EXPECT_EQ(line.vertices, (std::vector<cv::Point>{{5, 70}, {60, 12}}));
  EXPECT_EQ(line.path, rasterizeLine({5, 70}, {60, 12}));
  EXPECT_EQ(line.pixels, sorted(line.path));

  const std::vector<cv::Point> points = {{10, 10}, {30, 10}, {30, 40}};
  ASSERT_TRUE(seams.addPolyline(points, &id).isOk());
  EXPECT_EQ(seams.find(id)->path, rasterizePolyline(points));
  EXPECT_EQ(seams.find(id)->vertices, points);

  ASSERT_TRUE(seams.addArc({50, 40}, 20, 180, 360, &id).isOk());
  const Seam& arc = *seams.find(id);
  EXPECT_EQ(arc.path, rasterizeArc({50, 40}, 20, 180, 360));
  EXPECT_EQ(arc.vertices, (std::vector<cv::Point>{{30, 40}, {70, 40}}));
  for (const cv::Point& p : arc.pixels) EXPECT_LE(p.y, 40);  // 180..360 is the upper half (y down)

  EXPECT_EQ(seams.addLine({5, 5}, {100, 5}).message(), "line end (100, 5) is outside the 100x80 image");
  EXPECT_EQ(seams.addPolyline({{5, 5}}).message(), "a polyline needs at least 2 points (got 1)");
  EXPECT_EQ(seams.addPolyline({{5, 5}, {5, -2}}).message(), "polyline point (5, -2) is outside the 100x80 image");
  const Status leaves = seams.addArc({50, 40}, 45, 0, 90);  // (95, 40) is inside, (50, 85) is not
  EXPECT_EQ(leaves.message().rfind("the shape leaves the 100x80 image at (", 0), 0u) << leaves.message();
  EXPECT_EQ(seams.size(), 3u);
}

TEST(SeamSetDrawn, ThreePointArcsPassThroughTheMiddlePoint) {
  SeamSet seams(kSize);
  int id = 0;
  ASSERT_TRUE(seams.addArcThrough({70, 40}, {50, 60}, {30, 40}, &id).isOk());
  const Seam& lower = *seams.find(id);
  EXPECT_EQ(lower.path.front(), cv::Point(70, 40));
  EXPECT_EQ(lower.path.back(), cv::Point(30, 40));
  EXPECT_TRUE(lower.contains({50, 60}));
  EXPECT_FALSE(lower.contains({50, 20}));
  EXPECT_TRUE(isConnectedPath(lower.path));
  EXPECT_TRUE(isThinCurve(lower.pixels, false));
  for (const cv::Point& p : lower.pixels) EXPECT_NEAR(std::hypot(p.x - 50, p.y - 40), 20, 0.75);
  EXPECT_EQ(lower.vertices, (std::vector<cv::Point>{{70, 40}, {50, 60}, {30, 40}}));

  // The other way round, and the long way (through the top).
  ASSERT_TRUE(seams.addArcThrough({30, 40}, {50, 60}, {70, 40}, &id).isOk());
  EXPECT_EQ(seams.find(id)->pixels, lower.pixels);
  ASSERT_TRUE(seams.addArcThrough({64, 54}, {50, 20}, {36, 54}, &id).isOk());
  EXPECT_TRUE(seams.find(id)->contains({50, 20}));
  EXPECT_FALSE(seams.find(id)->contains({50, 60}));

  EXPECT_EQ(seams.addArcThrough({10, 10}, {20, 20}, {30, 30}).message(),
            "the arc points (10, 10), (20, 20), (30, 30) are collinear or not distinct");
  EXPECT_EQ(seams.addArcThrough({10, 10}, {10, 10}, {30, 30}).message(),
            "the arc points (10, 10), (10, 10), (30, 30) are collinear or not distinct");
  EXPECT_EQ(seams.addArcThrough({10, 10}, {20, 90}, {30, 30}).message(),
            "arc point (20, 90) is outside the 100x80 image");
  // Through (2, 78) the arc from (1, 1) to (3, 1) swings out to x = -36.
  EXPECT_EQ(seams.addArcThrough({1, 1}, {2, 78}, {3, 1}).message().rfind("the shape leaves the 100x80 image", 0), 0u);
  EXPECT_EQ(seams.addArc({50, 40}, 0, 0, 90).message(), "the arc radius must be > 0 px (got 0)");
  EXPECT_EQ(seams.addArc({50, 40}, 5, 0, std::nan("")).message(), "the arc's centre and angles must be finite numbers");
}

TEST(SeamSetDrawn, DrawnSeamsMayCrossPickedOnes) {
  const Scene scene;
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(scene.edges, {25, 10}, 0).isOk());
  ASSERT_TRUE(seams.addLine({25, 2}, {25, 20}).isOk());
  EXPECT_TRUE(seams.find(1)->contains({25, 10}));
  EXPECT_TRUE(seams.find(2)->contains({25, 10}));
  const cv::Mat labels = seams.labelImage();
  EXPECT_EQ(labels.at<int>(10, 25), 2);  // the later seam
  EXPECT_EQ(labels.at<int>(10, 24), 1);
  EXPECT_EQ(labels.at<int>(3, 25), 2);
  EXPECT_EQ(cv::countNonZero(labels), static_cast<int>(scene.a.size() + 19 - 1));
}

// ---------------------------------------------------------------------------------------------
// Erase, remove, recolour

TEST(SeamSetErase, RectangleRemovesPixelsFromEverySeam) {
  const Scene scene;
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(scene.edges, {25, 10}, 0).isOk());  // A
  ASSERT_TRUE(seams.addBySeed(scene.edges, {60, 30}, 0).isOk());  // D
  ASSERT_TRUE(seams.addLine({20, 5}, {20, 15}).isOk());
  ASSERT_TRUE(seams.erase(cv::Rect(15, 0, 10, 80)).isOk());  // x 15..24
  ASSERT_EQ(seams.size(), 2u) << "the drawn line lay inside: removed";
  std::vector<cv::Point> expected;
  for (const cv::Point& p : scene.a) {
    if (p.x < 15 || p.x > 24) expected.push_back(p);
  }
  EXPECT_EQ(seams.find(1)->pixels, expected);
  EXPECT_EQ(seams.find(2)->pixels, scene.d);

  const SeamSet::Snapshot after = seams.snapshot();
  EXPECT_TRUE(seams.erase(cv::Rect(0, 60, 10, 10)).isOk());  // nothing there: no change, no undo step
  EXPECT_TRUE(seams.snapshot() == after);
  ASSERT_TRUE(seams.undo().isOk());  // undoes the real erase
  EXPECT_EQ(seams.size(), 3u);
  EXPECT_TRUE(seams.erase(cv::Rect(-50, -50, 20, 20)).isOk());  // clipped away entirely
  EXPECT_EQ(seams.size(), 3u);
}

TEST(SeamSetErase, BrushRemovesPixelsWithinItsRadiusAndUpdatesThePath) {
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addLine({0, 40}, {99, 40}).isOk());
  ASSERT_TRUE(seams.addLine({50, 0}, {50, 79}).isOk());
  const std::vector<cv::Point> stroke = {{20, 35}, {30, 45}, {52, 47}};
  ASSERT_TRUE(seams.erase(stroke, 3).isOk());
  for (const Seam& seam : seams.seams()) {
    for (const cv::Point& p : seam.path) {
      EXPECT_TRUE(seam.contains(p));
    }
    EXPECT_EQ(seam.path.size(), seam.pixels.size());
  }
  auto near_stroke = [&](cv::Point p) {
    for (std::size_t i = 0; i + 1 < stroke.size(); ++i) {
      const cv::Point2d a = stroke[i], b = stroke[i + 1], q = p;
      const double t = std::clamp((q - a).dot(b - a) / (b - a).dot(b - a), 0.0, 1.0);
      const cv::Point2d d = q - (a + t * (b - a));
      if (d.dot(d) <= 9.0) return true;
    }
    return false;
  };
  for (const int id : {1, 2}) {
    const std::vector<cv::Point> all = id == 1 ? rasterizeLine({0, 40}, {99, 40}) : rasterizeLine({50, 0}, {50, 79});
    for (const cv::Point& p : all) EXPECT_EQ(seams.find(id)->contains(p), !near_stroke(p)) << id << " " << p;
  }
  EXPECT_FALSE(seams.find(1)->contains({25, 40}));
  EXPECT_TRUE(seams.find(1)->contains({19, 40}));
  // A single point is a round dab.
  ASSERT_TRUE(seams.erase(std::vector<cv::Point>{{80, 40}}, 2).isOk());
  for (int x = 78; x <= 82; ++x) EXPECT_FALSE(seams.find(1)->contains({x, 40}));
  EXPECT_TRUE(seams.find(1)->contains({77, 40}));
  EXPECT_EQ(seams.erase(std::vector<cv::Point>{}, 2).message(), "the brush stroke has no points");
  EXPECT_EQ(seams.erase(stroke, -1).message(), "the brush radius must be >= 0 px (got -1)");
}

TEST(SeamSetErase, RemoveAndRecolor) {
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addLine({1, 1}, {9, 1}).isOk());
  ASSERT_TRUE(seams.addLine({1, 3}, {9, 3}).isOk());
  ASSERT_TRUE(seams.addLine({1, 5}, {9, 5}).isOk());
  ASSERT_TRUE(seams.remove(2).isOk());
  EXPECT_EQ(seams.find(2), nullptr);
  int id = 0;
  ASSERT_TRUE(seams.addLine({1, 7}, {9, 7}, &id).isOk());
  EXPECT_EQ(id, 4) << "ids are never reused";
  EXPECT_EQ(seams.find(4)->color, SeamSet::palette()[1]) << "the first colour no seam uses";
  ASSERT_TRUE(seams.recolor(4, cv::Scalar(1, 2, 3)).isOk());
  EXPECT_EQ(seams.find(4)->color, cv::Scalar(1, 2, 3));
  EXPECT_EQ(seams.remove(2).message(), "no seam with id 2");
  EXPECT_EQ(seams.recolor(7, cv::Scalar(1, 2, 3)).message(), "no seam with id 7");
  EXPECT_EQ(seams.recolor(1, cv::Scalar(1, 256, 3)).message(), "colour (1, 256, 3) must have B, G, R in 0..255");
  std::vector<int> ids;
  for (const Seam& seam : seams.seams()) ids.push_back(seam.id);
  EXPECT_EQ(ids, (std::vector<int>{1, 3, 4})) << "pick order";
  // Palette: distinct and not grey.
  const auto& palette = SeamSet::palette();
  for (std::size_t i = 0; i < palette.size(); ++i) {
    EXPECT_FALSE(palette[i][0] == palette[i][1] && palette[i][1] == palette[i][2]);
    for (std::size_t j = 0; j < i; ++j) EXPECT_NE(palette[i], palette[j]);
  }
}

// ---------------------------------------------------------------------------------------------
// Undo / redo

TEST(SeamSetUndo, UndoesAndRedoesASequenceOfEdits) {
  const Scene scene;
  SeamSet seams(kSize);
  std::vector<SeamSet::Snapshot> states{seams.snapshot()};
  ASSERT_TRUE(seams.addBySeed(scene.edges, {25, 10}, 0).isOk());
  states.push_back(seams.snapshot());
  ASSERT_TRUE(seams.addByArea(scene.edges, {55, 15, 10, 30}).isOk());
  states.push_back(seams.snapshot());
  ASSERT_TRUE(seams.erase(cv::Rect(0, 0, 20, 20)).isOk());
  states.push_back(seams.snapshot());
  ASSERT_TRUE(seams.recolor(2, cv::Scalar(9, 9, 200)).isOk());
  states.push_back(seams.snapshot());
  ASSERT_TRUE(seams.addArc({50, 40}, 10, 0, 180).isOk());
  states.push_back(seams.snapshot());
  ASSERT_TRUE(seams.remove(1).isOk());
  states.push_back(seams.snapshot());
  ASSERT_TRUE(seams.clear().isOk());
  states.push_back(seams.snapshot());
  EXPECT_TRUE(seams.empty());

  for (std::size_t i = states.size() - 1; i-- > 0;) {
    ASSERT_TRUE(seams.undo().isOk());
    EXPECT_TRUE(seams.snapshot() == states[i]) << "after undo to state " << i;
  }
  EXPECT_FALSE(seams.canUndo());
  EXPECT_EQ(seams.undo().message(), "nothing to undo");
  for (std::size_t i = 1; i < states.size(); ++i) {
    ASSERT_TRUE(seams.redo().isOk());
    EXPECT_TRUE(seams.snapshot() == states[i]) << "after redo to state " << i;
  }
  EXPECT_EQ(seams.redo().message(), "nothing to redo");

  // A new edit after undo drops the redo history; ids are not reused.
  ASSERT_TRUE(seams.undo().isOk());
  ASSERT_TRUE(seams.undo().isOk());
  EXPECT_TRUE(seams.canRedo());
  int id = 0;
  ASSERT_TRUE(seams.addLine({1, 1}, {5, 5}, &id).isOk());
  EXPECT_FALSE(seams.canRedo());
  EXPECT_EQ(id, 4);
  // Failed edits record nothing.
  const SeamSet::Snapshot before = seams.snapshot();
  EXPECT_FALSE(seams.addLine({1, 1}, {500, 5}).isOk());
  EXPECT_FALSE(seams.remove(99).isOk());
  ASSERT_TRUE(seams.undo().isOk());
  EXPECT_FALSE(seams.snapshot() == before);
}

TEST(SeamSetUndo, SnapshotsAreCheapAndRestoreKeepsIdsUnique) {
  const Scene scene;
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(scene.edges, {25, 10}, 0).isOk());
  const SeamSet::Snapshot one = seams.snapshot();
  const SeamSet::Snapshot same = seams.snapshot();
  EXPECT_TRUE(one == same);  // shared, not copied
  ASSERT_TRUE(seams.addBySeed(scene.edges, {60, 30}, 0).isOk());
  const SeamSet::Snapshot two = seams.snapshot();
  seams.restore(one);
  EXPECT_EQ(seams.size(), 1u);
  EXPECT_TRUE(seams.canUndo()) << "restore leaves the built-in history alone";
  int id = 0;
  ASSERT_TRUE(seams.addLine({1, 1}, {5, 5}, &id).isOk());
  EXPECT_EQ(id, 3);
  seams.restore(two);
  EXPECT_EQ(seams.size(), 2u);
  EXPECT_EQ(seams.seams()[1].id, 2);

  // Restoring into a fresh set takes the ids along and continues after them.
  SeamSet other(kSize);
  other.restore(two);
  ASSERT_TRUE(other.addLine({1, 1}, {5, 5}, &id).isOk());
  EXPECT_EQ(id, 3);
  other.restore(SeamSet::Snapshot());
  EXPECT_TRUE(other.empty());
}

TEST(SeamSetUndo, HistoryIsBounded) {
  SeamSet seams(kSize);
  for (std::size_t i = 0; i < SeamSet::kMaxUndoSteps + 5; ++i) {
    ASSERT_TRUE(seams.addLine({1, 1}, {5, 5}).isOk());
  }
  std::size_t undos = 0;
  while (seams.undo().isOk()) ++undos;
  EXPECT_EQ(undos, SeamSet::kMaxUndoSteps);
  EXPECT_EQ(seams.size(), 5u);
  seams.clearHistory();
  EXPECT_FALSE(seams.canRedo());
}

// ---------------------------------------------------------------------------------------------
// Masks, labels, overlay

TEST(SeamSetRender, MasksLabelsAndOverlay) {
  const Scene scene;
  SeamSet seams(kSize);
  ASSERT_TRUE(seams.addBySeed(scene.edges, {25, 10}, 0).isOk());
  ASSERT_TRUE(seams.addBySeed(scene.edges, {60, 30}, 0).isOk());
  EXPECT_EQ(pixelsOf(seams.seamMask(1)), scene.a);
  EXPECT_EQ(pixelsOf(seams.seamMask(2)), scene.d);
  EXPECT_THROW((void)seams.seamMask(3), ContractError);
  EXPECT_EQ(seams.find(1)->boundingBox(), cv::Rect(10, 10, 31, 1));
  EXPECT_EQ(seams.find(2)->boundingBox(), cv::Rect(60, 20, 1, 21));

  const cv::Mat labels = seams.labelImage();
  ASSERT_EQ(labels.type(), CV_32SC1);
  EXPECT_EQ(cv::countNonZero(labels == 1), static_cast<int>(scene.a.size()));
  EXPECT_EQ(cv::countNonZero(labels == 2), static_cast<int>(scene.d.size()));
  EXPECT_EQ(cv::countNonZero(labels), static_cast<int>(scene.a.size() + scene.d.size()));
  const cv::Mat small = seams.labelImage(cv::Size(30, 30));
  EXPECT_EQ(cv::countNonZero(small), 20);  // A's x 10..29

  const cv::Mat overlay = renderOverlay(scene.edges, seams);
  ASSERT_EQ(overlay.type(), CV_8UC3);
  auto colour = [](const cv::Scalar& s) { return cv::Vec3b(uchar(s[0]), uchar(s[1]), uchar(s[2])); };
  EXPECT_EQ(overlay.at<cv::Vec3b>(10, 25), colour(seams.find(1)->color));
  EXPECT_EQ(overlay.at<cv::Vec3b>(30, 60), colour(seams.find(2)->color));
  EXPECT_EQ(overlay.at<cv::Vec3b>(30, 62), cv::Vec3b(255, 255, 255)) << "unpicked edge stays white";
  EXPECT_EQ(overlay.at<cv::Vec3b>(50, 50), cv::Vec3b(0, 0, 0));
  const cv::Mat black = renderOverlay(cv::Mat(), seams);
  EXPECT_EQ(black.at<cv::Vec3b>(10, 25), colour(seams.find(1)->color));
  EXPECT_EQ(black.at<cv::Vec3b>(30, 62), cv::Vec3b(0, 0, 0));
  cv::Mat colour_background(kSize, CV_8UC4, cv::Scalar(10, 20, 30, 40));
  EXPECT_EQ(renderOverlay(colour_background, seams).at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
  EXPECT_THROW((void)renderOverlay(cv::Mat(10, 10, CV_8UC1), seams), ContractError);
  // The background is not touched.
  EXPECT_EQ(scene.edges.at<uchar>(10, 25), 255);
}

}  // namespace
}  // namespace seampilot
