// seampilot-cli path end to end on synthesized scenes: the written path against the
// scene's ground truth, and every failure the issue lists (exit code, message, no file).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/scene_fixtures.h"
#include "seampilot/cli/cli.h"
#include "seampilot/core/psvs.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

struct CliRun {
  int code;
  std::string out, err;
};

CliRun cli(std::vector<std::string> args) {
  std::ostringstream out, err;
  const int code = cli::run(args, out, err);
  return {code, out.str(), err.str()};
}

std::vector<std::array<double, 6>> readTextPath(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::array<double, 6>> rows;
  std::array<double, 6> row{};
  while (in >> row[0] >> row[1] >> row[2] >> row[3] >> row[4] >> row[5]) rows.push_back(row);
  return rows;
}

std::string pipelineFile() { return (test::sourceDir() / "config/pipelines/dark_line_centre.yml").string(); }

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
    std::vector<std::string> args{"path", "--rig", (scene_dir_ / "psvs.yml").string(), "--complex",
                                  (scene_dir_ / "complex.png").string(), "--pipeline", pipelineFile(),
                                  "--points", "50", "--out", out.string()};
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

TEST_F(PathCli, PsvsPathMatchesGroundTruthInOrderAndEquallySpaced) {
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
  double sum_squared = 0, worst = 0;
  for (size_t s = 0; s < truth_.seams.size(); ++s) {
    const auto& truth = truth_.seams[s];
    std::vector<double> spacing;
    for (size_t i = 0; i < 50; ++i) {
      const auto& row = rows[s * 50 + i];
      const Eigen::Vector3d point(row[0], row[1], row[2]);
      const double distance = test::distanceToPolyline(point, truth.points, truth.closed);
      sum_squared += distance * distance;
      worst = std::max(worst, distance);
      if (i > 0) {
        const auto& before = rows[s * 50 + i - 1];
        spacing.push_back((point - Eigen::Vector3d(before[0], before[1], before[2])).norm());
      }
    }
    // Monotonic order: compare first and last point positions along the ground truth.
    auto index_of = [&](const std::array<double, 6>& row) {
      size_t nearest = 0;
      const Eigen::Vector3d point(row[0], row[1], row[2]);
      for (size_t k = 1; k < truth.points.size(); ++k) {
        if ((truth.points[k] - point).norm() < (truth.points[nearest] - point).norm()) nearest = k;
      }
      return nearest;
    };
    std::vector<size_t> order;
    for (size_t i = 0; i < 50; ++i) order.push_back(index_of(rows[s * 50 + i]));
    const bool increasing = std::is_sorted(order.begin(), order.end());
    const bool decreasing = std::is_sorted(order.rbegin(), order.rend());
    EXPECT_TRUE(increasing || decreasing) << "seam " << truth.id << " points out of order";
    // End to end: the path spans the ground truth to within 2 mm at both ends.
    const size_t first = std::min(order.front(), order.back()), last = std::max(order.front(), order.back());
    double arc_before = 0, arc_after = 0;
    for (size_t k = 1; k <= first; ++k) arc_before += (truth.points[k] - truth.points[k - 1]).norm();
    for (size_t k = last + 1; k < truth.points.size(); ++k) arc_after += (truth.points[k] - truth.points[k - 1]).norm();
    EXPECT_LE(arc_before, 2.0) << "seam " << truth.id;
    EXPECT_LE(arc_after, 2.0) << "seam " << truth.id;
    // Equal spacing in 3D: every step within 10 % of the mean (noise on 1.4 mm steps).
    const double mean = std::accumulate(spacing.begin(), spacing.end(), 0.0) / spacing.size();
    for (double step : spacing) EXPECT_NEAR(step, mean, 0.1 * mean) << "seam " << truth.id;
  }
  const double rms = std::sqrt(sum_squared / rows.size());
  std::printf("path cli psvs: rms %.3f mm, max %.3f mm over %zu points\n", rms, worst, rows.size());
  EXPECT_LE(rms, 0.3);
  EXPECT_LE(worst, 1.0);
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
  const Isometry3 world_from_camera = *readFlangePose(scene_dir_ / "flange.yml") * *readHandEye(scene_dir_ / "handeye.yml");
  // The first point in world coordinates is W_T_F F_T_C times the camera-frame point.
  const Eigen::Vector3d expected = world_from_camera * Eigen::Vector3d(camera_rows[0][0], camera_rows[0][1], camera_rows[0][2]);
  const auto x_at = json.find("\"x\": ");
  ASSERT_NE(x_at, std::string::npos);
  EXPECT_NEAR(std::stod(json.substr(x_at + 5)), expected.x(), 1e-3);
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
  expect_failure(with({{"--complex", (test::tempDir() / "garbage.png").string()}}), 1, "not a readable image");
  cv::Mat small(100, 100, CV_8U, cv::Scalar(128));
  cv::imwrite((test::tempDir() / "small.png").string(), small);
  expect_failure(with({{"--complex", (test::tempDir() / "small.png").string()}}), 1, "is 100x100 but the rig");
  expect_failure(with({{"--points", "2"}}), 2, "--points 2");
  expect_failure(with({{"--points", "1001"}}), 2, "--points 1001");
  expect_failure(with({{"--max-seeds", "1"}}), 2, "--max-seeds 1");
  expect_failure(with({{"--format", "xml"}}), 2, "unknown path format");
  expect_failure(with({{"--seam", "abc"}}), 2, "not a number");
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
  // An unwritable output folder.
  const CliRun run = cli(with({{"--out", "/proc/seampilot/path.txt"}}));
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr("/proc/seampilot/path.txt"));
}

TEST(PathCliUsage, HelpDocumentsEveryOption) {
  const CliRun run = cli({"path", "--help"});
  EXPECT_EQ(run.code, 0);
  for (const char* option : {"--rig", "--complex", "--left", "--right", "--pipeline", "--seam", "--area", "--max-seeds",
                             "--points", "--handeye", "--flange", "--out", "--format", "--overlay", "--plot3d"}) {
    EXPECT_THAT(run.out, HasSubstr(option));
  }
}

}  // namespace
}  // namespace seampilot
