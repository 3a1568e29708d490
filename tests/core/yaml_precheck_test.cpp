// yamlTextProblem: the text check every YAML loader runs before OpenCV 4.6's parser, which
// hangs on some malformed files (fuzz findings, tests/fuzz/regressions/*/timeout-*). Each
// rule refuses its pattern naming the line; every YAML file of the repository passes; the
// fuzzers' hang inputs are all refused, so the loaders return at once.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

#include "seampilot/core/dlt_rig.h"
#include "seampilot/core/pipeline.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/yaml_io.h"
#include "seampilot/core/yaml_text_check.h"
#include "test_support.h"

namespace seampilot {
namespace {

namespace fs = std::filesystem;

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void expectRefused(const std::string& text, const std::string& words) {
  const std::string problem = yamlTextProblem(text);
  EXPECT_NE(problem.find(words), std::string::npos) << "text: " << text << "\nproblem: " << problem;
}

TEST(YamlPrecheck, RefusesEachPatternNamingTheLine) {
  expectRefused(std::string("%YAML:1.0\na: 1\nb: 2\0\n", 21), "line 3 holds the control byte 0x00");
  expectRefused("%YAML:1.0\na: \x04\n", "line 2 holds the control byte 0x04");
  expectRefused("%YAML:1.0\na: \x7f\n", "control byte 0x7f");
  expectRefused("%YAML:1.0\n# caf\xe9\na: 1\n", "line 2 is not UTF-8 text");           // Latin-1
  expectRefused("%YAML:1.0\na: \xc3\n", "line 2 is not UTF-8 text");                   // truncated sequence
  expectRefused("%YAML:1.0\n---%YAML:1.0\na: 1\n", "line 2: '---' must stand alone");  // stereo hangs
  expectRefused("%YAML:1.0\n---\na: 1\n... -+.\n", "line 4: '...' must stand alone");  // rig hangs
  expectRefused("%YAML:1.0\n---\na: 1\n---\nb: 2\n", "line 4: a second YAML document");
  expectRefused("%YAML:1.0\n---\na: 1\n...\nb: 2\n", "line 5: text after the end of the document");
  expectRefused("%YAML:1.0\n---\na: 1\n%YAML:1.0\n", "line 4: a '%' directive inside the document");
  expectRefused("%YAML:1.0\n a: [1]\nb,\n-", "line 3 is indented less than the first key (line 2)");
  // Pipeline hang (session 4): an indented marker.
  expectRefused("  - { op: mean }\n  ...- { op: median }\n  : ", "line 2: '...' may only start a line");
  expectRefused("a:\n  --- 1\n", "line 2: '---' may only start a line");
}

TEST(YamlPrecheck, AcceptsWhatSeamPilotAndOpenCvWrite) {
  EXPECT_EQ(yamlTextProblem("%YAML:1.0\n---\na: 1\nm: !!opencv-matrix\n   rows: 1\n   cols: 1\n   dt: d\n"
                            "   data: [ 1. ]\n"),
            "");
  EXPECT_EQ(yamlTextProblem("steps:\n  - { op: median, k: 3 }\n"), "");  // a pipeline file, no directive
  EXPECT_EQ(yamlTextProblem("%YAML:1.0\n---\n# caf\xc3\xa9 \xe2\x80\x94 \xf0\x9f\x94\xa7\na: 1\n...\n"), "");
  EXPECT_EQ(yamlTextProblem("%YAML:1.0\r\n---\r\na: 1\r\n"), "");  // Windows line ends
  EXPECT_EQ(yamlTextProblem("%YAML:1.0\n--- # comment\n\ta: 1\n"), "");
  // Every YAML file of the repository (rigs, pipelines, projects, samples), except the fuzz inputs.
  int files = 0;
  for (const char* folder : {"config", "resources", "tests/data", "docs"}) {
    const fs::path dir = test::sourceDir() / folder;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      const std::string extension = entry.path().extension().string();
      if (!entry.is_regular_file() || (extension != ".yml" && extension != ".yaml" && extension != ".seampilot"))
        continue;
      ++files;
      EXPECT_EQ(yamlTextProblem(readText(entry.path())), "") << entry.path();
    }
  }
  EXPECT_GT(files, 10);
  // And what our writers produce.
  const fs::path written = test::tempDir() / "written.yml";
  ASSERT_TRUE(writeYamlFile(written, [](cv::FileStorage& fs) {
    fs << "name"
       << "caf\xc3\xa9";
    fs << "matrix" << cv::Mat::eye(3, 3, CV_64F);
    return Status::ok();
  }));
  EXPECT_EQ(yamlTextProblem(readText(written)), "");
}

// The inputs that hung OpenCV's parser during fuzzing: the loaders refuse them at once.
TEST(YamlPrecheck, FuzzerHangInputsAreRefusedQuickly) {
  int inputs = 0;
  for (const char* target : {"rig_yaml", "stereo_rig", "dlt_layout", "pipeline"}) {
    const fs::path dir = test::sourceDir() / "tests/fuzz/regressions" / target;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("timeout-", 0) != 0 && name.rfind("opencv_yaml_hang", 0) != 0) continue;
      ++inputs;
      SCOPED_TRACE(entry.path().string());
      const std::string text = readText(entry.path());
      // A stereo input is two files split at a "%%%%" line (stereo_rig_fuzz.cpp); the first
      // part is the one that hangs.
      const std::string first =
          text.substr(0, text.find("\n%%%%\n") == std::string::npos ? text.size() : text.find("\n%%%%\n") + 1);
      ASSERT_NE(yamlTextProblem(std::string(target) == "pipeline" ? text : first), "")
          << "not refused: the loader would hang";
      const fs::path file = test::tempDir() / (std::string(target) + ".yml");
      std::ofstream(file, std::ios::binary) << text;
      const auto started = std::chrono::steady_clock::now();
      Status status;
      if (std::string(target) == "pipeline") {
        status = Pipeline::load(file).status();
      } else if (std::string(target) == "dlt_layout") {
        status = readDltRigLayout(file).status();
      } else {
        status = readPsvsRig(file).status();
      }
      EXPECT_FALSE(status);
      EXPECT_NE(status.message().find("line"), std::string::npos) << status.message();
      EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(), 1.0);
    }
  }
  EXPECT_GE(inputs, 17);
}

}  // namespace
}  // namespace seampilot
