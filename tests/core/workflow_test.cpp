// The seam-to-path workflow shared by the CLI and the GUI (core/workflow.h): loading errors name
// the file, step-by-step runs equal a full run, picks map input pixels onto the rectified view,
// and the order of the steps is enforced with messages.
#include "seampilot/core/workflow.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <optional>

#include "seampilot/core/scene_synth.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

std::filesystem::path samples() {
  return test::sourceDir() / "resources/samples";
}

JobFiles psvsFiles() {
  JobFiles files;
  files.rig = samples() / "psvs/psvs.yml";
  files.complex = samples() / "psvs/complex.png";
  files.handeye = samples() / "psvs/handeye.yml";
  files.flange = samples() / "psvs/flange.yml";
  return files;
}

JobFiles stereoFiles() {
  JobFiles files;
  files.mode = CaptureMode::kStereo;
  files.rig = samples() / "stereo";
  files.left = samples() / "stereo/left.png";
  files.right = samples() / "stereo/right.png";
  return files;
}

Pipeline darkLine() {
  return Pipeline::load(test::sourceDir() / "config/pipelines/dark_line_centre.yml").value();
}

SeamPick seedAt(cv::Point2d click) {
  SeamPick pick;
  pick.point = click;
  return pick;
}

bool sameMat(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

TEST(Workflow, LoadErrorsNameTheFile) {
  const auto dir = test::tempDir();
  auto expect_error = [](const JobFiles& files, const std::string& expected) {
    SeamJob job;
    const Status status = job.loadInputs(files);
    ASSERT_FALSE(status) << expected;
    EXPECT_THAT(status.message(), HasSubstr(expected));
    EXPECT_FALSE(job.hasInputs());
  };
  JobFiles files = psvsFiles();
  files.complex = dir / "none.png";
  expect_error(files, "complex image " + (dir / "none.png").string() + ": no such file");
  {
    std::ofstream garbage(dir / "garbage.png");
    garbage << "not a png";
  }
  files.complex = dir / "garbage.png";
  expect_error(files, "garbage.png: not a PNG, JPEG, TIFF, BMP, PNM or WebP image");
  cv::imwrite((dir / "small.png").string(), cv::Mat(100, 100, CV_8U, cv::Scalar(9)));
  files.complex = dir / "small.png";
  expect_error(files, "is 100x100 but the rig");
  files = psvsFiles();
  files.rig = samples() / "stereo";
  expect_error(files, "a PSVS needs a psvs.yml file, not a folder");
  files = psvsFiles();
  files.flange.clear();
  expect_error(files, "go together");
  files = psvsFiles();
  files.handeye = dir / "nohandeye.yml";
  expect_error(files, "nohandeye.yml");
  files = stereoFiles();
  files.rig = samples() / "psvs/psvs.yml";
  expect_error(files, "two cameras need a folder");
  files = stereoFiles();
  files.right = dir / "small.png";
  expect_error(files, "but right image " + (dir / "small.png").string() + " is 100x100");
}

TEST(Workflow, StepByStepEqualsAFullRun) {
  SeamJob full;
  ASSERT_TRUE(full.loadInputs(psvsFiles()));
  full.pipeline = darkLine();
  ASSERT_TRUE(full.runPipeline());
  SeamJob steps;
  ASSERT_TRUE(steps.loadInputs(psvsFiles()));
  steps.pipeline = darkLine();
  for (std::size_t i = 0; i < steps.pipeline.steps.size(); ++i) {
    EXPECT_FALSE(steps.pipelineComplete());
    ASSERT_TRUE(steps.runPipelineStep(i));
  }
  ASSERT_TRUE(steps.pipelineComplete());
  ASSERT_EQ(steps.outputs().reference.size(), full.outputs().reference.size());
  for (std::size_t i = 0; i < full.outputs().reference.size(); ++i)
    EXPECT_TRUE(sameMat(steps.outputs().reference[i], full.outputs().reference[i])) << "output " << i;
  EXPECT_TRUE(isBinaryImage(steps.outputs().reference_edges));
  // After an edit of step 2 only the input and step 1's output are kept; step 2 runs again.
  steps.keepOutputsBefore(1);
  EXPECT_EQ(steps.outputs().reference.size(), 2u);
  EXPECT_FALSE(steps.pipelineComplete());
  ASSERT_TRUE(steps.runPipelineStep(1));
  ASSERT_TRUE(steps.runPipelineStep(2));
  EXPECT_TRUE(sameMat(steps.outputs().reference_edges, full.outputs().reference_edges));
  EXPECT_THROW((void)steps.runPipelineStep(3), ContractError);
}

TEST(Workflow, CancelledRunIsAnErrorAndKeepsThePreviousOutputs) {
  SeamJob job;
  ASSERT_TRUE(job.loadInputs(psvsFiles()));
  job.pipeline = darkLine();
  ASSERT_TRUE(job.runPipeline());
  const cv::Mat edges = job.outputs().reference_edges;
  std::atomic<bool> cancel{true};
  JobProgress progress;
  progress.cancel = &cancel;
  const Status status = job.runPipeline(progress);
  ASSERT_FALSE(status);
  EXPECT_THAT(status.message(), HasSubstr("cancelled"));
  EXPECT_TRUE(sameMat(job.outputs().reference_edges, edges));
}

TEST(Workflow, StepsInTheWrongOrderAreMessages) {
  SeamJob job;
  ASSERT_TRUE(job.loadInputs(psvsFiles()));
  job.pipeline = darkLine();
  Status status = job.addPick(seedAt({110, 250}));
  EXPECT_THAT(status.message(), HasSubstr("run the pipeline"));
  ASSERT_TRUE(job.runPipeline());
  PathParameters parameters;
  EXPECT_THAT(job.correspond(parameters).message(), HasSubstr("pick at least one seam"));
  EXPECT_THAT(job.computePaths(parameters).message(), HasSubstr("corresponding edges first"));
  ASSERT_TRUE(job.addPick(seedAt({110, 250})));
  parameters.points = 2;
  EXPECT_THAT(job.correspond(parameters).message(), HasSubstr("points 2"));
  parameters.points = 100;
  parameters.max_seeds = 101;
  EXPECT_THAT(job.correspond(parameters).message(), HasSubstr("max seeds 101"));
  parameters.max_seeds = 20;
  parameters.depth = {500, 400};
  EXPECT_THAT(job.correspond(parameters).message(), HasSubstr("depth range"));
  parameters.depth = {};
  SeamPick flat_area = seedAt({10, 10});
  flat_area.kind = SeamPick::Kind::kArea;
  flat_area.size = {0, 5};
  EXPECT_THAT(job.addPick(flat_area).message(), HasSubstr("must be > 0"));
  ASSERT_TRUE(job.correspond(parameters));
  ASSERT_TRUE(job.computePaths(parameters));
  ASSERT_EQ(job.paths().size(), 1u);
  EXPECT_EQ(job.paths()[0].frame, "world");
  EXPECT_EQ(job.paths()[0].points.size(), 100u);
  EXPECT_EQ(job.matches().size(), 1u);
  // A new pipeline run drops the results but keeps the seams.
  ASSERT_TRUE(job.runPipeline());
  EXPECT_TRUE(job.paths().empty());
  EXPECT_EQ(job.seams().size(), 1u);
}

// Every seam is tried: one message names each that failed, and nothing is kept (a path with
// a weld left out is never produced).
TEST(Workflow, EverySeamThatFailsIsNamedAndNoneIsKept) {
  SeamJob job;
  ASSERT_TRUE(job.loadInputs(psvsFiles()));
  job.pipeline = darkLine();
  ASSERT_TRUE(job.runPipeline());
  ASSERT_TRUE(job.addPick(seedAt({110, 250})));
  ASSERT_TRUE(job.addPick(seedAt({154, 300})));
  PathParameters parameters;
  parameters.depth = {800, 3000};  // both copies are nearer than this
  const Status status = job.correspond(parameters);
  ASSERT_FALSE(status);
  EXPECT_THAT(status.message(), HasSubstr("seam 1: "));
  EXPECT_THAT(status.message(), HasSubstr("; seam 2: "));
  EXPECT_TRUE(job.correspondences().empty());
  parameters.depth = {};
  ASSERT_TRUE(job.correspond(parameters));
  EXPECT_EQ(job.correspondences().size(), 2u);
}

TEST(Workflow, StereoPicksAreMappedOntoTheRectifiedLeftImage) {
  SeamJob job;
  ASSERT_TRUE(job.loadInputs(stereoFiles()));
  EXPECT_FALSE(job.inputs().psvs());
  ASSERT_NE(job.inputs().rectifier, nullptr);
  const cv::Point2d input(341, 240);
  const cv::Point2d mapped = job.viewFromInput(input);
  EXPECT_EQ(mapped, job.inputs().rectifier->rectifiedFromLeft(input));
  EXPECT_GT(cv::norm(mapped - input), 0.5);  // a distorted, toed-in rig really moves pixels
  job.pipeline = darkLine();
  ASSERT_TRUE(job.runPipeline());
  EXPECT_EQ(job.outputs().other.size(), job.outputs().reference.size());
  int id = 0;
  ASSERT_TRUE(job.addPick(seedAt(input), &id));
  const Seam* seam = job.seams().find(id);
  ASSERT_NE(seam, nullptr);
  // The seam runs through the mapped click, not the raw one.
  double nearest = 1e9;
  for (const cv::Point& p : seam->pixels) nearest = std::min(nearest, cv::norm(cv::Point2d(p) - mapped));
  EXPECT_LE(nearest, 8.0);
  ASSERT_TRUE(job.correspond({}));
  ASSERT_TRUE(job.computePaths({}));
  EXPECT_EQ(job.paths()[0].frame, "left camera (M1, OpenCV frame)");
}

// Distance of p to the circle of `radius` about `centre` in the plane of `normal`.
double distanceToCircle(const Eigen::Vector3d& p, const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
                        double radius) {
  const Eigen::Vector3d r = p - centre;
  const double height = r.dot(normal);
  return std::hypot(height, (r - height * normal).norm() - radius);
}

// Drawn arcs are matched instead of refused: through three points (a kArc pick) and by centre
// and angles (SeamSet::addArc: its rasterised start, middle and end pixels), on the arc
// scene's seam (120 degrees of a 35 mm circle), drawn in the right copy.
TEST(Workflow, DrawnArcsAreMatchedAndBuiltIn3d) {
  SynthesisOptions options;
  options.scene.shape = SeamShape::kArc;
  const SynthesizedScene scene = synthesize(options);
  JobRig rig;
  rig.psvs = *scene.psvs;
  SeamJob job;
  ASSERT_TRUE(job.setInputs(rig, toGrey8(scene.complex), {}, "synthetic"));
  job.pipeline = darkLine();
  ASSERT_TRUE(job.runPipeline());
  const PsvsModel model(*scene.psvs);
  const auto& seam = scene.ground_truth.seams.at(0);
  const std::array<Eigen::Vector3d, 3> truth{seam.points.front(), scene.scene.cameraPoint({10, 0}), seam.points.back()};
  std::array<cv::Point2d, 3> pixels;
  for (size_t k = 0; k < 3; ++k) {
    const Eigen::Vector2d p = model.project(truth[k])->right;
    pixels[k] = {p.x(), p.y()};
  }
  SeamPick through_pick;
  through_pick.kind = SeamPick::Kind::kArc;
  through_pick.point = pixels[0];
  through_pick.through = pixels[1];
  through_pick.end = pixels[2];
  ASSERT_TRUE(job.addPick(through_pick));
  // By centre and angles: the image circle through the ends and the seam point that falls on
  // its angular middle (the image of a tilted 3D circle is no circle, so the true middle does
  // not: 5 px off). Found along the truth polyline, to within half a pixel (a precondition).
  auto lift = [](const cv::Point2d& p) { return Eigen::Vector3d(p.x, p.y, 0); };
  std::optional<CircularArc3> image_circle;
  double best_offset_px = std::numeric_limits<double>::infinity();
  for (size_t i = seam.points.size() / 10; i < seam.points.size() * 9 / 10; ++i) {
    const Eigen::Vector2d middle = model.project(seam.points[i])->right;
    auto circle = circularArcThrough(lift(pixels[0]), Eigen::Vector3d(middle.x(), middle.y(), 0), lift(pixels[2]));
    if (!circle) continue;
    const double offset_px = circle->radius * std::abs(circle->through_angle - circle->sweep / 2);
    if (offset_px < best_offset_px) {
      best_offset_px = offset_px;
      image_circle = *circle;
    }
  }
  ASSERT_TRUE(image_circle.has_value());
  ASSERT_LE(best_offset_px, 0.5);
  const double start_deg = radToDeg(std::atan2(image_circle->u_axis.y(), image_circle->u_axis.x()));
  // Image angles increase clockwise on screen (y down); the arc runs that way when its normal is +z.
  const double turn = image_circle->u_axis.cross(image_circle->v_axis).z() > 0 ? 1.0 : -1.0;
  ASSERT_TRUE(job.seams().addArc({image_circle->centre.x(), image_circle->centre.y()}, image_circle->radius, start_deg,
                                 start_deg + turn * radToDeg(image_circle->sweep)));
  // An arc by centre keeps its rasterised start and end only: the middle comes from its pixels.
  ASSERT_EQ(job.seams().seams().back().vertices.size(), 2u);
  PathParameters parameters;
  parameters.points = 41;
  ASSERT_TRUE(job.correspond(parameters));
  ASSERT_TRUE(job.computePaths(parameters));
  ASSERT_EQ(job.paths().size(), 2u);
  const Eigen::Vector3d centre = scene.scene.cameraPoint({-25, 0});
  const Eigen::Vector3d normal = scene.scene.camera_from_plate.linear() * Eigen::Vector3d::UnitZ();
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(job.correspondences()[i].shape, SeamCorrespondence::Shape::kArc) << "seam " << i;
    const SeamPath& path = job.paths()[i];
    ASSERT_EQ(path.points.size(), 41u);
    double worst = 0;
    for (const PathPoint& point : path.points)
      worst = std::max(worst, distanceToCircle(point.position, centre, normal, 35.0));
    const double start_error = (path.points.front().position - truth[0]).norm();
    const double end_error = (path.points.back().position - truth[2]).norm();
    std::printf("workflow arc %s: start %.3f mm, end %.3f mm, off the circle %.3f mm\n",
                i == 0 ? "through three points" : "by centre", start_error, end_error, worst);
    // Whole pixels (the seam set rounds), correlation in the complex image: the drawn-point bound.
    EXPECT_LE(start_error, 1.0);
    EXPECT_LE(end_error, 1.0);
    EXPECT_LE(worst, 1.0);
  }
}

}  // namespace
}  // namespace seampilot
