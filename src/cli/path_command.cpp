// seampilot-cli path: images -> pipeline -> picked seams -> correspondence -> weld path.
#include <chrono>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <ostream>
#include <sstream>

#include "commands.h"
#include "seampilot/core/atomic_file.h"
#include "seampilot/core/correspondence.h"
#include "seampilot/core/path_io.h"
#include "seampilot/core/pipeline.h"
#include "seampilot/core/rectification.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/seams.h"
#include "seampilot/core/weld_path.h"

namespace seampilot::cli {
namespace {

struct PathArguments {
  std::string rig, complex, left, right, pipeline, handeye, flange, out, format, overlay, plot3d, correspondence;
  std::string profile = "auto";
  int max_seeds = 20;
  int points = 100;
  int click_radius = 8;
  double min_depth = 100, max_depth = 3000;
  CLI::App* command = nullptr;
};

std::vector<double> parseNumbers(const std::string& text, size_t count, const std::string& option) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    try {
      size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError(option + " " + text + ": '" + item + "' is not a number");
    }
  }
  if (values.size() != count) {
    throw UsageError(detail::concat(option, " ", text, ": expected ", count, " comma-separated numbers"));
  }
  return values;
}

Result<cv::Mat> readImage(const std::string& file, const char* what) {
  if (!std::filesystem::exists(file)) return Status::error(detail::concat(what, " image ", file, ": no such file"));
  cv::Mat image;
  try {
    image = cv::imread(file, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& error) {
    return Status::error(detail::concat(what, " image ", file, ": ", error.what()));
  }
  if (image.empty()) return Status::error(detail::concat(what, " image ", file, ": not a readable image"));
  auto prepared = Pipeline::prepareInput(image);
  if (!prepared) return Status::error(detail::concat(what, " image ", file, ": ", prepared.message()));
  return *prepared;
}

cv::Mat greyOf(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

Result<Pipeline> pipelineFrom(const std::string& file) {
  if (!file.empty()) return Pipeline::load(file);
  // Without --pipeline: light smoothing and Canny, as config/pipelines/default.yml.
  std::vector<PipelineStep> steps(2);
  steps[0].op = "gaussian";
  steps[0].params = {{"ksize", 5}, {"sigma", 1.2}};
  steps[1].op = "canny";
  steps[1].params = {{"low", 40}, {"high", 120}};
  return Pipeline(steps);
}

Result<cv::Mat> edgesOf(const Pipeline& pipeline, const cv::Mat& image, const char* what) {
  auto outputs = pipeline.run(image);
  if (!outputs) return Status::error(detail::concat("pipeline on the ", what, " image: ", outputs.message()));
  cv::Mat edges = outputs->back();
  if (edges.channels() != 1) cv::cvtColor(edges, edges, cv::COLOR_BGR2GRAY);
  return edges;
}

Status runPath(const PathArguments& args, std::ostream& out) {
  const auto started = std::chrono::steady_clock::now();
  const bool psvs = !args.complex.empty();
  if (psvs == (!args.left.empty() || !args.right.empty())) {
    throw UsageError("give either --complex IMG (PSVS) or --left IMG --right IMG (two cameras)");
  }
  if (!psvs && (args.left.empty() || args.right.empty())) throw UsageError("two cameras need both --left and --right");
  if (args.max_seeds < 2 || args.max_seeds > 100)
    throw UsageError(detail::concat("--max-seeds ", args.max_seeds, ": must be in 2..100"));
  if (args.points < 3 || args.points > 1000)
    throw UsageError(detail::concat("--points ", args.points, ": must be in 3..1000"));
  auto format = pathFormatFromString(args.format);
  if (!format) throw UsageError("--format: " + format.message());

  // Picks, in the order given on the command line.
  struct Pick {
    bool area;
    std::vector<double> values;
    std::string text;
  };
  std::vector<Pick> picks;
  std::map<std::string, size_t> used_by_option;
  for (const CLI::Option* option : args.command->parse_order()) {
    const std::string name = option->get_name();
    if (name != "--seam" && name != "--area") continue;
    const size_t index = used_by_option[name]++;
    const std::string text = option->results().at(index);
    picks.push_back({name == "--area", parseNumbers(text, name == "--area" ? 4 : 2, name), text});
  }
  if (picks.empty()) throw UsageError("pick at least one seam with --seam X,Y or --area X,Y,W,H");

  // Rig and geometry.
  std::unique_ptr<MatchGeometry> geometry;
  std::optional<StereoRectifier> rectifier;
  cv::Mat reference_image, other_image;
  const DepthRange depth{args.min_depth, args.max_depth};
  if (!(depth.min_mm > 0 && depth.max_mm > depth.min_mm)) throw UsageError("--depth-range: need 0 < MIN < MAX");
  std::string camera_frame;
  if (psvs) {
    if (std::filesystem::is_directory(args.rig))
      return Status::error("--rig " + args.rig + ": a PSVS needs a psvs.yml file, not a folder");
    auto rig = readPsvsRig(args.rig);
    if (!rig) return rig.status();
    auto image = readImage(args.complex, "complex");
    if (!image) return image.status();
    if (image->cols != rig->image_width || image->rows != rig->image_height) {
      return Status::error(detail::concat("complex image ", args.complex, " is ", image->cols, "x", image->rows,
                                          " but the rig ", args.rig, " is for ", rig->image_width, "x",
                                          rig->image_height));
    }
    geometry = std::make_unique<PsvsMatchGeometry>(*rig, depth);
    reference_image = other_image = *image;
    camera_frame = "PSVS real camera (OpenCV frame)";
  } else {
    if (!std::filesystem::is_directory(args.rig)) {
      return Status::error("--rig " + args.rig + ": two cameras need a folder with intrinsics.yml and extrinsics.yml");
    }
    auto rig = readStereoRig(args.rig);
    if (!rig) return rig.status();
    auto left = readImage(args.left, "left");
    if (!left) return left.status();
    auto right = readImage(args.right, "right");
    if (!right) return right.status();
    if (left->size() != right->size()) {
      return Status::error(detail::concat("left image ", args.left, " is ", left->cols, "x", left->rows,
                                          " but right image ", args.right, " is ", right->cols, "x", right->rows));
    }
    StereoRig sized = *rig;
    if (sized.left.width == 0) {
      sized.left.width = sized.right.width = left->cols;
      sized.left.height = sized.right.height = left->rows;
    } else if (sized.left.width != left->cols || sized.left.height != left->rows) {
      return Status::error(detail::concat("images are ", left->cols, "x", left->rows, " but the rig ", args.rig,
                                          " is calibrated for ", sized.left.width, "x", sized.left.height));
    }
    rectifier.emplace(sized);
    auto rectified = rectifier->rectify(*left, *right);
    if (!rectified) return rectified.status();
    geometry = std::make_unique<RectifiedStereoGeometry>(rectifier->rectification(), depth);
    reference_image = rectified->left;
    other_image = rectified->right;
    camera_frame = "left camera (M1, OpenCV frame)";
  }

  // Pipeline to edges.
  auto pipeline = pipelineFrom(args.pipeline);
  if (!pipeline) return pipeline.status();
  auto reference_edges = edgesOf(*pipeline, reference_image, psvs ? "complex" : "left");
  if (!reference_edges) return reference_edges.status();
  cv::Mat other_edges_image = *reference_edges;
  if (!psvs) {
    auto edges = edgesOf(*pipeline, other_image, "right");
    if (!edges) return edges.status();
    other_edges_image = *edges;
  }
  const cv::Mat reference_grey = greyOf(reference_image), other_grey = greyOf(other_image);

  // Seams.
  SeamSet seams(reference_grey.size());
  for (const Pick& pick : picks) {
    Status status;
    if (pick.area) {
      cv::Point2d corner(pick.values[0], pick.values[1]);
      cv::Point2d far_corner(pick.values[0] + pick.values[2], pick.values[1] + pick.values[3]);
      if (pick.values[2] <= 0 || pick.values[3] <= 0) throw UsageError("--area " + pick.text + ": W and H must be > 0");
      if (rectifier) {
        corner = rectifier->rectifiedFromLeft(corner);
        far_corner = rectifier->rectifiedFromLeft(far_corner);
      }
      const cv::Rect area(
          cv::Point(cvFloor(std::min(corner.x, far_corner.x)), cvFloor(std::min(corner.y, far_corner.y))),
          cv::Point(cvCeil(std::max(corner.x, far_corner.x)), cvCeil(std::max(corner.y, far_corner.y))));
      status = seams.addByArea(*reference_edges, area);
      if (!status) return Status::error("--area " + pick.text + ": " + status.message());
    } else {
      cv::Point2d click(pick.values[0], pick.values[1]);
      if (rectifier) click = rectifier->rectifiedFromLeft(click);
      status = seams.addBySeed(*reference_edges, cv::Point(cvRound(click.x), cvRound(click.y)), args.click_radius);
      if (!status) return Status::error("--seam " + pick.text + ": " + status.message());
    }
  }

  // Correspondence and path, seam by seam.
  CorrespondenceOptions correspondence_options;
  correspondence_options.max_seeds = args.max_seeds;
  if (args.profile == "line")
    correspondence_options.profile = SeamProfile::kDarkLine;
  else if (args.profile == "bright")
    correspondence_options.profile = SeamProfile::kBrightLine;
  else if (args.profile == "step")
    correspondence_options.profile = SeamProfile::kStep;
  else if (args.profile != "auto")
    throw UsageError("--profile " + args.profile + ": use auto, line, bright or step");
  PathOptions path_options;
  path_options.points = args.points;
  if (args.handeye.empty() != args.flange.empty()) throw UsageError("--handeye and --flange go together");
  if (!args.handeye.empty()) {
    auto handeye = readHandEye(args.handeye);
    if (!handeye) return handeye.status();
    auto flange = readFlangePose(args.flange);
    if (!flange) return flange.status();
    path_options.flange_from_camera = *handeye;
    path_options.world_from_flange = *flange;
  }
  const ViewImages images{reference_grey, other_grey, *reference_edges, other_edges_image};
  std::vector<SeamCorrespondence> correspondences;
  correspondences.reserve(seams.seams().size());
  std::vector<SeamPath> paths;
  for (const Seam& seam : seams.seams()) {
    auto correspondence = correspondSeam(images, seam.pixels, *geometry, correspondence_options);
    if (!correspondence) return Status::error(detail::concat("seam ", seam.id, ": ", correspondence.message()));
    correspondences.push_back(std::move(*correspondence));
    auto path = computeSeamPath(correspondences.back(), *geometry, path_options, camera_frame);
    if (!path) return Status::error(detail::concat("seam ", seam.id, ": ", path.message()));
    path->seam_id = seam.id;
    path->colour = colourHex(seam.color);
    paths.push_back(std::move(*path));
  }

  // Outputs, only now that everything worked; each atomically.
  if (Status s = writePathFile(args.out, paths, *format); !s) return s;
  std::vector<SeamMatches> matches;
  for (size_t i = 0; i < paths.size(); ++i) matches.push_back({paths[i].seam_id, paths[i].colour, &correspondences[i]});
  if (!args.correspondence.empty()) {
    if (Status s = writeTextFileAtomically(args.correspondence, formatCorrespondence(matches)); !s) return s;
  }
  if (!args.overlay.empty()) {
    if (Status s = writePng(args.overlay, renderPathOverlay(*reference_edges, matches, paths)); !s) return s;
  }
  if (!args.plot3d.empty()) {
    if (Status s = writePng(args.plot3d, renderPath3d(paths)); !s) return s;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  size_t point_count = 0;
  for (const auto& path : paths) point_count += path.points.size();
  out << "seampilot-cli path: " << paths.size() << " seam(s), " << point_count << " points in the "
      << paths.front().frame << " frame -> " << args.out << " (" << static_cast<int>(seconds * 1000 + 0.5) << " ms)\n";
  for (size_t i = 0; i < paths.size(); ++i) {
    out << "  seam " << paths[i].seam_id << " " << paths[i].colour << ": " << paths[i].length_mm << " mm, reference "
        << viewRoleName(correspondences[i].reference_role) << " view, " << correspondences[i].seed_count << " seeds\n";
  }
  return Status::ok();
}

}  // namespace

void addPathCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<PathArguments>();
  CLI::App* command =
      app.add_subcommand("path",
                         "Seam to path: process the image(s) with the pipeline, pick seams, find their corresponding\n"
                         "edges (seed-based correspondence) and write the ordered 3D path (x y z yaw pitch roll).\n"
                         "Pixels given to --seam/--area are pixels of the input left or complex image.");
  args->command = command;
  command->add_option("--rig", args->rig, "psvs.yml (PSVS) or a folder with intrinsics.yml + extrinsics.yml")
      ->required();
  command->add_option("--complex", args->complex, "PSVS complex image");
  command->add_option("--left", args->left, "left image (two cameras)");
  command->add_option("--right", args->right, "right image (two cameras)");
  command->add_option("--pipeline", args->pipeline, "pipeline.yml (default: gaussian 5 + canny 40/120)");
  command->add_option("--seam", "seed click X,Y on an edge of the seam (repeatable)")
      ->take_all()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  command->add_option("--area", "edge pixels inside the rectangle X,Y,W,H (repeatable)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  command->add_option("--click-radius", args->click_radius, "px around a --seam click searched for an edge")
      ->capture_default_str();
  command->add_option("--max-seeds", args->max_seeds, "seeds of the correspondence, 2..100")->capture_default_str();
  command->add_option("--points", args->points, "path points per seam, 3..1000, equally spaced in 3D")
      ->capture_default_str();
  command->add_option("--profile", args->profile, "seam profile for sub-pixel refinement: auto, line, bright, step")
      ->capture_default_str();
  command->add_option("--min-depth", args->min_depth, "nearest depth searched, mm")->capture_default_str();
  command->add_option("--max-depth", args->max_depth, "farthest depth searched, mm")->capture_default_str();
  command->add_option("--handeye", args->handeye, "handeye.yml (F_T_C); with --flange, points are in the world frame");
  command->add_option("--flange", args->flange, "flange.yml (W_T_F)");
  command->add_option("--out", args->out, "path file to write")->required();
  args->format = "txt";
  command->add_option("--format", args->format, "txt (x y z yaw pitch roll), csv or json")->capture_default_str();
  command->add_option("--overlay", args->overlay, "overlay PNG: edges, seams, path points");
  command->add_option("--plot3d", args->plot3d, "3D plot PNG of the path");
  command->add_option("--correspondence", args->correspondence, "the matched pixels of every seam (text)");
  command->callback([&action, args] { action = [args](std::ostream& out) { return runPath(*args, out); }; });
}

}  // namespace seampilot::cli
