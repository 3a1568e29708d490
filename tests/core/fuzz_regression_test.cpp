// Replays the core fuzz targets' committed inputs (tests/fuzz/regressions/<target>/ crashers
// and the minimised tests/fuzz/corpus/<target>/) through the loaders the fuzzers drive
// (tests/fuzz/*_fuzz.cpp), in the normal build: no exception escapes, an error names the
// file, and what reads obeys the fuzzers' invariants (valid, and written back it reads again).
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "seampilot/core/dlt_rig.h"
#include "seampilot/core/pipeline.h"
#include "seampilot/core/project.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/workflow.h"
#include "test_support.h"

namespace seampilot {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> fuzzInputs(const std::string& target) {
  std::vector<fs::path> files;
  for (const char* kind : {"regressions", "corpus"}) {
    const fs::path dir = test::sourceDir() / "tests/fuzz" / kind / target;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_regular_file()) files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The loaders need the input under a given name (stereo: two files in a folder).
fs::path copyAs(const fs::path& input, const fs::path& dir, const std::string& name) {
  fs::create_directories(dir);
  fs::copy_file(input, dir / name, fs::copy_options::overwrite_existing);
  return dir / name;
}

void expectNamesFile(const Status& status, const fs::path& file) {
  EXPECT_NE(status.message().find(file.filename().string()), std::string::npos) << status.message();
}

TEST(FuzzRegression, RigYamlInputs) {
  const auto files = fuzzInputs("rig_yaml");
  ASSERT_FALSE(files.empty());
  for (const auto& input : files) {
    SCOPED_TRACE(input.string());
    const fs::path file = copyAs(input, test::tempDir(), "rig.yml");
    Result<PsvsParameters> rig = Status::error("not read");
    ASSERT_NO_THROW(rig = readPsvsRig(file));
    if (rig) {
      EXPECT_TRUE(rig->validate());
      ASSERT_TRUE(writePsvsRig(test::tempDir() / "copy.yml", *rig));
      EXPECT_TRUE(readPsvsRig(test::tempDir() / "copy.yml"));
    } else {
      expectNamesFile(rig.status(), file);
    }
    for (const auto& read : {&readHandEye, &readFlangePose}) {
      Result<Isometry3> transform = Status::error("not read");
      ASSERT_NO_THROW(transform = read(file));
      if (transform) {
        EXPECT_TRUE(transform->matrix().allFinite() && isRotation(transform->linear(), 1e-6));
      }
    }
  }
}

TEST(FuzzRegression, StereoRigInputs) {
  const auto files = fuzzInputs("stereo_rig");
  ASSERT_FALSE(files.empty());
  for (const auto& input : files) {
    SCOPED_TRACE(input.string());
    const std::string text = readText(input);
    const std::string split = "\n%%%%\n";  // as stereo_rig_fuzz.cpp
    const auto at = text.find(split);
    const fs::path dir = test::tempDir() / "rig";
    fs::create_directories(dir);
    std::ofstream(dir / "intrinsics.yml", std::ios::binary)
        << (at == std::string::npos ? text : text.substr(0, at + 1));
    std::ofstream(dir / "extrinsics.yml", std::ios::binary)
        << (at == std::string::npos ? text : text.substr(at + split.size()));
    Result<StereoRig> rig = Status::error("not read");
    ASSERT_NO_THROW(rig = readStereoRig(dir));
    if (!rig) {
      EXPECT_NE(rig.message().find(".yml"), std::string::npos) << rig.message();
    } else if (rig->left.width > 0 && rig->validate()) {
      const fs::path copy = test::tempDir() / "copy";
      fs::create_directories(copy);
      ASSERT_TRUE(writeStereoRig(copy, *rig));
      EXPECT_TRUE(readStereoRig(copy));
    }
  }
}

TEST(FuzzRegression, DltLayoutInputs) {
  const auto files = fuzzInputs("dlt_layout");
  ASSERT_FALSE(files.empty());
  for (const auto& input : files) {
    SCOPED_TRACE(input.string());
    const fs::path file = copyAs(input, test::tempDir(), "dlt_rig.yml");
    Result<DltRigLayout> layout = Status::error("not read");
    ASSERT_NO_THROW(layout = readDltRigLayout(file));
    if (!layout) {
      expectNamesFile(layout.status(), file);
      continue;
    }
    EXPECT_TRUE(layout->validate());
    ASSERT_TRUE(writeDltRigLayout(test::tempDir() / "copy.yml", *layout));
    auto again = readDltRigLayout(test::tempDir() / "copy.yml");
    ASSERT_TRUE(again) << again.message();
    EXPECT_EQ(again->targets.size(), layout->targets.size());
  }
}

TEST(FuzzRegression, PipelineInputs) {
  const auto files = fuzzInputs("pipeline");
  ASSERT_FALSE(files.empty());
  cv::Mat input(24, 32, CV_8UC1);
  cv::randu(input, 0, 256);
  for (const auto& input_file : files) {
    SCOPED_TRACE(input_file.string());
    const fs::path file = copyAs(input_file, test::tempDir(), "pipeline.yml");
    Result<Pipeline> pipeline = Status::error("not read");
    ASSERT_NO_THROW(pipeline = Pipeline::load(file));
    if (!pipeline) {
      expectNamesFile(pipeline.status(), file);
      continue;
    }
    EXPECT_TRUE(pipeline->validate());
    std::ofstream(test::tempDir() / "copy.yml") << pipeline->toYaml();
    auto again = Pipeline::load(test::tempDir() / "copy.yml");
    ASSERT_TRUE(again) << again.message();
    EXPECT_TRUE(*again == *pipeline);
    RunOptions options;
    for (const PipelineStep& step : pipeline->steps) {
      if (!step.image_param.empty()) options.images[step.image_param] = input;
    }
    ASSERT_NO_THROW((void)pipeline->run(input, options));
  }
}

TEST(FuzzRegression, ProjectInputs) {
  const auto files = fuzzInputs("project");
  ASSERT_FALSE(files.empty());
  for (const auto& input : files) {
    SCOPED_TRACE(input.string());
    const fs::path file = copyAs(input, test::tempDir(), "job.seampilot");
    Result<Project> project = Status::error("not read");
    ASSERT_NO_THROW(project = readProject(file));
    if (!project) {
      expectNamesFile(project.status(), file);
      continue;
    }
    auto text = projectToYaml(file, *project);
    if (!text) continue;
    std::ofstream(test::tempDir() / "copy.seampilot", std::ios::binary) << *text;
    auto again = readProject(test::tempDir() / "copy.seampilot");
    ASSERT_TRUE(again) << again.message();
    EXPECT_TRUE(again->pipeline == project->pipeline);
    EXPECT_EQ(again->seams.size(), project->seams.size());
  }
}

TEST(FuzzRegression, ImageInputs) {
  const auto files = fuzzInputs("image");
  ASSERT_FALSE(files.empty());
  for (const auto& input : files) {
    SCOPED_TRACE(input.string());
    Result<cv::Mat> image = Status::error("not read");
    ASSERT_NO_THROW(image = readWorkflowImage(input, "fuzz"));
    if (image) {
      EXPECT_EQ(image->depth(), CV_8U);
      EXPECT_TRUE(image->channels() == 1 || image->channels() == 3);
    } else {
      expectNamesFile(image.status(), input);
    }
  }
}

}  // namespace
}  // namespace seampilot
