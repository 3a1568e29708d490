// `seampilot-cli track`: replays a recorded pair of sequences (folders, patterns or videos)
// through the stereo tracker (seed 001 §4.2.2): the given targets are set on the first frame
// and every frame's position, state, colour, distance and 3D position go to a JSON file.
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "seampilot/core/atomic_file.h"
#include "seampilot/core/capture.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/stereo_tracker.h"

namespace seampilot::cli {
namespace {

struct TrackArguments {
  std::string left, right, rig, out, handeye, flange;
  std::vector<std::string> targets, releases;
  TrackerOptions options;
  long long max_frames = 0;
};

cv::Point2d parsePoint(const std::string& text) {
  std::istringstream in(text);
  double x = 0, y = 0;
  char comma = 0;
  if (!(in >> x >> comma >> y) || comma != ',' || !in.eof()) {
    throw UsageError("--target '" + text + "': expected X,Y (pixels of the first left image)");
  }
  return {x, y};
}

std::pair<int, long long> parseRelease(const std::string& text) {
  std::istringstream in(text);
  int id = 0;
  long long frame = 0;
  char colon = 0;
  if (!(in >> id >> colon >> frame) || colon != ':' || !in.eof() || id < 1 || frame < 0) {
    throw UsageError("--release '" + text + "': expected ID:FRAME (target number, frame index from 0)");
  }
  return {id, frame};
}

nlohmann::json vectorJson(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

nlohmann::json targetJson(const Target& target) {
  nlohmann::json j;
  j["id"] = target.id;
  j["state"] = toString(target.state);
  j["colour"] = toString(target.colour);
  j["left_px"] = nlohmann::json::array({target.left.x, target.left.y});
  j["right_px"] = target.right ? nlohmann::json::array({target.right->x, target.right->y}) : nlohmann::json();
  const bool measured_now = target.state == TargetState::kTracked;
  j["distance_mm"] = measured_now && target.distance_mm ? nlohmann::json(*target.distance_mm) : nlohmann::json();
  j["camera_mm"] = measured_now ? vectorJson(target.camera_point) : nlohmann::json();
  j["robot_mm"] = measured_now ? vectorJson(target.robot_point) : nlohmann::json();
  j["sigma_mm"] = measured_now ? nlohmann::json(target.sigma_mm) : nlohmann::json();
  j["dy_px"] = target.right ? nlohmann::json(target.dy_px) : nlohmann::json();
  j["corners"] = target.corners;
  if (!target.note.empty()) j["note"] = target.note;
  return j;
}

Status runTrack(const TrackArguments& a, std::ostream& out) {
  if (a.targets.empty()) throw UsageError("give at least one --target X,Y");
  std::vector<cv::Point2d> clicks;
  for (const std::string& text : a.targets) clicks.push_back(parsePoint(text));
  std::vector<std::pair<int, long long>> releases;
  for (const std::string& text : a.releases) releases.push_back(parseRelease(text));
  if (a.handeye.empty() != a.flange.empty()) throw UsageError("--handeye and --flange go together");
  if (Status status = a.options.validate(); !status) throw UsageError(status.message());

  Result<SourceSpec> left_spec = parseSourceSpec(a.left);
  if (!left_spec) throw UsageError("--left: " + left_spec.message());
  Result<SourceSpec> right_spec = parseSourceSpec(a.right);
  if (!right_spec) throw UsageError("--right: " + right_spec.message());
  StereoCapture capture(makeFrameSource(*left_spec), makeFrameSource(*right_spec));
  if (Status status = capture.open(); !status) return status;
  Result<StereoFrame> first = capture.grab();
  if (!first) return first.status();

  Result<StereoRig> rig = readStereoRig(a.rig);
  if (!rig) return rig.status();
  if (rig->left.width == 0 && rig->left.height == 0) {
    for (PinholeCamera* camera : {&rig->left, &rig->right}) {
      camera->width = first->left.cols;
      camera->height = first->left.rows;
    }
  }
  Result<StereoTracker> created = StereoTracker::create(*rig, a.options);
  if (!created) return Status::error(a.rig + ": " + created.message());
  StereoTracker tracker = std::move(created).value();
  nlohmann::json document;
  document["rig"] = a.rig;
  document["robot_frame"] = a.handeye.empty() ? "left camera" : "world (flange.yml * handeye.yml)";
  if (!a.handeye.empty()) {
    Result<Isometry3> flange_from_camera = readHandEye(a.handeye);
    if (!flange_from_camera) return flange_from_camera.status();
    Result<Isometry3> world_from_flange = readFlangePose(a.flange);
    if (!world_from_flange) return world_from_flange.status();
    tracker.setRobotFromCamera(*world_from_flange * *flange_from_camera);
  }

  nlohmann::json frames = nlohmann::json::array();
  nlohmann::json cancelled = nlohmann::json::array();
  long long frame_count = 0;
  Result<StereoFrame> frame = std::move(first);
  while (true) {
    if (Status status = tracker.processFrame(frame->left, frame->right); !status) {
      return Status::error(detail::concat("frame ", frame->index, ": ", status.message()));
    }
    if (frame->index == 0) {
      for (const cv::Point2d& click : clicks) {
        const Result<int> added = tracker.addTarget(click);
        if (!added) cancelled.push_back({{"click_px", {click.x, click.y}}, {"reason", added.message()}});
      }
    }
    for (const auto& [id, at] : releases) {
      if (at == frame->index && !tracker.releaseTarget(id)) {
        return Status::error(detail::concat("--release ", id, ":", at, ": no live target ", id, " at frame ", at));
      }
    }
    nlohmann::json entry;
    entry["index"] = frame->index;
    entry["time_s"] = frame->time_s;
    entry["targets"] = nlohmann::json::array();
    for (const Target& target : tracker.targets()) entry["targets"].push_back(targetJson(target));
    frames.push_back(entry);
    ++frame_count;
    if (a.max_frames > 0 && frame_count >= a.max_frames) break;
    frame = capture.grab();
    if (!frame) {
      if (capture.endOfStream()) break;
      return frame.status();
    }
  }
  document["cancelled"] = cancelled;
  document["frames"] = frames;
  if (Status status = writeTextFileAtomically(a.out, document.dump(1) + "\n"); !status) return status;
  out << "track: " << frame_count << " frames, " << clicks.size() - cancelled.size() << " target(s) set, "
      << cancelled.size() << " cancelled; wrote " << a.out << "\n";
  for (const nlohmann::json& c : cancelled) out << "track: cancelled: " << c["reason"].get<std::string>() << "\n";
  return Status::ok();
}

}  // namespace

void addTrackCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<TrackArguments>();
  TrackArguments& a = *args;
  CLI::App* command = app.add_subcommand(
      "track",
      "Replay a recorded stereo pair of sequences through the target tracker (seed 001 4.2.2): targets set on the\n"
      "first frame, then per frame and target the image position, state (tracked / untrustworthy / lost /\n"
      "released), colour, distance and 3D position, as JSON. See docs/pilot.md.");
  command->add_option("--left", a.left, "left sequence: folder, pattern (img_%06d.png) or video")->required();
  command->add_option("--right", a.right, "right sequence, as --left")->required();
  command->add_option("--rig", a.rig, "folder with intrinsics.yml + extrinsics.yml")->required();
  command->add_option("--target", a.targets, "X,Y pixel of the first left image (repeatable)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  command->add_option("--release", a.releases, "ID:FRAME: release target ID at that frame (repeatable)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  command->add_option("--out", a.out, "tracks.json to write")->required();
  command->add_option("--handeye", a.handeye, "handeye.yml (F_T_C); with --flange, 3D positions in the world frame");
  command->add_option("--flange", a.flange, "flange.yml (W_T_F)");
  command->add_option("--window", a.options.window_half, "w: tracking window (2w+1)^2")->capture_default_str();
  command->add_option("--search", a.options.search_half, "s: stereo search window +-s px")->capture_default_str();
  command->add_option("--nominal-distance", a.options.nominal_distance_mm, "mm: sets b for new targets")
      ->capture_default_str();
  command->add_option("--dy-threshold", a.options.dy_threshold_px, "px: |d_y| above this is untrustworthy")
      ->capture_default_str();
  command->add_option("--grasp-distance", a.options.grasp_distance_mm, "mm: nearer targets are blue")
      ->capture_default_str();
  command->add_option("--max-frames", a.max_frames, "stop after this many frames (0 = all)")->capture_default_str();
  command->callback([&action, args] { action = [args](std::ostream& out) { return runTrack(*args, out); }; });
}

}  // namespace seampilot::cli
