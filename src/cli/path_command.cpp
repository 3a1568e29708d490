// seampilot-cli path: images -> pipeline -> picked seams -> correspondence -> weld path, through
// the workflow the GUI runs too (core/workflow.h).
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <ostream>
#include <sstream>

#include "commands.h"
#include "seampilot/core/atomic_file.h"
#include "seampilot/core/path_io.h"
#include "seampilot/core/workflow.h"

namespace seampilot::cli {
namespace {

struct PathArguments {
  std::string rig, complex, left, right, pipeline, handeye, flange, out, format, overlay, plot3d, correspondence;
  std::string profile = "auto";
  int max_seeds = 20;
  int follow_ends = 400;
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

Status runPath(const PathArguments& args, std::ostream& out) {
  const auto started = std::chrono::steady_clock::now();
  const bool psvs = !args.complex.empty();
  if (psvs == (!args.left.empty() || !args.right.empty())) {
    throw UsageError("give either --complex IMG (PSVS) or --left IMG --right IMG (two cameras)");
  }
  if (!psvs && (args.left.empty() || args.right.empty())) throw UsageError("two cameras need both --left and --right");
  if (args.max_seeds < 2 || args.max_seeds > 100)
    throw UsageError(detail::concat("--max-seeds ", args.max_seeds, ": must be in 2..100"));
  if (args.follow_ends < 0 || args.follow_ends > 10000)
    throw UsageError(detail::concat("--follow-ends ", args.follow_ends, ": must be in 0..10000"));
  if (args.points < 3 || args.points > 1000)
    throw UsageError(detail::concat("--points ", args.points, ": must be in 3..1000"));
  auto format = pathFormatFromString(args.format);
  if (!format) throw UsageError("--format: " + format.message());

  // Picks, in the order given on the command line.
  struct Pick {
    SeamPick pick;
    std::string option, text;
  };
  std::vector<Pick> picks;
  std::map<std::string, size_t> used_by_option;
  for (const CLI::Option* option : args.command->parse_order()) {
    const std::string name = option->get_name();
    if (name != "--seam" && name != "--area" && name != "--line" && name != "--arc") continue;
    const size_t index = used_by_option[name]++;
    const std::string text = option->results().at(index);
    const bool area = name == "--area", line = name == "--line", arc = name == "--arc";
    const std::vector<double> values = parseNumbers(text, arc ? 6 : area || line ? 4 : 2, name);
    SeamPick pick;
    pick.kind = area   ? SeamPick::Kind::kArea
                : line ? SeamPick::Kind::kLine
                : arc  ? SeamPick::Kind::kArc
                       : SeamPick::Kind::kSeed;
    pick.point = {values[0], values[1]};
    pick.click_radius = args.click_radius;
    if (area) {
      if (values[2] <= 0 || values[3] <= 0) throw UsageError("--area " + text + ": W and H must be > 0");
      pick.size = {values[2], values[3]};
    }
    if (line) {
      pick.end = {values[2], values[3]};
      if (cv::norm(pick.end - pick.point) < 1.0) throw UsageError("--line " + text + ": the end points are the same");
    }
    if (arc) {
      pick.through = {values[2], values[3]};
      pick.end = {values[4], values[5]};
      const std::array<cv::Point2d, 3> points{pick.point, pick.through, pick.end};
      for (size_t a = 0; a < 3; ++a) {
        for (size_t b = a + 1; b < 3; ++b) {
          if (cv::norm(points[a] - points[b]) < 1.0)
            throw UsageError("--arc " + text + ": two of the points are the same");
        }
      }
      // Twice the triangle's area: zero when the three lie on one line (no circle through them).
      const double doubled_area = (pick.through - pick.point).cross(pick.end - pick.point);
      if (std::abs(doubled_area) < 1.0)
        throw UsageError("--arc " + text + ": the three points are on one line (use --line)");
    }
    picks.push_back({pick, name, text});
  }
  if (picks.empty()) {
    throw UsageError(
        "pick at least one seam with --seam X,Y, --area X,Y,W,H, --line X1,Y1,X2,Y2 or --arc X1,Y1,X2,Y2,X3,Y3");
  }

  PathParameters parameters;
  parameters.max_seeds = args.max_seeds;
  parameters.follow_ends_px = args.follow_ends;
  parameters.points = args.points;
  parameters.depth = {args.min_depth, args.max_depth};
  if (!(parameters.depth.min_mm > 0 && parameters.depth.max_mm > parameters.depth.min_mm))
    throw UsageError("--min-depth/--max-depth: need 0 < MIN < MAX");
  auto profile = profileFromOptionName(args.profile);
  if (!profile) throw UsageError("--profile " + args.profile + ": use auto, line, bright or step");
  parameters.profile = *profile;
  if (args.handeye.empty() != args.flange.empty()) throw UsageError("--handeye and --flange go together");

  // The workflow shared with the GUI (core/workflow.h).
  SeamJob job;
  JobFiles files;
  files.mode = psvs ? CaptureMode::kPsvs : CaptureMode::kStereo;
  files.rig = args.rig;
  files.complex = args.complex;
  files.left = args.left;
  files.right = args.right;
  files.handeye = args.handeye;
  files.flange = args.flange;
  if (Status s = job.loadInputs(files); !s) return s;
  if (!args.pipeline.empty()) {
    auto pipeline = Pipeline::load(args.pipeline);
    if (!pipeline) return pipeline.status();
    job.pipeline = *pipeline;
  } else {
    job.pipeline = SeamJob::defaultPipeline();
  }
  if (Status s = job.runPipeline(); !s) return s;
  for (const Pick& pick : picks) {
    if (Status s = job.addPick(pick.pick); !s) return Status::error(pick.option + " " + pick.text + ": " + s.message());
  }
  if (Status s = job.correspond(parameters); !s) return s;
  if (Status s = job.computePaths(parameters); !s) return s;
  const std::vector<SeamPath>& paths = job.paths();
  const std::vector<SeamCorrespondence>& correspondences = job.correspondences();

  // Outputs, only now that everything worked; each atomically.
  if (Status s = writePathFile(args.out, paths, *format); !s) return s;
  const std::vector<SeamMatches> matches = job.matches();
  if (!args.correspondence.empty()) {
    if (Status s = writeTextFileAtomically(args.correspondence, formatCorrespondence(matches)); !s) return s;
  }
  if (!args.overlay.empty()) {
    if (Status s = writePng(args.overlay, renderPathOverlay(job.outputs().reference_edges, matches, paths)); !s)
      return s;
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
                         "Pixels given to --seam/--area/--line/--arc are pixels of the input left or complex image.");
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
  command
      ->add_option("--line",
                   "a drawn segment X1,Y1,X2,Y2 whose two end points lie on features both views show (a seam\n"
                   "end, the torch tip): matched by correlation, straight in 3D between them (repeatable)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  command
      ->add_option("--arc",
                   "a drawn arc X1,Y1,X2,Y2,X3,Y3: start, a point on the arc (the middle is best) and end, each\n"
                   "on a feature both views show: matched by correlation, the 3D circle through them (repeatable)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  command->add_option("--click-radius", args->click_radius, "px around a --seam click searched for an edge")
      ->capture_default_str();
  command->add_option("--max-seeds", args->max_seeds, "seeds of the correspondence, 2..100")->capture_default_str();
  command
      ->add_option("--follow-ends", args->follow_ends,
                   "px a step seam's free ends are followed on the grey image where the edge image lost\n"
                   "them (0: the seams as picked), 0..10000")
      ->capture_default_str();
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
