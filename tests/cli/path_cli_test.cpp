// seampilot-cli path end to end on synthesized scenes: the written path against the
// scene's ground truth, and every failure the issue lists (exit code, message, no file).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "cli_runner.h"
#include "core/scene_fixtures.h"
#include "seampilot/cli/cli.h"
#include "seampilot/core/psvs.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "seampilot/core/weld_path.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

using test::CliRun;
CliRun cli(const std::vector<std::string>& args) {
  return test::runCli(args);
}

std::vector<std::array<double, 6>> readTextPath(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::array<double, 6>> rows;
  std::array<double, 6> row{};
  while (in >> row[0] >> row[1] >> row[2] >> row[3] >> row[4] >> row[5]) rows.push_back(row);
  return rows;
}

std::string pipelineFile() {
  return (test::sourceDir() / "config/pipelines/dark_line_centre.yml").string();
}

class PathCli : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_dir_ = test::tempDir() / "scene";
    const CliRun synth = cli({"synth", "--rig", "psvs", "--shape", "weld", "--out", scene_dir_.string()});
    ASSERT_EQ(synth.code, 0) << synth.err;
    auto truth = readGroundTruth(scene_dir_ / "ground_truth.yml");
    ASSERT_TRUE(truth) << truth.message();
    truth_ = *truth;
    auto rig = readPsvsRig(scene_dir_ / "psvs.yml");
    ASSERT_TRUE(rig);
    const PsvsModel model(*rig);
    for (const auto& seam : truth_.seams) {
      const auto pixels = model.project(seam.points[seam.points.size() / 2]);
      clicks_.push_back(std::to_string(static_cast<int>(std::lround(pixels->right.x()))) + "," +
                        std::to_string(static_cast<int>(std::lround(pixels->right.y()))));
    }
  }

  std::vector<std::string> baseArgs(const std::filesystem::path& out) const {
    std::vector<std::string> args{"path",
                                  "--rig",
                                  (scene_dir_ / "psvs.yml").string(),
                                  "--complex",
                                  (scene_dir_ / "complex.png").string(),
                                  "--pipeline",
                                  pipelineFile(),
                                  "--points",
                                  "50",
                                  "--out",
                                  out.string()};
    for (const auto& click : clicks_) {
      args.push_back("--seam");
      args.push_back(click);
    }
    return args;
  }

  std::filesystem::path scene_dir_;
  GroundTruth truth_;
  std::vector<std::string> clicks_;
};

struct SeamCheck {
  double rms = 0, max = 0;
  bool ordered = false;
  double uncovered_start_mm = 0, uncovered_end_mm = 0;
  double worst_spacing_error = 0;  // relative, steps not spanning a corner
};

// Checks the written points of every seam against its ground truth.
std::vector<SeamCheck> checkPath(const std::vector<std::array<double, 6>>& rows, const GroundTruth& truth, size_t n) {
  std::vector<SeamCheck> checks;
  for (size_t s = 0; s < truth.seams.size(); ++s) {
    const auto& seam = truth.seams[s];
    SeamCheck check;
    std::vector<size_t> nearest_index;
    double sum_squared = 0;
    for (size_t i = 0; i < n; ++i) {
      const auto& row = rows[s * n + i];
      const Eigen::Vector3d point(row[0], row[1], row[2]);
      const double distance = test::distanceToPolyline(point, seam.points, seam.closed);
      sum_squared += distance * distance;
      check.max = std::max(check.max, distance);
      size_t nearest = 0;
      for (size_t k = 1; k < seam.points.size(); ++k) {
        if ((seam.points[k] - point).norm() < (seam.points[nearest] - point).norm()) nearest = k;
      }
      nearest_index.push_back(nearest);
    }
    check.rms = std::sqrt(sum_squared / n);
    check.ordered = std::is_sorted(nearest_index.begin(), nearest_index.end()) ||
                    std::is_sorted(nearest_index.rbegin(), nearest_index.rend());
    const size_t first = std::min(nearest_index.front(), nearest_index.back());
    const size_t last = std::max(nearest_index.front(), nearest_index.back());
    for (size_t k = 1; k <= first; ++k) check.uncovered_start_mm += (seam.points[k] - seam.points[k - 1]).norm();
    for (size_t k = last + 1; k < seam.points.size(); ++k)
      check.uncovered_end_mm += (seam.points[k] - seam.points[k - 1]).norm();
    // Equal spacing by 3D arc length: chords equal the step except across a corner.
    std::vector<double> steps;
    std::vector<bool> spans_corner;
    for (size_t i = 1; i < n; ++i) {
      const auto& a = rows[s * n + i - 1];
      const auto& b = rows[s * n + i];
      steps.push_back(std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]));
      const auto [lo, hi] = std::minmax(nearest_index[i - 1], nearest_index[i]);
      bool corner = false;
      for (int vertex : seam.vertex_indices)
        corner = corner || (vertex > static_cast<int>(lo) && vertex < static_cast<int>(hi));
      spans_corner.push_back(corner);
    }
    const double mean = std::accumulate(steps.begin(), steps.end(), 0.0) / steps.size();
    for (size_t i = 0; i < steps.size(); ++i) {
      if (!spans_corner[i])
        check.worst_spacing_error = std::max(check.worst_spacing_error, std::abs(steps[i] - mean) / mean);
    }
    checks.push_back(check);
  }
  return checks;
}

TEST_F(PathCli, PsvsPathInOrderEquallySpacedEndToEnd) {
  const auto out = test::tempDir() / "path.txt";
  auto args = baseArgs(out);
  args.insert(args.end(), {"--overlay", (test::tempDir() / "overlay.png").string(), "--plot3d",
                           (test::tempDir() / "plot.png").string(), "--correspondence",
                           (test::tempDir() / "matches.txt").string()});
  const CliRun run = cli(args);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_TRUE(std::filesystem::exists(test::tempDir() / "overlay.png"));
  EXPECT_TRUE(std::filesystem::exists(test::tempDir() / "plot.png"));
  EXPECT_TRUE(std::filesystem::exists(test::tempDir() / "matches.txt"));
  const auto rows = readTextPath(out);
  ASSERT_EQ(rows.size(), 50u * truth_.seams.size());
  const auto checks = checkPath(rows, truth_, 50);
  for (size_t s = 0; s < checks.size(); ++s) {
    const auto& c = checks[s];
    std::printf("path cli psvs seam %zu: rms %.3f mm, max %.3f mm, uncovered %.2f / %.2f mm, spacing %.1f %%\n", s + 1,
                c.rms, c.max, c.uncovered_start_mm, c.uncovered_end_mm, 100 * c.worst_spacing_error);
    EXPECT_LE(c.uncovered_start_mm, 2.0) << "seam " << s + 1;
    EXPECT_LE(c.uncovered_end_mm, 2.0) << "seam " << s + 1;
  }
  // The targets on every seam: in order, equally spaced within 10 %, 0.3 mm RMS and
  // 1 mm max. The straight seam meets them since the local fit's window grows where longer
  // fits agree (0.382 / 0.697 mm before: the other copy's texture biases each row by up to
  // 0.4 px, correlated over 5-25 rows). The zig-zag since an unmatched crossing 1.2 px
  // beside its matched neighbours (row 297, pulled by the texture) takes their line's
  // position (spacing 28 % off before). The arc since its reference crossings that bulge
  // 1-1.5 px off the line over rows 296-299 (a dark patch of texture touching it) are no
  // longer matched: 0.438 / 2.348 mm and out of order before.
  for (size_t s = 0; s < checks.size(); ++s) {
    EXPECT_TRUE(checks[s].ordered) << "seam " << s + 1;
    EXPECT_LE(checks[s].worst_spacing_error, 0.1) << "seam " << s + 1;
    EXPECT_LE(checks[s].rms, 0.3) << "seam " << s + 1;
    EXPECT_LE(checks[s].max, 1.0) << "seam " << s + 1;
  }
}

// The default pipeline finds both flanks of a dark line, so a row holds several crossings of
// the copy. A stray measurement near one end of the straight seam once steered the choice for
// the rest of it, and only 55 of 186 points were measured (under the 30 % acceptance once the
// sub-pixel peak was clamped): nearly every point of a near-vertical line is measured.
TEST(PathCliStraight, NearlyEveryPointOfANearVerticalLineIsMeasured) {
  const auto scene = test::tempDir() / "straight";
  ASSERT_EQ(cli({"synth", "--rig", "psvs", "--shape", "straight", "--out", scene.string()}).code, 0);
  auto truth = readGroundTruth(scene / "ground_truth.yml");
  auto rig = readPsvsRig(scene / "psvs.yml");
  ASSERT_TRUE(truth && rig);
  const auto& seam = truth->seams.at(0);
  const auto pixels = PsvsModel(*rig).project(seam.points[seam.points.size() / 2]);
  const std::string click = std::to_string(static_cast<int>(std::lround(pixels->right.x()))) + "," +
                            std::to_string(static_cast<int>(std::lround(pixels->right.y())));
  const auto matches = test::tempDir() / "matches.txt";
  const CliRun run =
      cli({"path", "--rig", (scene / "psvs.yml").string(), "--complex", (scene / "complex.png").string(), "--seam",
           click, "--out", (test::tempDir() / "path.txt").string(), "--correspondence", matches.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  std::ifstream in(matches);
  std::string line;
  size_t measured = 0, total = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    ++total;
    measured += line.back() == '0' ? 1 : 0;  // last column: interpolated
  }
  std::printf("straight PSVS seam, default pipeline: %zu of %zu points measured directly\n", measured, total);
  EXPECT_GT(total, 100u);
  EXPECT_GE(static_cast<double>(measured), 0.8 * static_cast<double>(total));
}

TEST_F(PathCli, WorldFrameWithHandEyeAndFlange) {
  const auto camera_out = test::tempDir() / "camera.txt";
  ASSERT_EQ(cli(baseArgs(camera_out)).code, 0);
  const auto world_out = test::tempDir() / "world.json";
  auto args = baseArgs(world_out);
  args.insert(args.end(), {"--handeye", (scene_dir_ / "handeye.yml").string(), "--flange",
                           (scene_dir_ / "flange.yml").string(), "--format", "json"});
  const CliRun run = cli(args);
  ASSERT_EQ(run.code, 0) << run.err;
  std::ifstream in(world_out);
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(json, HasSubstr("\"frame\": \"world\""));
  EXPECT_THAT(json, HasSubstr("\"sigma_mm\""));
  const auto camera_rows = readTextPath(camera_out);
  const Isometry3 world_from_camera =
      *readFlangePose(scene_dir_ / "flange.yml") * *readHandEye(scene_dir_ / "handeye.yml");
  // The first point in world coordinates is W_T_F F_T_C times the camera-frame point.
  const Eigen::Vector3d expected =
      world_from_camera * Eigen::Vector3d(camera_rows[0][0], camera_rows[0][1], camera_rows[0][2]);
  const auto x_at = json.find("\"x\": ");
  ASSERT_NE(x_at, std::string::npos);
  EXPECT_NEAR(std::stod(json.substr(x_at + 5)), expected.x(), 1e-3);
}

// --line between two seam ends (drawn in the right copy): no edge joins them, so they are
// matched by correlation and the path is the straight 3D segment between the two ends.
TEST_F(PathCli, DrawnLineBetweenSeamEndsIsStraightIn3d) {
  auto rig = readPsvsRig(scene_dir_ / "psvs.yml");
  ASSERT_TRUE(rig);
  const PsvsModel model(*rig);
  const Eigen::Vector3d start = truth_.seams[0].points.front(), end = truth_.seams[1].points.back();
  const Eigen::Vector2d a = model.project(start)->right, b = model.project(end)->right;
  const std::string line =
      std::to_string(a.x()) + "," + std::to_string(a.y()) + "," + std::to_string(b.x()) + "," + std::to_string(b.y());
  const auto out = test::tempDir() / "line.txt";
  for (const std::string profile : {"auto", "line"}) {
    const CliRun run = cli({"path", "--rig", (scene_dir_ / "psvs.yml").string(), "--complex",
                            (scene_dir_ / "complex.png").string(), "--pipeline", pipelineFile(), "--line", line,
                            "--points", "11", "--profile", profile, "--out", out.string()});
    ASSERT_EQ(run.code, 0) << run.err;
    const auto rows = readTextPath(out);
    ASSERT_EQ(rows.size(), 11u);
    const Eigen::Vector3d first(rows.front()[0], rows.front()[1], rows.front()[2]);
    const Eigen::Vector3d last(rows.back()[0], rows.back()[1], rows.back()[2]);
    // Correlation alone: within 1 mm (superimposed views); refined on the seams: 0.5 mm.
    const double tolerance = profile == "auto" ? 1.0 : 0.5;
    EXPECT_LE((first - start).norm(), tolerance) << profile;
    EXPECT_LE((last - end).norm(), tolerance) << profile;
    for (const auto& row : rows) {
      const Eigen::Vector3d p(row[0], row[1], row[2]);
      const Eigen::Vector3d direction = (last - first).normalized();
      EXPECT_LE((p - first - (p - first).dot(direction) * direction).norm(), 1e-3)
          << "not on the segment";  // file: 4 decimals
    }
  }
}

// A circle of the scene in 3D: centre, unit normal, radius (mm, camera frame).
struct ArcTruth {
  Eigen::Vector3d centre, normal;
  double radius = 0;
  [[nodiscard]] double distance(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d r = p - centre;
    const double height = r.dot(normal);
    return std::hypot(height, (r - height * normal).norm() - radius);
  }
};

std::string arcOption(const std::array<Eigen::Vector2d, 3>& pixels) {
  std::ostringstream text;
  text.precision(10);
  for (size_t k = 0; k < pixels.size(); ++k) text << (k == 0 ? "" : ",") << pixels[k].x() << "," << pixels[k].y();
  return text.str();
}

// The written path of a drawn arc against the true circle: ends, every point on the circle,
// equal spacing, travel from start to end. Returns the worst distance to the circle.
double checkArcRows(const std::vector<std::array<double, 6>>& rows, const std::array<Eigen::Vector3d, 3>& truth,
                    const ArcTruth& circle, double tolerance_mm) {
  std::vector<Eigen::Vector3d> points;
  for (const auto& row : rows) points.emplace_back(row[0], row[1], row[2]);
  EXPECT_LE((points.front() - truth[0]).norm(), tolerance_mm);
  EXPECT_LE((points.back() - truth[2]).norm(), tolerance_mm);
  const Eigen::Vector3d u = (truth[0] - circle.centre).normalized();
  Eigen::Vector3d v = circle.normal.cross(u);
  if (v.dot(truth[1] - circle.centre) < 0) v = -v;
  double worst = 0, previous_angle = -10;
  std::vector<double> steps;
  for (size_t i = 0; i < points.size(); ++i) {
    worst = std::max(worst, circle.distance(points[i]));
    const Eigen::Vector3d r = points[i] - circle.centre;
    const double angle = std::atan2(r.dot(v), r.dot(u));
    EXPECT_GT(angle, previous_angle) << "point " << i << " goes back";
    previous_angle = angle;
    if (i > 0) steps.push_back((points[i] - points[i - 1]).norm());
  }
  // The file has 4 decimals: a step is exact to 2e-4 mm.
  const auto [shortest, longest] = std::minmax_element(steps.begin(), steps.end());
  EXPECT_LE(*longest - *shortest, 2e-4);
  EXPECT_LE(worst, tolerance_mm);
  return worst;
}

// --arc drawn in the right copy from the butt seam's start through the middle of the arc seam
// to the fillet's end (features both copies show; the --line test's ends): matched by
// correlation, the path is the 3D circle through the three true points. (The arc seam's own
// ends lie 1.1-1.3 mm off after correlation in this scene, beyond the 1 mm bound: they are
// not used.)
TEST_F(PathCli, DrawnArcThroughSeamPointsIsTheTrueCircleIn3d) {
  auto rig = readPsvsRig(scene_dir_ / "psvs.yml");
  ASSERT_TRUE(rig);
  const PsvsModel model(*rig);
  ASSERT_EQ(truth_.seams.size(), 3u);
  const auto& arc_seam = truth_.seams[2];
  const std::array<Eigen::Vector3d, 3> truth{
      truth_.seams[0].points.front(), arc_seam.points[arc_seam.points.size() / 2], truth_.seams[1].points.back()};
  // The true circle through them (circularArcThrough is checked on exact points to 1e-9).
  auto true_arc = circularArcThrough(truth[0], truth[1], truth[2]);
  ASSERT_TRUE(true_arc) << true_arc.message();
  const ArcTruth circle{true_arc->centre, true_arc->u_axis.cross(true_arc->v_axis), true_arc->radius};
  const std::string arc =
      arcOption({model.project(truth[0])->right, model.project(truth[1])->right, model.project(truth[2])->right});
  const auto out = test::tempDir() / "arc.txt";
  const CliRun run =
      cli({"path", "--rig", (scene_dir_ / "psvs.yml").string(), "--complex", (scene_dir_ / "complex.png").string(),
           "--pipeline", pipelineFile(), "--arc", arc, "--points", "31", "--out", out.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  const auto rows = readTextPath(out);
  ASSERT_EQ(rows.size(), 31u);
  // Correlation alone in the superimposed views, as --line: within 1 mm.
  const double worst = checkArcRows(rows, truth, circle, 1.0);
  std::printf("--arc (PSVS, radius %.1f mm): off the true circle %.3f mm at worst\n", true_arc->radius, worst);
}

// Two cameras: --arc takes input-left pixels, mapped onto the rectified left image as --line.
TEST(PathCliStereoArc, DrawnArcInTheLeftImageIsTheTrueCircleIn3d) {
  const auto scene_dir = test::tempDir() / "stereo_arc";
  const CliRun synth = cli({"synth", "--rig", "stereo", "--shape", "arc", "--out", scene_dir.string()});
  ASSERT_EQ(synth.code, 0) << synth.err;
  auto truth_file = readGroundTruth(scene_dir / "ground_truth.yml");
  ASSERT_TRUE(truth_file) << truth_file.message();
  auto rig = readStereoRig(scene_dir);
  ASSERT_TRUE(rig) << rig.message();
  const auto& seam = truth_file->seams.at(0);  // 35 mm about (-25, 0) on the plate
  const ArcTruth circle{truth_file->camera_from_plate * Eigen::Vector3d(-25, 0, 0),
                        truth_file->camera_from_plate.linear() * Eigen::Vector3d::UnitZ(), 35.0};
  const std::array<Eigen::Vector3d, 3> truth{seam.points.front(), seam.points[seam.points.size() / 2],
                                             seam.points.back()};
  for (const auto& p : truth) ASSERT_LE(circle.distance(p), 5e-3);
  const std::string arc =
      arcOption({rig->left.project(truth[0]), rig->left.project(truth[1]), rig->left.project(truth[2])});
  const auto out = test::tempDir() / "stereo_arc.txt";
  const CliRun run = cli({"path", "--rig", scene_dir.string(), "--left", (scene_dir / "left.png").string(), "--right",
                          (scene_dir / "right.png").string(), "--pipeline", pipelineFile(), "--arc", arc, "--points",
                          "31", "--out", out.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  const auto rows = readTextPath(out);
  ASSERT_EQ(rows.size(), 31u);
  // The stereo bound of the drawn segment tests: 1 mm covers 0.25 px of disparity at 400 mm.
  const double worst = checkArcRows(rows, truth, circle, 1.0);
  std::printf("--arc (two cameras): off the true circle %.3f mm at worst\n", worst);
}

TEST_F(PathCli, FailuresExitWithAMessageAndWriteNothing) {
  const auto out = test::tempDir() / "path.txt";
  {
    std::ofstream previous(out);
    previous << "previous content\n";
  }
  auto expect_failure = [&](std::vector<std::string> args, int code, const std::string& message) {
    const CliRun run = cli(args);
    EXPECT_EQ(run.code, code) << run.err;
    EXPECT_THAT(run.err, HasSubstr(message));
    std::ifstream in(out);
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "previous content") << "the output file changed on failure: " << message;
  };
  auto with = [&](std::vector<std::pair<std::string, std::string>> changes) {
    auto args = baseArgs(out);
    for (const auto& [key, value] : changes) {
      auto it = std::find(args.begin(), args.end(), key);
      if (it == args.end()) {
        args.push_back(key);
        if (!value.empty()) args.push_back(value);
      } else {
        *(it + 1) = value;
      }
    }
    return args;
  };
  expect_failure(with({{"--complex", (test::tempDir() / "missing.png").string()}}), 1, "no such file");
  {
    std::ofstream garbage(test::tempDir() / "garbage.png");
    garbage << "not a png";
  }
  expect_failure(with({{"--complex", (test::tempDir() / "garbage.png").string()}}), 1,
                 "garbage.png: not a PNG, JPEG, TIFF, BMP, PNM or WebP image");
  cv::Mat small(100, 100, CV_8U, cv::Scalar(128));
  cv::imwrite((test::tempDir() / "small.png").string(), small);
  expect_failure(with({{"--complex", (test::tempDir() / "small.png").string()}}), 1, "is 100x100 but the rig");
  expect_failure(with({{"--points", "2"}}), 2, "--points 2");
  expect_failure(with({{"--points", "1001"}}), 2, "--points 1001");
  expect_failure(with({{"--max-seeds", "1"}}), 2, "--max-seeds 1");
  expect_failure(with({{"--follow-ends", "-1"}}), 2, "--follow-ends -1: must be in 0..10000");
  expect_failure(with({{"--format", "xml"}}), 2, "unknown path format");
  expect_failure(with({{"--seam", "abc"}}), 2, "not a number");
  expect_failure(with({{"--line", "10,10,10.2,10"}}), 2, "--line 10,10,10.2,10: the end points are the same");
  expect_failure(with({{"--line", "1,200,40,300"}}), 1, "border");
  expect_failure(with({{"--arc", "10,10,20,20"}}), 2, "--arc 10,10,20,20: expected 6 comma-separated numbers");
  expect_failure(with({{"--arc", "10,10,20,20,30,30"}}), 2,
                 "--arc 10,10,20,20,30,30: the three points are on one line");
  expect_failure(with({{"--arc", "10,10,20,20,10.3,10"}}), 2, "two of the points are the same");
  expect_failure(with({{"--arc", "3,200,100,230,200,200"}}), 1, "start point (3, 200) is within");
  expect_failure(with({{"--seam", "900,5"}}), 1, "outside");
  expect_failure(with({{"--handeye", (scene_dir_ / "handeye.yml").string()}}), 2, "go together");
  expect_failure(with({{"--rig", (test::tempDir() / "none.yml").string()}}), 1, "none.yml");
  expect_failure({"path", "--rig", "x", "--out", out.string(), "--seam", "1,1"}, 2, "--complex");
  // A pipeline whose edges leave no copy of the seam: no correspondence.
  {
    std::ofstream pipeline(test::tempDir() / "nothing.yml");
    pipeline << "steps:\n  - { op: threshold, T: 255, invert: 0 }\n";
  }
  expect_failure(with({{"--pipeline", (test::tempDir() / "nothing.yml").string()}}), 1, "no edge pixel");
  // A depth range that leaves out the seam's copy (the plate is 350-450 mm away): the best
  // match left is some other edge, and it must be refused, not written as a path.
  expect_failure(with({{"--min-depth", "800"}}), 1, "no correspondence within the depth range 800..3000 mm");
  // An unwritable output folder.
  const CliRun run = cli(with({{"--out", "/proc/seampilot/path.txt"}}));
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("/proc/seampilot/path.txt"));
}

TEST(PathCliUsage, HelpDocumentsEveryOption) {
  const CliRun run = cli({"path", "--help"});
  EXPECT_EQ(run.code, 0);
  for (const char* option :
       {"--rig", "--complex", "--left", "--right", "--pipeline", "--seam", "--area", "--line", "--arc", "--max-seeds",
        "--follow-ends", "--points", "--handeye", "--flange", "--out", "--format", "--overlay", "--plot3d"}) {
    EXPECT_THAT(run.out, HasSubstr(option));
  }
}

// --follow-ends reaches the correspondence: the pipeline erases the edges of the last fifth
// of a step seam's clicked copy (a subtract step, as a weak end would lose them); with the
// default 400 px the matched pixels cover that end again on the grey image, with 0 (the
// seam as picked) they stop where the edges do.
TEST(PathCliFollowEnds, StepSeamEndsAreFollowedOnlyWhenAsked) {
  const auto scene = test::tempDir() / "step";
  ASSERT_EQ(cli({"synth", "--rig", "psvs", "--shape", "polyline", "--style", "step", "--out", scene.string()}).code, 0);
  auto truth = readGroundTruth(scene / "ground_truth.yml");
  auto rig = readPsvsRig(scene / "psvs.yml");
  ASSERT_TRUE(truth && rig);
  const PsvsModel model(*rig);
  const auto& seam = truth->seams.at(0);
  const auto pixels = model.project(seam.points[seam.points.size() / 2]);
  const std::string click = std::to_string(static_cast<int>(std::lround(pixels->right.x()))) + "," +
                            std::to_string(static_cast<int>(std::lround(pixels->right.y())));
  const cv::Mat complex = cv::imread((scene / "complex.png").string(), cv::IMREAD_GRAYSCALE);
  cv::Mat1b mask = cv::Mat1b::zeros(complex.size());
  std::vector<cv::Point> erased;
  for (size_t k = seam.points.size() * 4 / 5; k < seam.points.size(); ++k) {
    const auto p = model.project(seam.points[k]);
    if (p)
      erased.emplace_back(static_cast<int>(std::lround(p->right.x())), static_cast<int>(std::lround(p->right.y())));
  }
  cv::polylines(mask, erased, false, 255, 7);
  const auto mask_file = test::tempDir() / "end_mask.png";
  ASSERT_TRUE(cv::imwrite(mask_file.string(), mask));
  const auto pipeline = test::tempDir() / "step_pipeline.yml";
  {
    std::ofstream out(pipeline);
    out << "steps:\n  - { op: gaussian, ksize: 9, sigma: 2 }\n  - { op: canny, low: 30, high: 60 }\n"
        << "  - { op: subtract, image: " << mask_file.string() << ", absolute: 0 }\n";
  }
  auto matchedPixels = [&](const std::string& follow_ends) {
    const auto matches = test::tempDir() / ("matches_" + follow_ends + ".txt");
    const CliRun run =
        cli({"path", "--rig", (scene / "psvs.yml").string(), "--complex", (scene / "complex.png").string(),
             "--pipeline", pipeline.string(), "--seam", click, "--follow-ends", follow_ends, "--out",
             (test::tempDir() / "path.txt").string(), "--correspondence", matches.string()});
    EXPECT_EQ(run.code, 0) << run.err;
    std::ifstream in(matches);
    std::string line;
    size_t count = 0;
    while (std::getline(in, line)) count += !line.empty() && line[0] != '#' ? 1 : 0;
    return count;
  };
  const size_t as_picked = matchedPixels("0"), followed = matchedPixels("400");
  std::printf(
      "step polyline through the CLI, last fifth erased: %zu matched pixels as picked, %zu with the ends "
      "followed\n",
      as_picked, followed);
  EXPECT_GT(followed, as_picked + 10);  // 231 -> 251 when written
}

}  // namespace
}  // namespace seampilot
