#include "seampilot/core/scene_synth.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "seampilot/core/rig_io.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

// ---------------------------------------------------------------------------------------
// Measuring seam centres in rendered images

using Polyline2 = std::vector<Eigen::Vector2d>;

// One image of one seam: its projected ground-truth centreline and where its corners and
// open ends are (no symmetric profile there).
struct ImagedSeam {
  Polyline2 points;
  std::vector<Eigen::Vector2d> exclusions;  // corners and open ends
  // Dark line: its two edges (the centreline offset by +-width / 2 on the plate), projected.
  // Along an image row the profile's centre is the mean of the edges' crossings, which for
  // a curved seam differs from the centreline's crossing by up to ~(w^2 / 8) tan^2(a) / R
  // (0.03 px for the arc at 45 deg): a property of measuring along rows, not of rendering.
  std::vector<Polyline2> edges;
};

// Where a polyline crosses scan line `line` (axis 0: row v = line, 1: column u = line),
// the crossing nearest `near`; false when none lies within `reach`.
bool crossingNear(const Polyline2& polyline, int axis, double line, double near, double reach, double& found) {
  const int fixed = axis == 0 ? 1 : 0;
  double best = reach;
  bool any = false;
  for (size_t k = 0; k + 1 < polyline.size(); ++k) {
    const Eigen::Vector2d& a = polyline[k];
    const Eigen::Vector2d& b = polyline[k + 1];
    if ((a[fixed] - line) * (b[fixed] - line) > 0 || a[fixed] == b[fixed]) continue;
    const double value = a[1 - fixed] + (line - a[fixed]) / (b[fixed] - a[fixed]) * (b[1 - fixed] - a[1 - fixed]);
    if (std::abs(value - near) < best) {
      best = std::abs(value - near);
      found = value;
      any = true;
    }
  }
  return any;
}

struct CentreStatistics {
  int measured = 0;
  double max_error = 0.0;
  double rms_error = 0.0;
};

// Across-seam profiles along image rows (seams within 45 deg of vertical) and columns
// (within 45 deg of horizontal), at every crossing of the projected centreline with a
// row / column. Dark line: the centroid of (background - I); step edge: the centroid of
// the finite differences, which for a box-filtered edge is exactly the edge position.
// A window is skipped where any other seam, another part of the same seam, the plate
// outline (`interference`) or a corner / end comes near it.
class CentreMeter {
 public:
  CentreMeter(const cv::Mat& image, bool step, double half_window)
      : image_(image), step_(step), half_window_(half_window) {}

  void addInterference(const Polyline2& polyline) { interference_.push_back(polyline); }

  CentreStatistics measure(const ImagedSeam& seam) const {
    CentreStatistics statistics;
    double sum2 = 0.0;
    const Polyline2& p = seam.points;
    std::vector<double> arc(p.size(), 0.0);
    for (size_t k = 1; k < p.size(); ++k) arc[k] = arc[k - 1] + (p[k] - p[k - 1]).norm();
    for (int axis = 0; axis < 2; ++axis) {  // 0: scan rows (v fixed), 1: scan columns (u fixed)
      const int fixed = axis == 0 ? 1 : 0;  // the coordinate that is constant on a scan line
      const int along = 1 - fixed;
      for (size_t k = 0; k + 1 < p.size(); ++k) {
        const Eigen::Vector2d d = p[k + 1] - p[k];
        if (std::abs(d[fixed]) < std::abs(d[along])) continue;  // handled by the other axis
        const double lo = std::min(p[k][fixed], p[k + 1][fixed]);
        const double hi = std::max(p[k][fixed], p[k + 1][fixed]);
        for (int line = static_cast<int>(std::ceil(lo)); line <= static_cast<int>(std::floor(hi)); ++line) {
          if (line == static_cast<int>(std::floor(hi)) && line == hi && hi == p[k + 1][fixed] && k + 2 < p.size()) {
            continue;  // a crossing exactly at a vertex: counted on the next segment
          }
          const double fraction = (line - p[k][fixed]) / d[fixed];
          const Eigen::Vector2d crossing = p[k] + fraction * d;
          const double crossing_arc = arc[k] + fraction * d.norm();
          double measured = 0.0;
          if (!usable(seam, crossing, crossing_arc, arc, axis)) continue;
          if (!centroid(crossing, axis, measured)) continue;
          double expected = crossing[along];
          if (!seam.edges.empty()) {
            double first = 0, second = 0;
            if (!crossingNear(seam.edges[0], axis, line, crossing[along], half_window_, first) ||
                !crossingNear(seam.edges[1], axis, line, crossing[along], half_window_, second)) {
              continue;
            }
            expected = 0.5 * (first + second);
          }
          const double error = measured - expected;
          ++statistics.measured;
          sum2 += error * error;
          statistics.max_error = std::max(statistics.max_error, std::abs(error));
        }
      }
    }
    if (statistics.measured > 0) statistics.rms_error = std::sqrt(sum2 / statistics.measured);
    return statistics;
  }

 private:
  bool usable(const ImagedSeam& seam, const Eigen::Vector2d& crossing, double crossing_arc,
              const std::vector<double>& arc, int axis) const {
    const double margin = 3.0;
    const Eigen::Vector2d direction = axis == 0 ? Eigen::Vector2d(1, 0) : Eigen::Vector2d(0, 1);
    const Eigen::Vector2d a = crossing - (half_window_ + 1.0) * direction;
    const Eigen::Vector2d b = crossing + (half_window_ + 1.0) * direction;
    if (a.minCoeff() < 1 || b.x() > image_.cols - 2 || b.y() > image_.rows - 2) return false;
    auto near_window = [&](const Eigen::Vector2d& point, double distance) {
      const Eigen::Vector2d ab = b - a;
      const double t = std::clamp((point - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      return (a + t * ab - point).norm() < distance;
    };
    for (const auto& excluded : seam.exclusions) {
      if ((excluded - crossing).norm() < half_window_ + 2 * margin) return false;
    }
    for (size_t j = 0; j < seam.points.size(); ++j) {
      if (std::abs(arc[j] - crossing_arc) < half_window_ * 1.5 + 2 * margin) continue;  // the seam itself
      if (near_window(seam.points[j], margin)) return false;
    }
    for (const auto& other : interference_) {  // other seams, other images of this one, the plate outline
      for (const auto& point : other) {
        if (near_window(point, margin)) return false;
      }
    }
    return true;
  }

  double at(int u, int v) const { return image_.at<float>(v, u); }

  bool centroid(const Eigen::Vector2d& crossing, int axis, double& measured) const {
    const int along = axis == 0 ? 0 : 1;
    const int centre = static_cast<int>(std::lround(crossing[along]));
    const int line = static_cast<int>(std::lround(crossing[1 - along]));
    const int h = static_cast<int>(std::ceil(half_window_));
    auto value = [&](int x) { return axis == 0 ? at(x, line) : at(line, x); };
    if (!step_) {
      // The plate level from both ends of the window; a disturbed window is skipped.
      if (std::abs(value(centre - h) - value(centre + h)) > 1e-3) return false;
      // A box-filtered line is the difference of two box-filtered edges; its centre is the
      // mean of the two edge positions, each the centroid of its lobe of finite differences
      // (exact for box filtering). The plain centroid of the profile is not: it carries a
      // sawtooth bias of a few hundredths of a pixel in the sub-pixel position.
      double rise = 0.0, rise_moment = 0.0, fall = 0.0, fall_moment = 0.0;
      for (int x = centre - h; x < centre + h; ++x) {
        const double difference = value(x) - value(x + 1);  // the line is dark: (B - I) rises first
        if (difference > 0) {
          rise += difference;
          rise_moment += difference * (x + 0.5);
        } else {
          fall -= difference;
          fall_moment -= difference * (x + 0.5);
        }
      }
      if (rise < 1.0 || std::abs(rise - fall) > 1e-3 * rise) return false;
      measured = 0.5 * (rise_moment / rise + fall_moment / fall);
      return true;
    }
    double sum = 0.0, moment = 0.0;
    for (int x = centre - h; x < centre + h; ++x) {
      const double difference = value(x + 1) - value(x);
      sum += difference;
      moment += difference * (x + 0.5);
    }
    // Flat on both sides: the first and last differences vanish.
    if (std::abs(value(centre - h + 1) - value(centre - h)) > 1e-3) return false;
    if (std::abs(value(centre + h) - value(centre + h - 1)) > 1e-3) return false;
    if (std::abs(sum) < 1.0) return false;
    measured = moment / sum;
    return true;
  }

  const cv::Mat& image_;
  bool step_;
  double half_window_;
  std::vector<Polyline2> interference_;
};

// The worst case over a test's scenes, printed so that the numbers show in the log.
struct Worst {
  double max_error = 0.0, rms_error = 0.0;
  int measured = 0;
  void add(const CentreStatistics& statistics) {
    max_error = std::max(max_error, statistics.max_error);
    rms_error = std::max(rms_error, statistics.rms_error);
    measured += statistics.measured;
  }
  void print(const char* what) const {
    std::printf("%s: %d profiles, worst max error %.4f px, worst rms %.4f px\n", what, measured, max_error, rms_error);
  }
};

SceneParameters flatScene(SeamShape shape, SeamStyle style, double distance = 400.0) {
  SceneParameters parameters;
  parameters.shape = shape;
  parameters.style = style;
  parameters.distance_mm = distance;
  parameters.texture.rms = 0.0;  // a flat plate: the profile is the seam's alone
  return parameters;
}

// Corners (turn > 10 deg) and open ends of a ground-truth seam, as indices into its points.
std::vector<size_t> exclusionIndices(const SeamGroundTruth& seam) {
  std::vector<size_t> indices;
  const size_t n = seam.points.size();
  if (!seam.closed) {
    indices.push_back(0);
    indices.push_back(n - 1);
  }
  for (int vertex : seam.vertex_indices) {
    const size_t i = static_cast<size_t>(vertex);
    if (!seam.closed && (i == 0 || i == n - 1)) continue;
    const Eigen::Vector3d before = seam.points[(i + n - 1) % n], after = seam.points[(i + 1) % n];
    const Eigen::Vector3d d1 = (seam.points[i] - before).normalized(), d2 = (after - seam.points[i]).normalized();
    if (std::acos(std::clamp(d1.dot(d2), -1.0, 1.0)) > 10.0 * M_PI / 180.0) indices.push_back(i);
  }
  return indices;
}

// The plate outline, densely, in the scene frame.
std::vector<Eigen::Vector3d> plateOutline(const Scene& scene) {
  std::vector<Eigen::Vector3d> outline;
  const Eigen::Vector2d corners[4] = {scene.plate_min,
                                      {scene.plate_max.x(), scene.plate_min.y()},
                                      scene.plate_max,
                                      {scene.plate_min.x(), scene.plate_max.y()}};
  for (int side = 0; side < 4; ++side) {
    for (int i = 0; i < 2000; ++i) {
      outline.push_back(scene.cameraPoint(corners[side] + (corners[(side + 1) % 4] - corners[side]) * (i / 2000.0)));
    }
  }
  return outline;
}

// A ground-truth seam offset sideways on the plate (the edge of a dark line), in the scene frame.
std::vector<Eigen::Vector3d> offsetOnPlate(const Scene& scene, const SeamGroundTruth& seam, double offset_mm) {
  const Isometry3 plate_from_camera = scene.camera_from_plate.inverse();
  std::vector<Eigen::Vector2d> plate;
  for (const auto& point : seam.points) plate.push_back((plate_from_camera * point).head<2>());
  std::vector<Eigen::Vector3d> offset;
  const size_t n = plate.size();
  for (size_t i = 0; i < n; ++i) {
    const size_t before = seam.closed ? (i + n - 1) % n : (i == 0 ? 0 : i - 1);
    const size_t after = seam.closed ? (i + 1) % n : std::min(n - 1, i + 1);
    const Eigen::Vector2d tangent = (plate[after] - plate[before]).normalized();
    offset.push_back(scene.cameraPoint(plate[i] + offset_mm * Eigen::Vector2d(-tangent.y(), tangent.x())));
  }
  return offset;
}

template <typename Project>
Polyline2 projectAll(const std::vector<Eigen::Vector3d>& points, Project project) {
  Polyline2 projected;
  for (const auto& point : points) projected.push_back(project(point));
  return projected;
}

// Measures every seam of `truth` in every view (a view: an image and a projection).
struct View {
  const cv::Mat* image;
  std::function<Eigen::Vector2d(const Eigen::Vector3d&)> project;
};

CentreStatistics measureScene(const Scene& scene, const GroundTruth& truth, const std::vector<View>& images,
                              const std::vector<View>& all_projections, bool step, int& seams_measured) {
  CentreStatistics total;
  double sum2 = 0.0;
  seams_measured = 0;
  // Everything that can disturb a window: each seam and the plate outline in every projection.
  std::vector<Polyline2> interference;
  for (const View& view : all_projections) {
    for (const auto& seam : truth.seams) interference.push_back(projectAll(seam.points, view.project));
    interference.push_back(projectAll(plateOutline(scene), view.project));
  }
  for (const View& view : images) {
    for (const auto& seam : truth.seams) {
      ImagedSeam imaged;
      imaged.points = projectAll(seam.points, view.project);
      for (size_t index : exclusionIndices(seam)) imaged.exclusions.push_back(imaged.points[index]);
      if (!step) {
        for (double side : {-1.0, 1.0}) {
          imaged.edges.push_back(projectAll(offsetOnPlate(scene, seam, side * seam.width_mm / 2), view.project));
        }
      }
      CentreMeter meter(*view.image, step, step ? 4.0 : 7.0);
      for (const auto& polyline : interference) {
        // Skip this very image of this seam (it is the one measured).
        if (polyline.size() == imaged.points.size() && (polyline.front() - imaged.points.front()).norm() < 1e-9)
          continue;
        meter.addInterference(polyline);
      }
      const CentreStatistics statistics = meter.measure(imaged);
      if (statistics.measured > 0) ++seams_measured;
      sum2 += statistics.rms_error * statistics.rms_error * statistics.measured;
      total.measured += statistics.measured;
      total.max_error = std::max(total.max_error, statistics.max_error);
    }
  }
  if (total.measured > 0) total.rms_error = std::sqrt(sum2 / total.measured);
  return total;
}

std::vector<View> psvsViews(const PsvsParameters& parameters, const cv::Mat* complex) {
  const PsvsModel model(parameters);
  auto left = [model](const Eigen::Vector3d& p) { return model.project(p)->left; };
  auto right = [model](const Eigen::Vector3d& p) { return model.project(p)->right; };
  return {{complex, left}, {complex, right}};
}

const std::vector<SeamShape> kAllShapes = {SeamShape::kStraight, SeamShape::kArc,       SeamShape::kPolyline,
                                           SeamShape::kSquare,   SeamShape::kTJunction, SeamShape::kWeld};

// ---------------------------------------------------------------------------------------
// Sampling and distortion

TEST(SceneSynthSampling, RotatedGridIsStratifiedWithDistinctRowsAndColumns) {
  for (int s : {1, 2, 3, 5, 8}) {
    const auto offsets = supersampleOffsets(s);
    ASSERT_EQ(offsets.size(), static_cast<size_t>(s * s));
    std::set<long> xs, ys, cells;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& o : offsets) {
      EXPECT_GT(o.x(), -0.5);
      EXPECT_LT(o.x(), 0.5);
      EXPECT_GT(o.y(), -0.5);
      EXPECT_LT(o.y(), 0.5);
      xs.insert(std::lround(o.x() * 1e9));
      ys.insert(std::lround(o.y() * 1e9));
      cells.insert(static_cast<long>(std::floor((o.x() + 0.5) * s)) * 100 +
                   static_cast<long>(std::floor((o.y() + 0.5) * s)));
      mean += o / (s * s);
    }
    EXPECT_EQ(xs.size(), static_cast<size_t>(s * s)) << "S = " << s;
    EXPECT_EQ(ys.size(), static_cast<size_t>(s * s));
    EXPECT_EQ(cells.size(), static_cast<size_t>(s * s)) << "one sample per cell";
    EXPECT_MATRIX_NEAR(mean, Eigen::Vector2d::Zero(), 1e-12);
  }
  EXPECT_THROW(supersampleOffsets(0), ContractError);
  EXPECT_THROW(supersampleOffsets(65), ContractError);
}

TEST(SceneSynthSampling, UndistortionMapInterpolatesRaysBelowAThousandthOfAPixel) {
  const StereoRig rig = makeSyntheticStereoRig();
  for (const PinholeCamera& camera : {rig.left, rig.right}) {
    const UndistortionMap map(camera);
    double worst = 0.0;
    for (int i = 0; i < 20000; ++i) {
      const Eigen::Vector2d pixel(test::uniform(-0.5, camera.width - 0.5), test::uniform(-0.5, camera.height - 0.5));
      const Eigen::Vector2d n = map.normalized(pixel.x(), pixel.y());
      const Eigen::Vector2d back = camera.project(Eigen::Vector3d(n.x(), n.y(), 1.0));
      worst = std::max(worst, (back - pixel).norm());
    }
    EXPECT_LT(worst, 1e-3) << "worst reprojection of an interpolated ray: " << worst << " px";
    // At a node the map is the Gauss-Newton inverse itself.
    const Eigen::Vector2d at_node = map.normalized(17.0, 33.0);
    EXPECT_MATRIX_NEAR(at_node, camera.unproject({17.0, 33.0}).head<2>(), 1e-14);
    EXPECT_THROW((void)map.normalized(-1.5, 10), ContractError);
    EXPECT_THROW((void)map.normalized(10, camera.height + 0.5), ContractError);
  }
}

// ---------------------------------------------------------------------------------------
// Geometric exactness of the rendering

TEST(SceneSynthAccuracy, DarkLineCentreMatchesProjectionInPsvsComplexImage) {
  Worst worst;
  for (auto [l, m] : {std::pair{0.0, 0.0}, std::pair{1.5, 2.5}}) {
    const PsvsParameters psvs = makeSyntheticPsvs(l, m);
    for (SeamShape shape : kAllShapes) {
      const Scene scene = makePresetScene(flatScene(shape, SeamStyle::kDarkLine));
      const GroundTruth truth = computeGroundTruth(scene);
      const cv::Mat complex = renderPsvsComplex(scene, psvs, RenderOptions{});
      const auto views = psvsViews(psvs, &complex);
      int seams = 0;
      const CentreStatistics statistics = measureScene(scene, truth, views, views, false, seams);
      SCOPED_TRACE(toString(shape) + " l " + std::to_string(l));
      EXPECT_EQ(seams, 2 * static_cast<int>(truth.seams.size())) << "every seam measured in both copies";
      EXPECT_GE(statistics.measured, 100 * static_cast<int>(truth.seams.size()));
      EXPECT_LE(statistics.max_error, 0.05) << "rms " << statistics.rms_error << " over " << statistics.measured;
      EXPECT_LE(statistics.rms_error, 0.02);
      worst.add(statistics);
    }
  }
  worst.print("PSVS complex image, dark lines");
}

TEST(SceneSynthAccuracy, DarkLineCentreMatchesProjectionThroughDistortedVergedRig) {
  Worst worst;
  const StereoRig rig = makeSyntheticStereoRig();
  const Isometry3 left_from_reference = stereoReferenceFromLeft(rig).inverse();
  for (SeamShape shape : kAllShapes) {
    const Scene scene = makePresetScene(flatScene(shape, SeamStyle::kDarkLine), left_from_reference);
    const GroundTruth truth = computeGroundTruth(scene);
    const StereoImages images = renderStereo(scene, rig, RenderOptions{});
    auto project_left = [rig](const Eigen::Vector3d& p) { return rig.left.project(p); };
    auto project_right = [rig](const Eigen::Vector3d& p) { return rig.right.project(rig.right_from_left * p); };
    int seams = 0;
    const CentreStatistics left_statistics =
        measureScene(scene, truth, {{&images.left, project_left}}, {{&images.left, project_left}}, false, seams);
    EXPECT_EQ(seams, static_cast<int>(truth.seams.size()));
    const CentreStatistics right_statistics =
        measureScene(scene, truth, {{&images.right, project_right}}, {{&images.right, project_right}}, false, seams);
    EXPECT_EQ(seams, static_cast<int>(truth.seams.size()));
    SCOPED_TRACE(toString(shape));
    for (const auto& statistics : {left_statistics, right_statistics}) {
      EXPECT_GE(statistics.measured, 100 * static_cast<int>(truth.seams.size()));
      EXPECT_LE(statistics.max_error, 0.05) << "rms " << statistics.rms_error << " over " << statistics.measured;
      EXPECT_LE(statistics.rms_error, 0.02);
      worst.add(statistics);
    }
  }
  worst.print("distorted verged stereo pair, dark lines");
}

TEST(SceneSynthAccuracy, StepEdgeGradientPeakMatchesProjectionInBothRigs) {
  Worst psvs_worst, stereo_worst;
  const PsvsParameters psvs = makeSyntheticPsvs(1.0, -1.5);
  const StereoRig rig = makeSyntheticStereoRig();
  const Isometry3 left_from_reference = stereoReferenceFromLeft(rig).inverse();
  for (SeamShape shape :
       {SeamShape::kStraight, SeamShape::kArc, SeamShape::kPolyline, SeamShape::kSquare, SeamShape::kWeld}) {
    SCOPED_TRACE(toString(shape));
    {
      const Scene scene = makePresetScene(flatScene(shape, SeamStyle::kStepEdge, 380.0));
      const GroundTruth truth = computeGroundTruth(scene);
      const cv::Mat complex = renderPsvsComplex(scene, psvs, RenderOptions{});
      const auto views = psvsViews(psvs, &complex);
      int seams = 0;
      const CentreStatistics statistics = measureScene(scene, truth, views, views, true, seams);
      EXPECT_EQ(seams, 2 * static_cast<int>(truth.seams.size()));
      EXPECT_GE(statistics.measured, 80 * static_cast<int>(truth.seams.size()));
      EXPECT_LE(statistics.max_error, 0.05) << "PSVS rms " << statistics.rms_error << " over " << statistics.measured;
      EXPECT_LE(statistics.rms_error, 0.02);
      psvs_worst.add(statistics);
    }
    {
      const Scene scene = makePresetScene(flatScene(shape, SeamStyle::kStepEdge, 420.0), left_from_reference);
      const GroundTruth truth = computeGroundTruth(scene);
      const StereoImages images = renderStereo(scene, rig, RenderOptions{});
      auto project_left = [rig](const Eigen::Vector3d& p) { return rig.left.project(p); };
      auto project_right = [rig](const Eigen::Vector3d& p) { return rig.right.project(rig.right_from_left * p); };
      for (const View& view : {View{&images.left, project_left}, View{&images.right, project_right}}) {
        int seams = 0;
        const CentreStatistics statistics = measureScene(scene, truth, {view}, {view}, true, seams);
        EXPECT_EQ(seams, static_cast<int>(truth.seams.size()));
        EXPECT_GE(statistics.measured, 80 * static_cast<int>(truth.seams.size()));
        EXPECT_LE(statistics.max_error, 0.05)
            << "stereo rms " << statistics.rms_error << " over " << statistics.measured;
        EXPECT_LE(statistics.rms_error, 0.02);
        stereo_worst.add(statistics);
      }
    }
  }
  psvs_worst.print("PSVS complex image (l, m != 0), step edges");
  stereo_worst.print("distorted verged stereo pair, step edges");
}

TEST(SceneSynthAccuracy, PlateLevelsAreExactAwayFromSeams) {
  SceneParameters parameters = flatScene(SeamShape::kSquare, SeamStyle::kStepEdge);
  parameters.tilt_deg = 0.0;
  parameters.spin_deg = 0.0;
  parameters.distance_mm = 400.0;
  const Scene scene = makePresetScene(parameters);
  const PsvsParameters psvs = makeSyntheticPsvs();
  const cv::Mat view = renderPsvsView(scene, psvs, PsvsView::kRight, RenderOptions{});
  const PsvsModel model(psvs);
  auto pixel = [&](double s, double t) {
    const Eigen::Vector2d uv = model.project(scene.cameraPoint({s, t}))->right;
    return view.at<float>(static_cast<int>(std::lround(uv.y())), static_cast<int>(std::lround(uv.x())));
  };
  // Inside the square: the positive side of a counter-clockwise (in s, t) loop.
  EXPECT_NEAR(pixel(0, 0), 150.0 + 30.0, 1e-4);
  EXPECT_NEAR(pixel(30, 0), 150.0 - 30.0, 1e-4);
  EXPECT_NEAR(pixel(-30, 25), 150.0 - 30.0, 1e-4);
  // Off the plate (|s| > 50): the background.
  EXPECT_NEAR(pixel(60, 0), 70.0, 1e-4);
}

TEST(SceneSynthAccuracy, PsvsComplexImageIsTheMeanOfTheVirtualViews) {
  for (auto [l, m] : {std::pair{0.0, 0.0}, std::pair{2.0, -1.0}}) {
    const PsvsParameters psvs = makeSyntheticPsvs(l, m);
    for (SeamStyle style : {SeamStyle::kDarkLine, SeamStyle::kStepEdge}) {
      SceneParameters parameters;
      parameters.style = style;
      const Scene scene = makePresetScene(parameters);
      RenderOptions options;
      if (style == SeamStyle::kStepEdge) {
        options.supersample = 3;  // and plain supersampling
        options.edge_refinement = 1;
      }
      const cv::Mat complex = toGrey8(renderPsvsComplex(scene, psvs, options));
      const cv::Mat left = toGrey8(renderPsvsView(scene, psvs, PsvsView::kLeft, options));
      const cv::Mat right = toGrey8(renderPsvsView(scene, psvs, PsvsView::kRight, options));
      cv::Mat mean;
      cv::addWeighted(left, 0.5, right, 0.5, 0.0, mean, CV_32F);
      cv::Mat complex32;
      complex.convertTo(complex32, CV_32F);
      double worst = 0.0;
      cv::minMaxLoc(cv::abs(complex32 - mean), nullptr, &worst);
      EXPECT_LE(worst, 1.0) << "l " << l << " style " << toString(style);
      // And the two views differ (the copies are apart), so the test means something.
      EXPECT_GT(cv::norm(left, right, cv::NORM_INF), 50.0);
    }
  }
}

// ---------------------------------------------------------------------------------------
// Ground truth

TEST(SceneSynthGroundTruth, PointsAreInFrontOfTheCamerasAndInsideTheImages) {
  for (SynthRig rig : {SynthRig::kPsvs, SynthRig::kStereo}) {
    for (SeamShape shape : kAllShapes) {
      for (SeamStyle style : {SeamStyle::kDarkLine, SeamStyle::kStepEdge}) {
        if (style == SeamStyle::kStepEdge && shape == SeamShape::kTJunction) continue;
        for (double distance : {350.0, 400.0, 450.0}) {
          for (double tilt : {-30.0, 0.0, 30.0}) {
            SynthesisOptions options;
            options.rig = rig;
            options.scene.shape = shape;
            options.scene.style = style;
            options.scene.distance_mm = distance;
            options.scene.tilt_deg = tilt;
            if (rig == SynthRig::kPsvs) {
              options.l_mm = 2.0;
              options.m_mm = 1.0;
            }
            // The geometry of synthesize() without the rendering.
            SynthesizedScene scene;
            Isometry3 camera_from_reference = Isometry3::Identity();
            if (rig == SynthRig::kPsvs) {
              scene.psvs = makeSyntheticPsvs(options.l_mm, options.m_mm);
            } else {
              scene.stereo = makeSyntheticStereoRig(options.toe_in_deg);
              camera_from_reference = stereoReferenceFromLeft(*scene.stereo).inverse();
            }
            scene.ground_truth = computeGroundTruth(makePresetScene(options.scene, camera_from_reference));
            scene.points_outside_images = countPointsOutsideImages(scene);
            SCOPED_TRACE(toString(rig) + " " + toString(shape) + " " + toString(style) + " " +
                         std::to_string(distance) + " tilt " + std::to_string(tilt));
            EXPECT_EQ(scene.points_outside_images, 0);
            for (const auto& seam : scene.ground_truth.seams) {
              for (const auto& point : seam.points) {
                ASSERT_GT(point.z(), 100.0);
                if (scene.stereo) {
                  ASSERT_GT((scene.stereo->right_from_left * point).z(), 100.0);
                } else {
                  const PsvsModel model(*scene.psvs);
                  ASSERT_GT((point - model.leftCentre()).z(), 100.0);
                  ASSERT_GT((point - model.rightCentre()).z(), 100.0);
                }
              }
            }
          }
        }
      }
    }
  }
}

TEST(SceneSynthGroundTruth, DenseCentrelineWithExactVerticesOnThePlate) {
  SceneParameters parameters;
  parameters.shape = SeamShape::kPolyline;
  const Scene scene = makePresetScene(parameters);
  const GroundTruth truth = computeGroundTruth(scene, 0.1);
  ASSERT_EQ(truth.seams.size(), 1u);
  const SeamGroundTruth& seam = truth.seams[0];
  const SceneSeam& source = scene.seams[0];
  ASSERT_EQ(seam.vertex_indices.size(), source.points.size());
  for (size_t i = 0; i < source.points.size(); ++i) {
    EXPECT_MATRIX_NEAR(seam.points[static_cast<size_t>(seam.vertex_indices[i])], scene.cameraPoint(source.points[i]),
                       1e-12);
  }
  double length = 0.0;
  for (size_t i = 1; i < seam.points.size(); ++i) {
    const double step = (seam.points[i] - seam.points[i - 1]).norm();
    EXPECT_LE(step, 0.1 + 1e-9);
    EXPECT_GT(step, 0.05);
    length += step;
  }
  double expected_length = 0.0;
  for (size_t i = 1; i < source.points.size(); ++i) expected_length += (source.points[i] - source.points[i - 1]).norm();
  EXPECT_NEAR(length, expected_length, 1e-9);
  // Every point lies on the plate plane, in plate coordinates within the polyline's box.
  const Isometry3 plate_from_camera = scene.camera_from_plate.inverse();
  for (const auto& point : seam.points) EXPECT_NEAR((plate_from_camera * point).z(), 0.0, 1e-9);
  EXPECT_EQ(seam.width_mm, 1.5);
  EXPECT_FALSE(seam.closed);
  EXPECT_EQ(seam.colour, source.colour);
}

TEST(SceneSynthGroundTruth, ClosedSquareAndClippedStepEdges) {
  SceneParameters parameters;
  parameters.shape = SeamShape::kSquare;
  const GroundTruth square = computeGroundTruth(makePresetScene(parameters));
  ASSERT_EQ(square.seams.size(), 1u);
  EXPECT_TRUE(square.seams[0].closed);
  EXPECT_EQ(square.seams[0].points.size(), 1200u) << "4 x 30 mm at 0.1 mm, first point not repeated";
  EXPECT_EQ(square.seams[0].vertex_indices, (std::vector<int>{0, 300, 600, 900}));
  double perimeter = 0;
  const auto& p = square.seams[0].points;
  for (size_t i = 0; i < p.size(); ++i) perimeter += (p[(i + 1) % p.size()] - p[i]).norm();
  EXPECT_NEAR(perimeter, 120.0, 1e-9);

  // An open step edge ends where it crosses the plate edge (t = +-30 mm).
  parameters.shape = SeamShape::kStraight;
  parameters.style = SeamStyle::kStepEdge;
  const Scene scene = makePresetScene(parameters);
  const GroundTruth step = computeGroundTruth(scene);
  const Isometry3 plate_from_camera = scene.camera_from_plate.inverse();
  EXPECT_NEAR((plate_from_camera * step.seams[0].points.front()).y(), -30.0, 1e-9);
  EXPECT_NEAR((plate_from_camera * step.seams[0].points.back()).y(), 30.0, 1e-9);
  EXPECT_EQ(step.seams[0].width_mm, 0.0);
  EXPECT_EQ(step.seams[0].style, SeamStyle::kStepEdge);
}

TEST(SceneSynthGroundTruth, PresetsHaveTheDocumentedSeams) {
  auto count = [](SeamShape shape) {
    SceneParameters parameters;
    parameters.shape = shape;
    return makePresetScene(parameters).seams.size();
  };
  EXPECT_EQ(count(SeamShape::kStraight), 1u);
  EXPECT_EQ(count(SeamShape::kArc), 1u);
  EXPECT_EQ(count(SeamShape::kPolyline), 1u);
  EXPECT_EQ(count(SeamShape::kSquare), 1u);
  EXPECT_EQ(count(SeamShape::kTJunction), 2u);
  EXPECT_EQ(count(SeamShape::kWeld), 3u);
  // The T: the stem starts on the bar's centreline.
  SceneParameters parameters;
  parameters.shape = SeamShape::kTJunction;
  const Scene t = makePresetScene(parameters);
  const Eigen::Vector2d a = t.seams[0].points.front(), b = t.seams[0].points.back(), stem = t.seams[1].points.front();
  EXPECT_NEAR(std::abs((b - a).x() * (stem - a).y() - (b - a).y() * (stem - a).x()), 0.0, 1e-12);
  // Plate distance and tilt as asked: the plate origin at 400 mm on the axis, normal tilted 25 deg.
  EXPECT_MATRIX_NEAR(t.camera_from_plate.translation(), Eigen::Vector3d(0, 0, 400), 1e-12);
  EXPECT_NEAR(std::acos(t.camera_from_plate.linear().col(2).z()) * 180 / M_PI, 25.0, 1e-9);
}

TEST(SceneSynthGroundTruth, FileRoundTripsAndNamesProblems) {
  SceneParameters parameters;
  const GroundTruth truth = computeGroundTruth(makePresetScene(parameters));
  const auto file = test::tempDir() / "ground_truth.yml";
  GroundTruth with_command = truth;
  with_command.command_line = "seampilot-cli synth --rig psvs";
  ASSERT_TRUE(writeGroundTruth(file, with_command));
  const auto back = readGroundTruth(file);
  ASSERT_TRUE(back) << back.message();
  EXPECT_EQ(back->frame, truth.frame);
  EXPECT_EQ(back->command_line, with_command.command_line);
  EXPECT_MATRIX_NEAR(back->camera_from_plate.matrix(), truth.camera_from_plate.matrix(), 1e-12);
  ASSERT_EQ(back->seams.size(), truth.seams.size());
  for (size_t k = 0; k < truth.seams.size(); ++k) {
    const auto& a = truth.seams[k];
    const auto& b = back->seams[k];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.style, b.style);
    EXPECT_EQ(a.width_mm, b.width_mm);
    EXPECT_EQ(a.closed, b.closed);
    EXPECT_EQ(a.colour, b.colour);
    EXPECT_EQ(a.vertex_indices, b.vertex_indices);
    ASSERT_EQ(a.points.size(), b.points.size());
    for (size_t i = 0; i < a.points.size(); ++i) ASSERT_TRUE(test::matricesNear(a.points[i], b.points[i], 1e-9));
  }

  auto expectError = [&](const std::string& text, const std::string& expected) {
    const auto bad = test::tempDir() / "bad.yml";
    std::ofstream(bad) << text;
    const auto result = readGroundTruth(bad);
    ASSERT_FALSE(result) << text;
    EXPECT_THAT(result.message(), HasSubstr(expected));
    EXPECT_THAT(result.message(), HasSubstr("bad.yml"));
  };
  const std::string header =
      "%YAML:1.0\n---\nformat: \"seampilot-ground-truth\"\nversion: 1\n"
      "camera_from_plate: !!opencv-matrix\n   rows: 4\n   cols: 4\n   dt: d\n"
      "   data: [ 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 400., 0., 0., 0., 1. ]\n";
  const std::string points =
      "      points: !!opencv-matrix\n         rows: 2\n         cols: 3\n         dt: d\n"
      "         data: [ 0., 0., 400., 1., 0., 400. ]\n";
  expectError(header, "seams");
  expectError(header + "seams:\n   - { id: 1, style: line, width_mm: 1.5, closed: 0 }\n", "seams[0].points");
  expectError(header + "seams:\n   -\n      id: 1\n      style: curve\n      width_mm: 1.5\n      closed: 0\n" + points,
              "seams[0].style");
  expectError(header + "seams:\n   -\n      id: 1\n      style: line\n      width_mm: 1.5\n      closed: 2\n" + points,
              "seams[0].closed");
  expectError(header + "seams:\n   -\n      id: 1\n      style: line\n      width_mm: 1.5\n      closed: 0\n" + points +
                  "   -\n      id: 1\n      style: line\n      width_mm: 1.5\n      closed: 0\n" + points,
              "seams[1].id");
  expectError(header + "seams:\n   -\n      id: 1\n      style: line\n      width_mm: 1.5\n      closed: 0\n" +
                  "      points: !!opencv-matrix\n         rows: 2\n         cols: 2\n         dt: d\n"
                  "         data: [ 0., 0., 1., 0. ]\n",
              "seams[0].points");
  expectError(std::string("%YAML:1.0\n---\nformat: \"something else\"\n"), "format");
  const auto missing = readGroundTruth(test::tempDir() / "nothing.yml");
  ASSERT_FALSE(missing);
  EXPECT_THAT(missing.message(), HasSubstr("nothing.yml"));
}

// ---------------------------------------------------------------------------------------
// Texture, noise, determinism, speed

TEST(SceneSynthRendering, TextureHasTheRequestedMeanAndRms) {
  SceneParameters parameters;
  parameters.shape = SeamShape::kStraight;
  parameters.tilt_deg = 0.0;
  parameters.distance_mm = 500.0;  // 0.5 mm per pixel: the 2-10 mm waves are well sampled
  parameters.texture.mean = 150.0;
  parameters.texture.rms = 15.0;
  const Scene scene = makePresetScene(parameters);
  PinholeCamera camera = psvsVirtualCamera(makeSyntheticPsvs(), PsvsView::kRight);
  camera.cx = 256.0;
  const cv::Mat image = SceneRenderer(scene).render(camera, Isometry3::Identity(), RenderOptions{});
  // On the plate (+-120 mm: rows 16..496) and away from the seam down the middle.
  cv::Mat texture = image(cv::Rect(0, 100, 200, 312));
  cv::Scalar mean, deviation;
  cv::meanStdDev(texture, mean, deviation);
  EXPECT_NEAR(mean[0], 150.0, 2.0);
  EXPECT_NEAR(deviation[0], 15.0, 3.0);
  double low = 0, high = 0;
  cv::minMaxLoc(texture, &low, &high);
  EXPECT_GE(low, 150.0 - 4 * 15.0 * 1.0 - 1e-3);  // the sum of 8 waves stays within sqrt(16) * rms
  EXPECT_LE(high, 150.0 + 4 * 15.0 + 1e-3);
  // Band-limited: a wave of wavelength L changes by at most 2 pi d / L of its amplitude
  // between pixels d = 0.5 mm apart, so the RMS difference of neighbours along a row is at
  // most 2 pi (0.5 / 2) * 15 = 23.6; and it varies along rows (what dense stereo matches).
  const cv::Mat difference = texture(cv::Rect(1, 0, 199, 312)) - texture(cv::Rect(0, 0, 199, 312));
  const double difference_rms = cv::norm(difference, cv::NORM_L2) / std::sqrt(static_cast<double>(difference.total()));
  EXPECT_LT(difference_rms, 2 * M_PI * (0.5 / 2.0) * 15.0);
  EXPECT_GT(difference_rms, 3.0);
}

TEST(SceneSynthRendering, DeterministicForASeedAndDifferentAcrossSeeds) {
  SynthesisOptions options;
  options.render.noise_sigma = 2.0;
  options.render.supersample = 2;
  const SynthesizedScene a = synthesize(options);
  const SynthesizedScene b = synthesize(options);
  EXPECT_EQ(cv::norm(a.complex, b.complex, cv::NORM_INF), 0.0);
  SynthesisOptions other = options;
  other.scene.texture.seed = 2;
  EXPECT_GT(cv::norm(a.complex, synthesize(other).complex, cv::NORM_INF), 10.0);
  SynthesisOptions other_noise = options;
  other_noise.render.noise_seed = 7;
  const cv::Mat noise_difference = a.complex - synthesize(other_noise).complex;
  cv::Scalar mean, deviation;
  cv::meanStdDev(noise_difference, mean, deviation);
  EXPECT_NEAR(deviation[0], 2.0 * std::sqrt(2.0), 0.1) << "independent N(0, 2^2) noise";
  // Stereo: the same, and the two images get different noise.
  options.rig = SynthRig::kStereo;
  const SynthesizedScene c = synthesize(options);
  const SynthesizedScene d = synthesize(options);
  EXPECT_EQ(cv::norm(c.left, d.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(c.right, d.right, cv::NORM_INF), 0.0);
  options.render.noise_sigma = 0.0;
  const SynthesizedScene clean = synthesize(options);
  cv::Mat left_noise = c.left - clean.left, right_noise = c.right - clean.right;
  EXPECT_GT(cv::norm(left_noise, right_noise, cv::NORM_INF), 1.0);
}

TEST(SceneSynthRendering, SixteenBitConversionKeepsTheFullRange) {
  cv::Mat image = (cv::Mat_<float>(1, 4) << -3.0f, 0.0f, 127.5f, 300.0f);
  const cv::Mat grey16 = toGrey16(image);
  EXPECT_EQ(grey16.type(), CV_16U);
  EXPECT_EQ(grey16.at<uint16_t>(0, 0), 0);
  EXPECT_EQ(grey16.at<uint16_t>(0, 2), 32768);  // 127.5 * 257 = 32767.5, rounded to even
  EXPECT_EQ(grey16.at<uint16_t>(0, 3), 65535);
  const cv::Mat grey8 = toGrey8(image);
  EXPECT_EQ(grey8.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(grey8.at<uint8_t>(0, 3), 255);
  EXPECT_THROW(toGrey8(cv::Mat(2, 2, CV_8U)), ContractError);
}

// Timed by BM_RenderPsvsComplexWeld512 (tests/benchmarks); here the render is run and its
// CPU time printed, not asserted (the machines are noisy: 972 ms of a 1 s bound was seen).
TEST(SceneSynthRendering, PsvsComplexImageRenders) {
  SceneParameters parameters;  // the weld scene on a textured plate that fills the view
  const Scene scene = makePresetScene(parameters);
  const PsvsParameters psvs = makeSyntheticPsvs();
  // CPU time summed over the threads: a bound that holds on a busy machine too (the wall time
  // on an idle 2-core machine is about half of it).
  double best_cpu = 1e9, best_wall = 1e9;
  for (int run = 0; run < 3; ++run) {
    const std::clock_t cpu_start = std::clock();
    const auto start = std::chrono::steady_clock::now();
    const cv::Mat complex = renderPsvsComplex(scene, psvs, RenderOptions{});
    best_wall = std::min(best_wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    best_cpu = std::min(best_cpu, static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    ASSERT_EQ(complex.size(), cv::Size(512, 512));
  }
  RecordProperty("psvs_complex_512_s5_cpu_ms", std::to_string(best_cpu * 1e3));
  std::printf("PSVS complex 512x512, S = 5, k = 4: %.0f ms CPU, %.0f ms wall (best of 3)\n", best_cpu * 1e3,
              best_wall * 1e3);
}

// ---------------------------------------------------------------------------------------
// Bad parameters

Scene validScene() {
  Scene scene;
  scene.camera_from_plate.translation() = Eigen::Vector3d(0, 0, 400);
  SceneSeam seam;
  seam.points = {{0, -10}, {0, 10}};
  scene.seams.push_back(seam);
  return scene;
}

void expectInvalid(const Scene& scene, const std::string& expected) {
  const Status status = scene.validate();
  ASSERT_FALSE(status) << "expected: " << expected;
  EXPECT_THAT(status.message(), HasSubstr(expected));
  EXPECT_THROW(SceneRenderer{scene}, ContractError);
  EXPECT_THROW(computeGroundTruth(scene), ContractError);
}

TEST(SceneSynthErrors, SceneValidationNamesTheProblem) {
  ASSERT_TRUE(validScene().validate());
  {
    Scene s = validScene();
    s.camera_from_plate.linear() *= 1.1;
    expectInvalid(s, "camera_from_plate");
  }
  {
    Scene s = validScene();
    s.plate_max.x() = s.plate_min.x();
    expectInvalid(s, "plate rectangle");
  }
  {
    Scene s = validScene();
    s.seams.push_back(s.seams[0]);
    expectInvalid(s, "seam 1: id used twice");
  }
  {
    Scene s = validScene();
    s.seams[0].points.pop_back();
    expectInvalid(s, "seam 1: points: 1 given");
  }
  {
    Scene s = validScene();
    s.seams[0].points[1] = s.seams[0].points[0];
    expectInvalid(s, "zero length");
  }
  {
    Scene s = validScene();
    s.seams[0].points = {{0, 0}, {10, 0}, {0, 0.0001}};
    expectInvalid(s, "turns back");
  }
  {
    Scene s = validScene();
    s.seams[0].points[0].x() = std::nan("");
    expectInvalid(s, "not finite");
  }
  {
    Scene s = validScene();
    s.seams[0].width_mm = 0.0;
    expectInvalid(s, "width_mm");
  }
  {
    Scene s = validScene();
    s.seams[0].points[1] = {0, 500};
    expectInvalid(s, "off the plate");
  }
  {
    Scene s = validScene();
    s.seams[0].colour = "red";
    expectInvalid(s, "colour");
  }
  {
    Scene s = validScene();
    s.seams[0].closed = true;
    expectInvalid(s, "at least 3");
  }
  {
    Scene s = validScene();  // an open step edge that ends inside the plate
    s.seams[0].style = SeamStyle::kStepEdge;
    expectInvalid(s, "must cross the plate");
  }
  {
    Scene s = validScene();  // in and out of the plate twice
    s.plate_min = {-20, -20};
    s.plate_max = {20, 20};
    s.seams[0].style = SeamStyle::kStepEdge;
    s.seams[0].points = {{-30, -30}, {0, 0}, {30, -30}, {40, 0}, {0, 10}, {-30, 30}};
    expectInvalid(s, "one piece");
  }
  {
    Scene s = validScene();  // a closed step edge that crosses itself (a bow tie)
    s.seams[0].style = SeamStyle::kStepEdge;
    s.seams[0].closed = true;
    s.seams[0].points = {{-10, -10}, {10, 10}, {10, -10}, {-10, 10}};
    expectInvalid(s, "cross itself");
  }
  {
    Scene s = validScene();
    s.seams[0].style = SeamStyle::kStepEdge;
    s.seams[0].points = {{0, -200}, {0, 200}};
    s.seams[0].step_contrast = 0.0;
    expectInvalid(s, "step_contrast");
  }
  {
    Scene s = validScene();
    s.texture.min_wavelength_mm = 0.0;
    expectInvalid(s, "min_wavelength_mm");
  }
  {
    Scene s = validScene();
    s.texture.max_wavelength_mm = 1.0;
    expectInvalid(s, "max_wavelength_mm");
  }
  {
    Scene s = validScene();
    s.texture.components = 0;
    expectInvalid(s, "components");
  }
  {
    Scene s = validScene();
    s.texture.rms = -1.0;
    expectInvalid(s, "rms");
  }
}

TEST(SceneSynthErrors, ParametersAndOptionsNameTheField) {
  auto expectBad = [](SceneParameters parameters, const std::string& expected) {
    const Status status = parameters.validate();
    ASSERT_FALSE(status) << expected;
    EXPECT_THAT(status.message(), HasSubstr(expected));
    EXPECT_THROW(makePresetScene(parameters), ContractError);
  };
  SceneParameters p;
  ASSERT_TRUE(p.validate());
  p.distance_mm = -1;
  expectBad(p, "distance_mm");
  p = {};
  p.tilt_deg = 85;
  expectBad(p, "tilt_deg");
  p = {};
  p.line_width_mm = 0;
  expectBad(p, "line_width_mm");
  p = {};
  p.line_intensity = 300;
  expectBad(p, "line_intensity");
  p = {};
  p.step_contrast = 0;
  expectBad(p, "step_contrast");
  p = {};
  p.background_intensity = -5;
  expectBad(p, "background_intensity");
  p = {};
  p.shape = SeamShape::kTJunction;
  p.style = SeamStyle::kStepEdge;
  expectBad(p, "not available for shape tjunction");

  RenderOptions options;
  options.supersample = 0;
  EXPECT_THAT(options.validate().message(), HasSubstr("supersample"));
  const Scene scene = makePresetScene(SceneParameters{});
  EXPECT_THROW(renderPsvsComplex(scene, makeSyntheticPsvs(), options), ContractError);
  options.supersample = 5;
  options.noise_sigma = -1;
  EXPECT_THAT(options.validate().message(), HasSubstr("noise_sigma"));
  EXPECT_THROW(renderPsvsView(scene, makeSyntheticPsvs(), PsvsView::kLeft, options), ContractError);
  PsvsParameters bad_psvs = makeSyntheticPsvs();
  bad_psvs.a_u = 0;
  EXPECT_THROW(renderPsvsComplex(scene, bad_psvs, RenderOptions{}), ContractError);
  StereoRig bad_rig = makeSyntheticStereoRig();
  bad_rig.right.width = 320;
  EXPECT_THROW(renderStereo(scene, bad_rig, RenderOptions{}), ContractError);

  SynthesisOptions synthesis;
  synthesis.rig = SynthRig::kStereo;
  synthesis.l_mm = 1.0;
  EXPECT_THAT(synthesis.validate().message(), HasSubstr("only to a PSVS"));
  EXPECT_THROW(synthesize(synthesis), ContractError);
  synthesis = {};
  synthesis.bit_depth = 12;
  EXPECT_THAT(synthesis.validate().message(), HasSubstr("bit_depth"));
  synthesis = {};
  synthesis.m_mm = -90;
  EXPECT_THAT(synthesis.validate().message(), HasSubstr("m"));

  EXPECT_FALSE(seamShapeFromString("circle"));
  EXPECT_THAT(seamShapeFromString("circle").message(), HasSubstr("circle"));
  EXPECT_FALSE(seamStyleFromString("dotted"));
  EXPECT_EQ(*seamShapeFromString("tjunction"), SeamShape::kTJunction);
  EXPECT_EQ(*seamStyleFromString("step"), SeamStyle::kStepEdge);
}

// ---------------------------------------------------------------------------------------
// Whole scenes on disk

TEST(SceneSynthFiles, WritesEveryFileOfEachRigAndTheyReadBack) {
  for (SynthRig rig : {SynthRig::kPsvs, SynthRig::kStereo}) {
    SynthesisOptions options;
    options.rig = rig;
    options.render.supersample = 2;
    const SynthesizedScene scene = synthesize(options);
    const auto folder = test::tempDir() / toString(rig) / "nested";
    ASSERT_TRUE(writeSynthesizedScene(folder, scene));
    std::vector<std::string> expected = {"handeye.yml", "flange.yml", "ground_truth.yml"};
    if (rig == SynthRig::kPsvs) {
      expected.insert(expected.end(), {"complex.png", "psvs.yml"});
    } else {
      expected.insert(expected.end(), {"left.png", "right.png", "intrinsics.yml", "extrinsics.yml"});
    }
    std::set<std::string> present;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) present.insert(entry.path().filename());
    EXPECT_EQ(present, std::set<std::string>(expected.begin(), expected.end()));
    const auto truth = readGroundTruth(folder / "ground_truth.yml");
    ASSERT_TRUE(truth) << truth.message();
    EXPECT_EQ(truth->seams.size(), 3u);
    const auto hand_eye = readHandEye(folder / "handeye.yml");
    ASSERT_TRUE(hand_eye) << hand_eye.message();
    EXPECT_MATRIX_NEAR(hand_eye->matrix(), syntheticFlangeFromCamera().matrix(), 1e-9);
    EXPECT_NEAR(hand_eye->translation().norm(), 100.0, 10.0);
    const auto flange = readFlangePose(folder / "flange.yml");
    ASSERT_TRUE(flange) << flange.message();
    EXPECT_LT(flange->linear().col(2).z(), -0.99) << "approach axis down at the table";
    if (rig == SynthRig::kPsvs) {
      const auto psvs = readPsvsRig(folder / "psvs.yml");
      ASSERT_TRUE(psvs) << psvs.message();
      EXPECT_EQ(psvs->u_l0, 262.0);
      const cv::Mat image = cv::imread((folder / "complex.png").string(), cv::IMREAD_UNCHANGED);
      EXPECT_EQ(image.type(), CV_8U);
      EXPECT_EQ(image.size(), cv::Size(512, 512));
      EXPECT_EQ(cv::norm(image, toGrey8(scene.complex), cv::NORM_INF), 0.0);
    } else {
      const auto stereo = readStereoRig(folder);
      ASSERT_TRUE(stereo) << stereo.message();
      EXPECT_MATRIX_NEAR(stereo->right_from_left.matrix(), scene.stereo->right_from_left.matrix(), 1e-9);
      EXPECT_NEAR(stereo->left.distortion[0], -0.08, 1e-12);
      const cv::Mat left = cv::imread((folder / "left.png").string(), cv::IMREAD_UNCHANGED);
      EXPECT_EQ(left.size(), cv::Size(640, 512));
    }
  }
}

TEST(SceneSynthFiles, SixteenBitImagesAndAnUnwritableFolder) {
  SynthesisOptions options;
  options.render.supersample = 1;
  options.bit_depth = 16;
  const SynthesizedScene scene = synthesize(options);
  const auto folder = test::tempDir() / "sixteen";
  ASSERT_TRUE(writeSynthesizedScene(folder, scene));
  const cv::Mat image = cv::imread((folder / "complex.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.type(), CV_16U);
  // A folder that cannot be made: a regular file stands where its parent should be.
  const auto blocker = test::tempDir() / "blocker";
  std::ofstream(blocker) << "not a folder";
  const Status status = writeSynthesizedScene(blocker / "out", scene);
  ASSERT_FALSE(status);
  EXPECT_THAT(status.message(), HasSubstr((blocker / "out").string()));
}

}  // namespace
}  // namespace seampilot
