// Project files (.seampilot): round trip of every field, relative file references, every bad
// key named in the error, atomic writes, and seams restored exactly onto a job.
#include "seampilot/core/project.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "seampilot/core/path_io.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

std::filesystem::path sampleDir() {
  return test::sourceDir() / "resources/samples";
}

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeText(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
}

Project exampleProject(const std::filesystem::path& data) {
  Project project;
  project.files.mode = CaptureMode::kPsvs;
  project.files.rig = data / "psvs.yml";
  project.files.complex = data / "complex.png";
  project.files.handeye = data / "handeye.yml";
  project.files.flange = data / "flange.yml";
  std::vector<PipelineStep> steps(3);
  steps[0].op = "gaussian";
  steps[0].params = {{"ksize", 3}};
  steps[1].op = "otsu";
  steps[1].params = {{"invert", 1}};
  steps[2].op = "thin";
  project.pipeline = Pipeline(steps);
  project.parameters.max_seeds = 37;
  project.parameters.points = 55;
  project.parameters.follow_ends_px = 250;
  project.parameters.profile = SeamProfile::kStep;
  project.parameters.depth = {150.5, 2500.25};
  project.click_radius = 6;
  project.seam_image_size = {512, 512};
  ProjectSeam edge;
  edge.id = 1;
  edge.colour = cv::Scalar(0, 0, 255);
  edge.pick = SeamPick{SeamPick::Kind::kSeed, {110, 250}, {}, 6, {}};
  edge.pixels = {{10, 20}, {11, 20}, {12, 21}};
  ProjectSeam area;
  area.id = 3;
  area.colour = cv::Scalar(255, 0, 0);
  area.pick = SeamPick{SeamPick::Kind::kArea, {40.5, 50}, {20, 30.25}, 8, {}};
  ProjectSeam drawn;
  drawn.id = 4;
  drawn.colour = cv::Scalar(0, 200, 0);
  drawn.origin = Seam::Origin::Drawn;
  drawn.vertices = {{100, 100}, {120, 110}, {130, 140}};
  drawn.pixels = {{100, 100}, {101, 100}};
  ProjectSeam line;  // --line: a drawn segment whose end points are matched by correlation
  line.id = 5;
  line.colour = cv::Scalar(10, 20, 30);
  line.origin = Seam::Origin::Drawn;
  line.pick = SeamPick{SeamPick::Kind::kLine, {10.5, 20}, {}, 8, {60, 70.25}};
  line.vertices = {{11, 20}, {60, 70}};
  line.pixels = {{11, 20}, {12, 21}};
  project.seams = {edge, area, drawn, line};
  SeamPath path;
  path.seam_id = 1;
  path.colour = "#ff0000";
  path.frame = "world";
  path.length_mm = 41.25;
  for (int i = 0; i < 3; ++i) {
    PathPoint point;
    point.position = {1.0 / 3 + i, -2.5 * i, 400.125};
    point.angles = {0.1 * i, -0.2, 0.3};
    point.rotation = rotationFromSeedEuler(point.angles);
    point.residual_px = 0.01 * i;
    point.sigma_mm = 0.07;
    point.reference_pixel = {100.25, 200.5};
    point.other_pixel = {300.75, 200.5};
    point.polyline = i == 2 ? 1 : 0;
    point.interpolated = i == 1;
    path.points.push_back(point);
  }
  project.results = {path};
  return project;
}

TEST(Project, RoundTripKeepsEveryField) {
  const auto data = test::tempDir() / "data";
  const auto file = test::tempDir() / "projects" / "job.seampilot";
  std::filesystem::create_directories(file.parent_path());
  const Project written = exampleProject(data);
  ASSERT_TRUE(writeProject(file, written));
  const std::string text = readText(file);
  // File references are relative to the project's folder.
  EXPECT_THAT(text, HasSubstr("../data/complex.png"));
  EXPECT_THAT(text, HasSubstr("../data/psvs.yml"));
  auto read = readProject(file);
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(read->files.mode, CaptureMode::kPsvs);
  EXPECT_EQ(read->files.rig, (data / "psvs.yml").lexically_normal());
  EXPECT_EQ(read->files.complex, (data / "complex.png").lexically_normal());
  EXPECT_EQ(read->files.handeye, (data / "handeye.yml").lexically_normal());
  EXPECT_EQ(read->files.flange, (data / "flange.yml").lexically_normal());
  EXPECT_EQ(read->pipeline, written.pipeline);
  EXPECT_EQ(read->parameters.max_seeds, 37);
  EXPECT_EQ(read->parameters.points, 55);
  EXPECT_EQ(read->parameters.follow_ends_px, 250);
  EXPECT_EQ(read->parameters.profile, SeamProfile::kStep);
  EXPECT_EQ(read->parameters.depth.min_mm, 150.5);
  EXPECT_EQ(read->parameters.depth.max_mm, 2500.25);
  EXPECT_EQ(read->click_radius, 6);
  EXPECT_EQ(read->seam_image_size, cv::Size(512, 512));
  ASSERT_EQ(read->seams.size(), 4u);
  for (size_t i = 0; i < 4; ++i) EXPECT_TRUE(read->seams[i] == written.seams[i]) << "seam " << i;
  ASSERT_EQ(read->results.size(), 1u);
  const SeamPath& path = read->results[0];
  EXPECT_EQ(path.seam_id, 1);
  EXPECT_EQ(path.colour, "#ff0000");
  EXPECT_EQ(path.frame, "world");
  EXPECT_EQ(path.length_mm, 41.25);
  ASSERT_EQ(path.points.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const PathPoint& a = path.points[i];
    const PathPoint& b = written.results[0].points[i];
    EXPECT_EQ(a.position, b.position);  // 17 significant digits: bit for bit
    EXPECT_NEAR(a.angles.yaw, b.angles.yaw, 1e-15);
    EXPECT_NEAR(a.angles.pitch, b.angles.pitch, 1e-15);
    EXPECT_NEAR(a.angles.roll, b.angles.roll, 1e-15);
    EXPECT_MATRIX_NEAR(a.rotation, b.rotation, 1e-14);
    EXPECT_EQ(a.residual_px, b.residual_px);
    EXPECT_EQ(a.sigma_mm, b.sigma_mm);
    EXPECT_EQ(a.reference_pixel, b.reference_pixel);
    EXPECT_EQ(a.other_pixel, b.other_pixel);
    EXPECT_EQ(a.polyline, b.polyline);
    EXPECT_EQ(a.interpolated, b.interpolated);
  }
  // Writing what was read gives the same file.
  ASSERT_TRUE(writeProject(file, *read));
  EXPECT_EQ(readText(file), text);
}

TEST(Project, StereoProjectRoundTrip) {
  const auto file = test::tempDir() / "stereo.seampilot";
  Project project;
  project.files.mode = CaptureMode::kStereo;
  project.files.rig = test::tempDir() / "rig";
  project.files.left = test::tempDir() / "left.png";
  project.files.right = test::tempDir() / "right.png";
  project.pipeline = SeamJob::defaultPipeline();
  ASSERT_TRUE(writeProject(file, project));
  auto read = readProject(file);
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(read->files.mode, CaptureMode::kStereo);
  EXPECT_EQ(read->files.left, project.files.left);
  EXPECT_EQ(read->files.right, project.files.right);
  EXPECT_EQ(read->files.rig, project.files.rig);
  EXPECT_TRUE(read->files.handeye.empty());
  EXPECT_TRUE(read->seams.empty());
  EXPECT_TRUE(read->results.empty());
  EXPECT_EQ(read->pipeline, project.pipeline);
}

TEST(Project, EveryBadKeyIsNamed) {
  const auto file = test::tempDir() / "job.seampilot";
  ASSERT_TRUE(writeProject(file, exampleProject(test::tempDir())));
  const std::string good = readText(file);
  struct Case {
    std::string from, to, expected;
  };
  const std::vector<Case> cases = {
      {"format: seampilot-project", "format: something-else", "key 'format': must be seampilot-project"},
      {"format: seampilot-project", "formatx: seampilot-project", "key 'format': missing"},
      {"version: 1", "version: 2", "key 'version'"},
      {"version: 1", "version: 1.5", "key 'version'"},
      {"capture_mode: psvs", "capture_mode: mono", "key 'capture_mode': use psvs or stereo"},
      {"rig: \"psvs.yml\"", "rig: \"\"", "key 'rig': must name a file"},
      {"rig: \"psvs.yml\"", "rigx: \"psvs.yml\"", "key 'rig': missing"},
      {"complex: \"complex.png\"", "compl: \"complex.png\"", "key 'images.complex': missing"},
      {"handeye: \"handeye.yml\"", "handeyex: \"handeye.yml\"", "key 'handeye': handeye and flange go together"},
      {"op: gaussian", "op: blur3", "key 'pipeline[1].op': unknown operation"},
      {"ksize: 3.", "size: 3.", "key 'pipeline[1].size': not a parameter"},
      {"ksize: 3.", "ksize: 4.", "key 'pipeline': step 1 (gaussian)"},
      {"ksize: 3.", "ksize: abc", "key 'pipeline[1].ksize': must be a number"},
      {"op: otsu", "opx: otsu", "key 'pipeline[2].op': missing"},
      {"max_seeds: 37", "max_seeds: 1", "key 'path.max_seeds': must be in 2..100"},
      {"follow_ends_px: 250", "follow_ends_px: -5", "key 'path.follow_ends_px': must be in 0..10000"},
      {"points: 55", "points: 1001", "key 'path.points': must be in 3..1000"},
      {"profile: step", "profile: wavy", "key 'path.profile'"},
      {"min_depth_mm: 1.5050000000000000e+02", "min_depth_mm: -1.", "key 'path.min_depth_mm': must be > 0"},
      {"max_depth_mm: 2.5002500000000000e+03", "max_depth_mm: 100.", "key 'path.max_depth_mm'"},
      {"click_radius: 6", "click_radius: -1", "key 'path.click_radius'"},
      {"image_width: 512", "image_width: 0", "key 'seams.image_width'"},
      {"id: 3", "id: 1", "key 'seams.list[2].id': ids must increase"},
      {"colour: \"#0000ff\"", "colour: \"blue\"", "key 'seams.list[2].colour': must be #rrggbb"},
      {"origin: drawn", "origin: painted", "key 'seams.list[3].origin'"},
      {"kind: area", "kind: lasso", "key 'seams.list[2].pick.kind'"},
      {"width: 20.", "width: -20.", "key 'seams.list[2].pick.width': must be > 0"},
      {"pixels: [ 10, 20, 11, 20, 12, 21 ]", "pixels: [ 10, 20, 11, 20, 12 ]", "key 'seams.list[1].pixels'"},
      {"pixels: [ 10, 20, 11, 20, 12, 21 ]", "pixels: [ 10, 20, 11, 20, 12, 999 ]", "pixel outside"},
      {"pixels: [ 10, 20, 11, 20, 12, 21 ]", "pixels: [ 10, 20, 11.5, 20, 12, 21 ]", "must be integers"},
      {"frame: world", "frame: 5", "key 'results[1].frame': must be a string"},
      {"length_mm: 4.1250000000000000e+01", "length_mm: .nan", "key 'results[1].length_mm': must be finite"},
      {"seam: 1", "seam: one", "key 'results[1].seam'"},
  };
  for (const Case& c : cases) {
    const auto at = good.find(c.from);
    ASSERT_NE(at, std::string::npos) << "the written file has no '" << c.from << "':\n" << good;
    std::string bad = good;
    bad.replace(at, c.from.size(), c.to);
    const auto bad_file = test::tempDir() / "bad.seampilot";
    writeText(bad_file, bad);
    auto read = readProject(bad_file);
    ASSERT_FALSE(read) << c.to;
    EXPECT_THAT(read.message(), HasSubstr(bad_file.string())) << c.to;
    EXPECT_THAT(read.message(), HasSubstr(c.expected)) << c.to;
  }
  // The results' point list must hold whole rows.
  {
    std::string bad = good;
    const auto at = bad.find("points: [ ");
    ASSERT_NE(at, std::string::npos);
    bad.insert(at + 10, "1., ");
    writeText(test::tempDir() / "bad.seampilot", bad);
    auto read = readProject(test::tempDir() / "bad.seampilot");
    ASSERT_FALSE(read);
    EXPECT_THAT(read.message(), HasSubstr("key 'results[1].points': must hold a multiple of 14 numbers"));
  }
}

TEST(Project, MissingEmptyAndUnparsableFiles) {
  auto missing = readProject(test::tempDir() / "none.seampilot");
  ASSERT_FALSE(missing);
  EXPECT_THAT(missing.message(), HasSubstr("none.seampilot"));
  writeText(test::tempDir() / "empty.seampilot", "");
  auto empty = readProject(test::tempDir() / "empty.seampilot");
  ASSERT_FALSE(empty);
  EXPECT_THAT(empty.message(), HasSubstr("empty.seampilot"));
  writeText(test::tempDir() / "garbage.seampilot", "%YAML:1.0\n---\nformat: [ unclosed\n");
  auto garbage = readProject(test::tempDir() / "garbage.seampilot");
  ASSERT_FALSE(garbage);
  EXPECT_THAT(garbage.message(), HasSubstr("garbage.seampilot"));
}

TEST(Project, RefusedWritesKeepThePreviousFile) {
  const auto file = test::tempDir() / "job.seampilot";
  writeText(file, "previous\n");
  Project project = exampleProject(test::tempDir());
  project.parameters.points = 2;
  Status status = writeProject(file, project);
  ASSERT_FALSE(status);
  EXPECT_THAT(status.message(), HasSubstr("nothing written"));
  project = exampleProject(test::tempDir());
  project.pipeline.steps[0].params["ksize"] = 4;
  EXPECT_FALSE(writeProject(file, project));
  project = exampleProject(test::tempDir());
  project.files.rig.clear();
  EXPECT_FALSE(writeProject(file, project));
  EXPECT_EQ(readText(file), "previous\n");
  // An unwritable folder: an error naming the file, nothing left behind.
  status = writeProject("/proc/seampilot/job.seampilot", exampleProject(test::tempDir()));
  ASSERT_FALSE(status);
  EXPECT_THAT(status.message(), HasSubstr("/proc/seampilot/job.seampilot"));
}

TEST(Project, SeamsRestoreExactlyOntoAJob) {
  SeamJob job;
  JobFiles files;
  files.rig = sampleDir() / "psvs/psvs.yml";
  files.complex = sampleDir() / "psvs/complex.png";
  ASSERT_TRUE(job.loadInputs(files));
  auto pipeline = Pipeline::load(test::sourceDir() / "config/pipelines/dark_line_centre.yml");
  ASSERT_TRUE(pipeline);
  job.pipeline = *pipeline;
  ASSERT_TRUE(job.runPipeline());
  std::map<int, SeamPick> picks;
  int id = 0;
  const SeamPick first{SeamPick::Kind::kSeed, {110, 250}, {}, 8, {}};
  ASSERT_TRUE(job.addPick(first, &id));
  picks[id] = first;
  const SeamPick second{SeamPick::Kind::kSeed, {154, 300}, {}, 8, {}};
  ASSERT_TRUE(job.addPick(second, &id));
  ASSERT_TRUE(job.seams().remove(id));  // id 2 is skipped from now on
  const SeamPick third{SeamPick::Kind::kSeed, {181, 265}, {}, 8, {}};
  ASSERT_TRUE(job.addPick(third, &id));
  picks[id] = third;
  ASSERT_TRUE(job.seams().erase(cv::Rect(100, 240, 6, 6)));  // part of seam 1 erased
  ASSERT_TRUE(job.seams().addPolyline({{20, 20}, {60, 40}, {80, 90}}, &id));
  ASSERT_TRUE(job.seams().recolor(id, cv::Scalar(10, 20, 30)));
  // Arcs through three points: without a pick (two cameras keep none) the saved pixels say
  // arc, with one (PSVS) its kind does; the first partly erased.
  ASSERT_TRUE(job.seams().addArcThrough({200, 400}, {240, 430}, {290, 405}, &id));
  ASSERT_TRUE(job.seams().erase(cv::Rect(238, 425, 6, 10)));
  const SeamPick arc{SeamPick::Kind::kArc, {300.5, 100}, {}, 8, {380, 120.25}, {340, 141}};
  ASSERT_TRUE(job.seams().addArcThrough({301, 100}, {340, 141}, {380, 120}, &id));
  picks[id] = arc;
  const auto saved = projectSeamsFrom(job.seams(), picks);
  ASSERT_EQ(saved.size(), 5u);
  EXPECT_EQ(saved[1].id, 3);
  EXPECT_TRUE(saved[1].pick.has_value());
  EXPECT_FALSE(saved[2].pick.has_value());
  EXPECT_FALSE(saved[3].pick.has_value());
  ASSERT_TRUE(saved[4].pick.has_value());

  // Through a file, onto a fresh job whose pipeline has NOT run: pixels need no edges.
  Project project;
  project.files = files;
  project.pipeline = job.pipeline;
  project.seam_image_size = job.seams().imageSize();
  project.seams = saved;
  const auto file = test::tempDir() / "seams.seampilot";
  ASSERT_TRUE(writeProject(file, project));
  auto read = readProject(file);
  ASSERT_TRUE(read) << read.message();
  ASSERT_EQ(read->seams.size(), saved.size());
  EXPECT_TRUE(read->seams[4] == saved[4]) << "the arc's pick (through point) round-trips";
  SeamJob restored;
  ASSERT_TRUE(restored.loadInputs(read->files));
  Status status = restoreProjectSeams(read->seams, restored);
  ASSERT_TRUE(status) << status.message();
  ASSERT_EQ(restored.seams().size(), job.seams().size());
  for (size_t i = 0; i < job.seams().size(); ++i) {
    const Seam& a = job.seams().seams()[i];
    const Seam& b = restored.seams().seams()[i];
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.color, b.color);
    EXPECT_EQ(a.origin, b.origin);
    EXPECT_EQ(a.pixels, b.pixels) << "seam " << a.id;
  }
  EXPECT_FALSE(restored.seams().canUndo());

  // Picks only: picked again once the pipeline ran, giving the pixels the picks gave.
  std::vector<ProjectSeam> picks_only = {saved[0], saved[1]};
  for (auto& seam : picks_only) seam.pixels.clear();
  SeamJob repicked;
  ASSERT_TRUE(repicked.loadInputs(files));
  EXPECT_FALSE(restoreProjectSeams(picks_only, repicked));  // no pipeline yet
  repicked.pipeline = job.pipeline;
  ASSERT_TRUE(repicked.runPipeline());
  ASSERT_TRUE(restoreProjectSeams(picks_only, repicked));
  ASSERT_EQ(repicked.seams().size(), 2u);
  EXPECT_EQ(repicked.seams().seams()[1].id, 3);
  EXPECT_EQ(repicked.seams().seams()[1].pixels, job.seams().seams()[1].pixels);
}

TEST(Project, BundledSampleProjectOpensAndRuns) {
  auto project = readProject(sampleDir() / "sample.seampilot");
  ASSERT_TRUE(project) << project.message();
  EXPECT_EQ(project->files.mode, CaptureMode::kPsvs);
  SeamJob job;
  ASSERT_TRUE(job.loadInputs(project->files));
  job.pipeline = project->pipeline;
  ASSERT_TRUE(job.runPipeline());
  EXPECT_TRUE(isBinaryImage(job.outputs().reference_edges));
  ASSERT_TRUE(job.addPick({SeamPick::Kind::kSeed, {110, 250}, {}, project->click_radius, {}}));
  ASSERT_TRUE(job.correspond(project->parameters));
  ASSERT_TRUE(job.computePaths(project->parameters));
  ASSERT_EQ(job.paths().size(), 1u);
  EXPECT_EQ(job.paths()[0].points.size(), static_cast<size_t>(project->parameters.points));
  EXPECT_EQ(job.paths()[0].frame, "world");
}

}  // namespace
}  // namespace seampilot
