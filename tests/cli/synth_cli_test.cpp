// seampilot-cli synth, run in process: the files it writes, its help, its exit codes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "seampilot/cli/cli.h"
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

CliRun cli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = cli::run(args, out, err);
  return {code, out.str(), err.str()};
}

std::set<std::string> filesIn(const std::filesystem::path& folder) {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) names.insert(entry.path().filename());
  return names;
}

TEST(SynthCli, HelpDocumentsEveryOption) {
  const CliRun run = cli({"synth", "--help"});
  EXPECT_EQ(run.code, 0);
  for (const char* option : {"--rig", "--shape", "--style", "--distance", "--tilt", "--tilt-axis", "--spin", "--l",
                             "--m", "--toe-in", "--line-width", "--texture", "--supersample", "--edge-refinement",
                             "--noise", "--seed", "--bit-depth", "--out"}) {
    EXPECT_THAT(run.out, HasSubstr(option)) << option;
  }
  for (const char* word : {"psvs", "stereo", "tjunction", "weld", "ground_truth.yml", "Exit codes"}) {
    EXPECT_THAT(run.out, HasSubstr(word)) << word;
  }
}

TEST(SynthCli, PsvsSceneWritesItsFiles) {
  const auto out = test::tempDir() / "psvs";
  const CliRun run = cli({"synth", "--rig", "psvs", "--shape", "square", "--style", "step", "--l", "1.5", "--m", "0.5",
                          "--supersample", "2", "--out", out.string()});
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_EQ(filesIn(out),
            (std::set<std::string>{"complex.png", "psvs.yml", "handeye.yml", "flange.yml", "ground_truth.yml"}));
  EXPECT_THAT(run.out, HasSubstr("1 seam(s)"));
  const auto truth = readGroundTruth(out / "ground_truth.yml");
  ASSERT_TRUE(truth) << truth.message();
  ASSERT_EQ(truth->seams.size(), 1u);
  EXPECT_TRUE(truth->seams[0].closed);
  EXPECT_EQ(truth->seams[0].style, SeamStyle::kStepEdge);
  EXPECT_THAT(truth->command_line, HasSubstr("--rig psvs --shape square --style step"));
  EXPECT_THAT(truth->command_line, HasSubstr("--l 1.5 --m 0.5"));
  const auto rig = readPsvsRig(out / "psvs.yml");
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_EQ(rig->l, 1.5);
  EXPECT_EQ(rig->m, 0.5);
  const cv::Mat image = cv::imread((out / "complex.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.size(), cv::Size(rig->image_width, rig->image_height));
  EXPECT_EQ(image.type(), CV_8U);
  EXPECT_TRUE(readHandEye(out / "handeye.yml"));
  EXPECT_TRUE(readFlangePose(out / "flange.yml"));
}

TEST(SynthCli, StereoSceneWritesItsFilesAndIsRepeatable) {
  const auto first = test::tempDir() / "a";
  const auto second = test::tempDir() / "b";
  const std::vector<std::string> args = {"synth",   "--rig",       "stereo", "--shape",    "tjunction",
                                         "--noise", "1.5",         "--seed", "42",         "--supersample",
                                         "2",       "--bit-depth", "16",     "--distance", "380"};
  auto with_out = [&](const std::filesystem::path& out) {
    std::vector<std::string> full = args;
    full.push_back("--out");
    full.push_back(out.string());
    return full;
  };
  const CliRun run = cli(with_out(first));
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_EQ(filesIn(first), (std::set<std::string>{"left.png", "right.png", "intrinsics.yml", "extrinsics.yml",
                                                   "handeye.yml", "flange.yml", "ground_truth.yml"}));
  ASSERT_EQ(cli(with_out(second)).code, 0);
  for (const char* name : {"left.png", "right.png"}) {
    const cv::Mat a = cv::imread((first / name).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat b = cv::imread((second / name).string(), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(a.type(), CV_16U);
    EXPECT_EQ(a.size(), cv::Size(640, 512));
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << name << ": same seed, same image";
  }
  const auto rig = readStereoRig(first);
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_NEAR(rig->baseline(), 80.0, 1e-9);
  const auto truth = readGroundTruth(first / "ground_truth.yml");
  ASSERT_TRUE(truth) << truth.message();
  EXPECT_EQ(truth->seams.size(), 2u);
  EXPECT_THAT(truth->frame, HasSubstr("left camera"));
  EXPECT_THAT(truth->command_line, HasSubstr("--seed 42"));
}

TEST(SynthCli, BadValuesExitTwoNamingTheOption) {
  const std::string out = (test::tempDir() / "never").string();
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{"synth", "--rig", "mirror", "--out", out}, "--rig"},
      {{"synth", "--rig", "psvs", "--shape", "circle", "--out", out}, "--shape"},
      {{"synth", "--rig", "psvs", "--style", "dotted", "--out", out}, "--style"},
      {{"synth", "--rig", "psvs", "--distance", "abc", "--out", out}, "--distance"},
      {{"synth", "--rig", "psvs", "--distance", "50", "--out", out}, "--distance"},
      {{"synth", "--rig", "psvs", "--tilt", "75", "--out", out}, "--tilt"},
      {{"synth", "--rig", "psvs", "--supersample", "0", "--out", out}, "--supersample"},
      {{"synth", "--rig", "psvs", "--noise", "-1", "--out", out}, "--noise"},
      {{"synth", "--rig", "psvs", "--edge-refinement", "9", "--out", out}, "--edge-refinement"},
      {{"synth", "--rig", "psvs", "--bit-depth", "12", "--out", out}, "--bit-depth"},
      {{"synth", "--rig", "psvs", "--l", "50", "--out", out}, "--l"},
      {{"synth", "--rig", "stereo", "--l", "1", "--out", out}, "--l"},
      {{"synth", "--rig", "psvs", "--toe-in", "2", "--out", out}, "--toe-in"},
      {{"synth", "--rig", "psvs", "--shape", "tjunction", "--style", "step", "--out", out}, "--style step"},
      {{"synth", "--rig", "psvs"}, "--out"},
      {{"synth", "--out", out}, "--rig"},
  };
  for (const Case& c : cases) {
    const CliRun run = cli(c.args);
    std::string joined;
    for (const auto& arg : c.args) joined += arg + " ";
    EXPECT_EQ(run.code, 2) << joined << "\n" << run.err;
    EXPECT_THAT(run.err, HasSubstr(c.expected)) << joined;
  }
  EXPECT_FALSE(std::filesystem::exists(out)) << "nothing written on bad usage";
}

TEST(SynthCli, UnwritableFolderExitsOneNamingIt) {
  const auto blocker = test::tempDir() / "file";
  std::ofstream(blocker) << "a file where the folder's parent should be";
  const auto out = blocker / "scene";
  const CliRun run = cli({"synth", "--rig", "psvs", "--supersample", "1", "--out", out.string()});
  EXPECT_EQ(run.code, 1);
  EXPECT_THAT(run.err, HasSubstr(out.string()));
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace seampilot
