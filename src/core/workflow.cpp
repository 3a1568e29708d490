#include "seampilot/core/workflow.h"

#include <algorithm>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seampilot/core/drawn_segment.h"
#include "seampilot/core/image_file.h"
#include "seampilot/core/path_io.h"
#include "seampilot/core/rig_io.h"

namespace seampilot {
namespace {

cv::Mat greyOf(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

cv::Mat oneChannel(const cv::Mat& image) {
  return greyOf(image);
}

bool cancelled(const JobProgress& progress) {
  return progress.cancel != nullptr && progress.cancel->load();
}

}  // namespace

const char* captureModeName(CaptureMode mode) {
  return mode == CaptureMode::kPsvs ? "psvs" : "stereo";
}

Result<CaptureMode> captureModeFromString(const std::string& name) {
  if (name == "psvs") return CaptureMode::kPsvs;
  if (name == "stereo") return CaptureMode::kStereo;
  return Status::error("capture mode '" + name + "': use psvs or stereo");
}

const char* profileOptionName(SeamProfile profile) {
  switch (profile) {
    case SeamProfile::kDarkLine:
      return "line";
    case SeamProfile::kBrightLine:
      return "bright";
    case SeamProfile::kStep:
      return "step";
    case SeamProfile::kAuto:
      break;
  }
  return "auto";
}

Result<SeamProfile> profileFromOptionName(const std::string& name) {
  if (name == "auto") return SeamProfile::kAuto;
  if (name == "line") return SeamProfile::kDarkLine;
  if (name == "bright") return SeamProfile::kBrightLine;
  if (name == "step") return SeamProfile::kStep;
  return Status::error("profile '" + name + "': use auto, line, bright or step");
}

Status PathParameters::validate() const {
  if (max_seeds < 2 || max_seeds > 100)
    return Status::error(detail::concat("max seeds ", max_seeds, ": must be in 2..100"));
  if (points < 3 || points > 1000) return Status::error(detail::concat("points ", points, ": must be in 3..1000"));
  if (follow_ends_px < 0 || follow_ends_px > 10000) {
    return Status::error(detail::concat("follow ends ", follow_ends_px, " px: must be in 0..10000"));
  }
  if (!(depth.min_mm > 0 && depth.max_mm > depth.min_mm)) {
    return Status::error(detail::concat("depth range ", depth.min_mm, "..", depth.max_mm, " mm: need 0 < min < max"));
  }
  return Status::ok();
}

Result<cv::Mat> readWorkflowImage(const std::filesystem::path& file, const std::string& what) {
  auto image = readImageFile(file);
  if (!image) return Status::error(what + " image " + image.message());
  auto prepared = Pipeline::prepareInput(*image);
  if (!prepared) return Status::error(what + " image " + file.string() + ": " + prepared.message());
  return *prepared;
}

Result<JobRig> readJobRig(const JobFiles& files) {
  JobRig rig;
  rig.mode = files.mode;
  const std::string rig_name = files.rig.string();
  std::error_code error;
  if (files.mode == CaptureMode::kPsvs) {
    if (std::filesystem::is_directory(files.rig, error))
      return Status::error("--rig " + rig_name + ": a PSVS needs a psvs.yml file, not a folder");
    auto psvs = readPsvsRig(files.rig);
    if (!psvs) return psvs.status();
    rig.psvs = *psvs;
  } else {
    if (!std::filesystem::is_directory(files.rig, error)) {
      return Status::error("--rig " + rig_name + ": two cameras need a folder with intrinsics.yml and extrinsics.yml");
    }
    auto stereo = readStereoRig(files.rig);
    if (!stereo) return stereo.status();
    rig.stereo = *stereo;
  }
  if (files.handeye.empty() != files.flange.empty()) {
    return Status::error("the hand-eye (handeye.yml) and the flange pose (flange.yml) go together");
  }
  if (!files.handeye.empty()) {
    auto handeye = readHandEye(files.handeye);
    if (!handeye) return handeye.status();
    auto flange = readFlangePose(files.flange);
    if (!flange) return flange.status();
    rig.flange_from_camera = *handeye;
    rig.world_from_flange = *flange;
  }
  return rig;
}

Status SeamJob::loadInputs(const JobFiles& files) {
  auto rig = readJobRig(files);
  if (!rig) return rig.status();
  if (files.mode == CaptureMode::kPsvs) {
    auto image = readWorkflowImage(files.complex, "complex");
    if (!image) return image.status();
    if (image->cols != rig->psvs->image_width || image->rows != rig->psvs->image_height) {
      return Status::error(detail::concat("complex image ", files.complex.string(), " is ", image->cols, "x",
                                          image->rows, " but the rig ", files.rig.string(), " is for ",
                                          rig->psvs->image_width, "x", rig->psvs->image_height));
    }
    return setInputs(*rig, *image, {}, files.rig.string());
  }
  auto left = readWorkflowImage(files.left, "left");
  if (!left) return left.status();
  auto right = readWorkflowImage(files.right, "right");
  if (!right) return right.status();
  if (left->size() != right->size()) {
    return Status::error(detail::concat("left image ", files.left.string(), " is ", left->cols, "x", left->rows,
                                        " but right image ", files.right.string(), " is ", right->cols, "x",
                                        right->rows));
  }
  return setInputs(*rig, *left, *right, files.rig.string());
}

Status SeamJob::setInputs(const JobRig& rig, const cv::Mat& reference, const cv::Mat& other, const std::string& what) {
  auto inputs = std::make_shared<JobInputs>();
  inputs->rig = rig;
  if (rig.mode == CaptureMode::kPsvs) {
    SP_CHECK(rig.psvs.has_value(), "a PSVS job needs PSVS parameters");
    if (reference.cols != rig.psvs->image_width || reference.rows != rig.psvs->image_height) {
      return Status::error(detail::concat("complex image is ", reference.cols, "x", reference.rows, " but the rig ",
                                          what, " is for ", rig.psvs->image_width, "x", rig.psvs->image_height));
    }
    inputs->reference_image = inputs->other_image = reference;
    inputs->camera_frame = "PSVS real camera (OpenCV frame)";
  } else {
    SP_CHECK(rig.stereo.has_value(), "a stereo job needs a stereo rig");
    if (reference.size() != other.size()) {
      return Status::error(detail::concat("left image is ", reference.cols, "x", reference.rows, " but right image is ",
                                          other.cols, "x", other.rows));
    }
    StereoRig sized = *rig.stereo;
    if (sized.left.width == 0) {
      sized.left.width = sized.right.width = reference.cols;
      sized.left.height = sized.right.height = reference.rows;
    } else if (sized.left.width != reference.cols || sized.left.height != reference.rows) {
      return Status::error(detail::concat("images are ", reference.cols, "x", reference.rows, " but the rig ", what,
                                          " is calibrated for ", sized.left.width, "x", sized.left.height));
    }
    if (Status status = sized.validate(); !status) return Status::error(what + ": " + status.message());
    inputs->rig.stereo = sized;
    auto rectifier = std::make_shared<StereoRectifier>(sized);
    auto rectified = rectifier->rectify(reference, other);
    if (!rectified) return rectified.status();
    inputs->rectifier = rectifier;
    inputs->reference_image = rectified->left;
    inputs->other_image = rectified->right;
    inputs->camera_frame = "left camera (M1, OpenCV frame)";
  }
  inputs_ = std::move(inputs);
  outputs_.reset();
  seams_ = SeamSet(inputs_->reference_image.size());
  clearResults();
  return Status::ok();
}

const JobInputs& SeamJob::inputs() const {
  SP_CHECK(inputs_ != nullptr, "SeamJob::inputs() before loadInputs()");
  return *inputs_;
}

void SeamJob::setPoses(std::optional<Isometry3> flange_from_camera, std::optional<Isometry3> world_from_flange) {
  SP_CHECK(inputs_ != nullptr, "SeamJob::setPoses() before loadInputs()");
  SP_CHECK(flange_from_camera.has_value() == world_from_flange.has_value(), "hand-eye and flange go together");
  auto inputs = std::make_shared<JobInputs>(*inputs_);
  inputs->rig.flange_from_camera = flange_from_camera;
  inputs->rig.world_from_flange = world_from_flange;
  inputs_ = std::move(inputs);
}

Pipeline SeamJob::defaultPipeline() {
  std::vector<PipelineStep> steps(2);
  steps[0].op = "gaussian";
  steps[0].params = {{"ksize", 5}, {"sigma", 1.2}};
  steps[1].op = "canny";
  steps[1].params = {{"low", 40}, {"high", 120}};
  return Pipeline(steps);
}

const JobPipelineOutputs& SeamJob::outputs() const {
  static const JobPipelineOutputs kNone;
  return outputs_ ? *outputs_ : kNone;
}

void SeamJob::keepOutputsBefore(std::size_t step) {
  if (!outputs_) return;
  auto outputs = std::make_shared<JobPipelineOutputs>();
  outputs->reference = outputs_->reference;
  outputs->other = outputs_->other;
  if (outputs->reference.size() > step + 1) outputs->reference.resize(step + 1);
  if (outputs->other.size() > step + 1) outputs->other.resize(step + 1);
  outputs_ = std::move(outputs);
  clearResults();
}

Status SeamJob::runPipeline(const JobProgress& progress) {
  SP_CHECK(inputs_ != nullptr, "SeamJob::runPipeline() before loadInputs()");
  auto outputs = std::make_shared<JobPipelineOutputs>();
  const std::size_t views = inputs_->psvs() ? 1 : 2;
  const std::size_t steps = pipeline.steps.size();
  RunOptions options;
  options.cancel = progress.cancel;
  for (std::size_t view = 0; view < views; ++view) {
    if (progress.progress) {
      options.progress = [&](std::size_t done, std::size_t) { progress.progress(view * steps + done, views * steps); };
    }
    const char* name = inputs_->psvs() ? "complex" : (view == 0 ? "left" : "right");
    auto run = pipeline.run(view == 0 ? inputs_->reference_image : inputs_->other_image, options);
    if (!run) return Status::error(detail::concat("pipeline on the ", name, " image: ", run.message()));
    (view == 0 ? outputs->reference : outputs->other) = std::move(*run);
  }
  outputs->reference_edges = oneChannel(outputs->reference.back());
  outputs->other_edges = inputs_->psvs() ? outputs->reference_edges : oneChannel(outputs->other.back());
  outputs_ = std::move(outputs);
  clearResults();
  return Status::ok();
}

Status SeamJob::runPipelineStep(std::size_t index, const JobProgress& progress) {
  SP_CHECK(inputs_ != nullptr, "SeamJob::runPipelineStep() before loadInputs()");
  SP_CHECK_LT(index, pipeline.steps.size(), "step index");
  auto outputs = std::make_shared<JobPipelineOutputs>();
  if (outputs_) {
    outputs->reference = outputs_->reference;
    outputs->other = outputs_->other;
  }
  if (outputs->reference.empty()) {
    auto reference = Pipeline::prepareInput(inputs_->reference_image);
    if (!reference) return reference.status();
    outputs->reference = {*reference};
    if (!inputs_->psvs()) {
      auto other = Pipeline::prepareInput(inputs_->other_image);
      if (!other) return other.status();
      outputs->other = {*other};
    }
  }
  SP_CHECK_LE(index + 1, outputs->reference.size(), "step ", index + 1, " needs the output of the step before");
  outputs->reference.resize(index + 1);
  if (!outputs->other.empty()) outputs->other.resize(index + 1);
  RunOptions options;
  options.cancel = progress.cancel;
  const std::size_t views = inputs_->psvs() ? 1 : 2;
  for (std::size_t view = 0; view < views; ++view) {
    auto& list = view == 0 ? outputs->reference : outputs->other;
    const char* name = inputs_->psvs() ? "complex" : (view == 0 ? "left" : "right");
    auto out = pipeline.runStep(index, list.back(), options);
    if (!out) return Status::error(detail::concat("pipeline on the ", name, " image: ", out.message()));
    list.push_back(*out);
    if (progress.progress) progress.progress(view + 1, views);
  }
  if (outputs->complete(pipeline)) {
    outputs->reference_edges = oneChannel(outputs->reference.back());
    outputs->other_edges = inputs_->psvs() ? outputs->reference_edges : oneChannel(outputs->other.back());
  }
  outputs_ = std::move(outputs);
  clearResults();
  return Status::ok();
}

cv::Point2d SeamJob::viewFromInput(const cv::Point2d& pixel) const {
  if (inputs_ && inputs_->rectifier) return inputs_->rectifier->rectifiedFromLeft(pixel);
  return pixel;
}

Status SeamJob::addPick(const SeamPick& pick, int* new_id) {
  if (!pipelineComplete()) return Status::error("run the pipeline before picking seams");
  const cv::Mat& edges = outputs_->reference_edges;
  if (pick.kind == SeamPick::Kind::kArea) {
    if (!(pick.size.width > 0 && pick.size.height > 0)) return Status::error("the area's width and height must be > 0");
    const cv::Point2d corner = viewFromInput(pick.point);
    const cv::Point2d far_corner = viewFromInput(pick.point + cv::Point2d(pick.size.width, pick.size.height));
    const cv::Rect area(cv::Point(cvFloor(std::min(corner.x, far_corner.x)), cvFloor(std::min(corner.y, far_corner.y))),
                        cv::Point(cvCeil(std::max(corner.x, far_corner.x)), cvCeil(std::max(corner.y, far_corner.y))));
    return seams_.addByArea(edges, area, new_id);
  }
  if (pick.kind == SeamPick::Kind::kArc) {
    // Through the three mapped points: a circle in the input image is not one after
    // rectification, but only the three points are matched and built in 3D.
    auto view_pixel = [&](const cv::Point2d& p) {
      const cv::Point2d q = viewFromInput(p);
      return cv::Point(cvRound(q.x), cvRound(q.y));
    };
    return seams_.addArcThrough(view_pixel(pick.point), view_pixel(pick.through), view_pixel(pick.end), new_id);
  }
  if (pick.kind == SeamPick::Kind::kLine) {
    const cv::Point2d start = viewFromInput(pick.point), end = viewFromInput(pick.end);
    return seams_.addLine(cv::Point(cvRound(start.x), cvRound(start.y)), cv::Point(cvRound(end.x), cvRound(end.y)),
                          new_id);
  }
  const cv::Point2d click = viewFromInput(pick.point);
  return seams_.addBySeed(edges, cv::Point(cvRound(click.x), cvRound(click.y)), pick.click_radius, new_id);
}

std::unique_ptr<MatchGeometry> SeamJob::geometry(const DepthRange& depth) const {
  SP_CHECK(inputs_ != nullptr, "SeamJob::geometry() before loadInputs()");
  if (inputs_->psvs()) return std::make_unique<PsvsMatchGeometry>(*inputs_->rig.psvs, depth);
  return std::make_unique<RectifiedStereoGeometry>(inputs_->rectifier->rectification(), depth);
}

namespace {

// Distance from p to the polyline through `vertices`.
double distanceToPolyline(const cv::Point2d& p, const std::vector<cv::Point>& vertices) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k + 1 < vertices.size(); ++k) {
    const cv::Point2d a(vertices[k]), b(vertices[k + 1]);
    const cv::Point2d ab = b - a;
    const double length2 = ab.dot(ab);
    const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
    best = std::min(best, cv::norm(a + t * ab - p));
  }
  return best;
}

// A drawn seam's correspondence: lines and polylines through their points; an arc (its pixels
// leave the polyline through its points) by its start, a point on it and its end.
Result<SeamCorrespondence> correspondDrawn(const Seam& seam, const ViewImages& images, const MatchGeometry& geometry,
                                           const PathParameters& parameters) {
  EndpointMatchOptions options;
  // With a chosen profile the points are taken to lie on seams of that profile and are refined.
  if (parameters.profile != SeamProfile::kAuto) options.edge_profile = parameters.profile;
  const bool straight =
      seam.vertices.size() >= 2 && std::all_of(seam.path.begin(), seam.path.end(), [&](const cv::Point& pixel) {
        return distanceToPolyline(cv::Point2d(pixel), seam.vertices) <= 1.0;
      });
  if (straight) {
    std::vector<cv::Point2d> vertices(seam.vertices.begin(), seam.vertices.end());
    return correspondDrawnPolyline(images.reference_grey, images.other_grey, vertices, geometry, options);
  }
  // addArcThrough keeps its three points; addArc its rasterised start and end, and the middle
  // of the pixels in drawing order is on the arc.
  if (seam.vertices.size() == 3) {
    return correspondDrawnArc(images.reference_grey, images.other_grey, seam.vertices[0], seam.vertices[1],
                              seam.vertices[2], geometry, options);
  }
  if (seam.vertices.size() == 2 && !seam.path.empty()) {
    return correspondDrawnArc(images.reference_grey, images.other_grey, seam.vertices[0],
                              seam.path[seam.path.size() / 2], seam.vertices[1], geometry, options);
  }
  return Status::error(detail::concat("a drawn seam of ", seam.vertices.size(),
                                      " points whose pixels leave the lines between them cannot be matched"));
}

}  // namespace

Status SeamJob::correspond(const PathParameters& parameters, const JobProgress& progress) {
  if (Status status = parameters.validate(); !status) return status;
  if (!pipelineComplete()) return Status::error("run the pipeline before the correspondence");
  if (seams_.empty()) return Status::error("pick at least one seam first");
  const auto geometry_of_rig = geometry(parameters.depth);
  CorrespondenceOptions options;
  options.max_seeds = parameters.max_seeds;
  options.profile = parameters.profile;
  options.follow_ends_px = parameters.follow_ends_px;
  const ViewImages images{greyOf(inputs_->reference_image), greyOf(inputs_->other_image), outputs_->reference_edges,
                          outputs_->other_edges};
  std::vector<SeamCorrespondence> correspondences;
  std::vector<int> ids;
  correspondences.reserve(seams_.size());
  std::size_t done = 0;
  // Every seam is tried, so one message names all that failed (a path with a seam left out
  // is never produced: the welds would be incomplete).
  std::string failures;
  for (const Seam& seam : seams_.seams()) {
    if (cancelled(progress)) return Status::error("cancelled before seam " + std::to_string(seam.id));
    auto correspondence = seam.origin == Seam::Origin::Drawn
                              ? correspondDrawn(seam, images, *geometry_of_rig, parameters)
                              : correspondSeam(images, seam.pixels, *geometry_of_rig, options);
    if (progress.progress) progress.progress(++done, seams_.size());
    if (!correspondence) {
      failures += detail::concat(failures.empty() ? "" : "; ", "seam ", seam.id, ": ", correspondence.message());
      continue;
    }
    correspondences.push_back(std::move(*correspondence));
    ids.push_back(seam.id);
  }
  if (!failures.empty()) return Status::error(failures);
  correspondences_ = std::move(correspondences);
  correspondence_ids_ = std::move(ids);
  paths_.clear();
  return Status::ok();
}

Status SeamJob::computePaths(const PathParameters& parameters) {
  if (Status status = parameters.validate(); !status) return status;
  if (correspondences_.empty()) return Status::error("find the corresponding edges first");
  const auto geometry_of_rig = geometry(parameters.depth);
  PathOptions options;
  options.points = parameters.points;
  options.flange_from_camera = inputs_->rig.flange_from_camera;
  options.world_from_flange = inputs_->rig.world_from_flange;
  std::vector<SeamPath> paths;
  for (std::size_t i = 0; i < correspondences_.size(); ++i) {
    const int id = correspondence_ids_[i];
    auto path = computeSeamPath(correspondences_[i], *geometry_of_rig, options, inputs_->camera_frame);
    if (!path) return Status::error(detail::concat("seam ", id, ": ", path.message()));
    path->seam_id = id;
    const Seam* seam = seams_.find(id);
    if (seam != nullptr) path->colour = colourHex(seam->color);
    paths.push_back(std::move(*path));
  }
  paths_ = std::move(paths);
  return Status::ok();
}

std::vector<SeamMatches> SeamJob::matches() const {
  std::vector<SeamMatches> matches;
  for (std::size_t i = 0; i < correspondences_.size(); ++i) {
    const Seam* seam = seams_.find(correspondence_ids_[i]);
    matches.push_back({correspondence_ids_[i], seam != nullptr ? colourHex(seam->color) : std::string("#ff0000"),
                       &correspondences_[i]});
  }
  return matches;
}

void SeamJob::clearResults() {
  correspondences_.clear();
  correspondence_ids_.clear();
  paths_.clear();
}

}  // namespace seampilot
