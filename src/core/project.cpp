#include "seampilot/core/project.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/euler.h"
#include "seampilot/core/moved_camera.h"
#include "seampilot/core/path_io.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/yaml_io.h"

namespace seampilot {
namespace {

// Reads nested keys of one project file with messages "FILE: key 'a.b': what (got V)".
class NodeReader {
 public:
  explicit NodeReader(std::filesystem::path file) : file_(std::move(file)) {}

  Status error(const std::string& key, const std::string& what, const std::string& got = {}) const {
    return Status::error(yamlKeyError(file_, key, what, got));
  }

  Result<double> number(const cv::FileNode& node, const std::string& key) const {
    if (node.empty() || node.isNone()) return error(key, "missing");
    if (!node.isInt() && !node.isReal()) return error(key, "must be a number");
    const double value = node.real();
    if (!std::isfinite(value)) return error(key, "must be finite", formatNumber(value));
    return value;
  }

  Result<int> integer(const cv::FileNode& node, const std::string& key) const {
    auto value = number(node, key);
    if (!value) return value.status();
    if (*value != std::floor(*value) || std::abs(*value) > std::numeric_limits<int>::max()) {
      return error(key, "must be an integer", formatNumber(*value));
    }
    return static_cast<int>(*value);
  }

  Result<int> integerIn(const cv::FileNode& node, const std::string& key, int low, int high) const {
    auto value = integer(node, key);
    if (!value) return value;
    if (*value < low || *value > high) {
      return error(key, detail::concat("must be in ", low, "..", high), std::to_string(*value));
    }
    return value;
  }

  Result<std::string> text(const cv::FileNode& node, const std::string& key) const {
    if (node.empty() || node.isNone()) return error(key, "missing");
    if (!node.isString()) return error(key, "must be a string");
    return node.string();
  }

  // An optional file reference, made absolute against the project's folder.
  Result<std::filesystem::path> path(const cv::FileNode& node, const std::string& key, bool required) const {
    if (node.empty() || node.isNone()) {
      if (required) return error(key, "missing");
      return std::filesystem::path();
    }
    auto value = text(node, key);
    if (!value) return value.status();
    if (value->empty()) {
      if (required) return error(key, "must name a file");
      return std::filesystem::path();
    }
    std::filesystem::path reference(*value);
    if (reference.is_relative()) reference = file_.parent_path() / reference;
    return reference.lexically_normal();
  }

  Result<std::vector<double>> numbers(const cv::FileNode& node, const std::string& key, std::size_t multiple_of) const {
    if (node.empty() || node.isNone()) return error(key, "missing");
    if (!node.isSeq()) return error(key, "must be a sequence of numbers");
    std::vector<double> values;
    values.reserve(node.size());
    int index = 0;
    for (const cv::FileNode& item : node) {
      auto value = number(item, detail::concat(key, "[", index++, "]"));
      if (!value) return value.status();
      values.push_back(*value);
    }
    if (values.size() % multiple_of != 0) {
      return error(key, detail::concat("must hold a multiple of ", multiple_of, " numbers"),
                   std::to_string(values.size()));
    }
    return values;
  }

  Result<std::vector<cv::Point>> points(const cv::FileNode& node, const std::string& key) const {
    auto values = numbers(node, key, 2);
    if (!values) return values.status();
    std::vector<cv::Point> result;
    for (std::size_t i = 0; i < values->size(); i += 2) {
      const double x = (*values)[i], y = (*values)[i + 1];
      if (x != std::floor(x) || y != std::floor(y)) {
        return error(key, "pixels must be integers", formatNumber(x) + ", " + formatNumber(y));
      }
      result.emplace_back(static_cast<int>(x), static_cast<int>(y));
    }
    return result;
  }

 private:
  std::filesystem::path file_;
};

std::string relativeTo(const std::filesystem::path& folder, const std::filesystem::path& file) {
  if (file.empty()) return {};
  if (file.is_relative()) return file.generic_string();
  const std::filesystem::path relative = file.lexically_relative(folder);
  return relative.empty() ? file.generic_string() : relative.generic_string();
}

Result<Pipeline> readPipelineSteps(const NodeReader& reader, const cv::FileNode& node,
                                   const std::filesystem::path& file) {
  if (node.empty() || node.isNone()) return reader.error("pipeline", "missing");
  if (!node.isSeq()) return reader.error("pipeline", "must be a sequence of steps");
  std::vector<PipelineStep> steps;
  int index = 0;
  for (const cv::FileNode& item : node) {
    ++index;
    const std::string key = detail::concat("pipeline[", index, "]");
    if (!item.isMap()) return reader.error(key, "must be a map { op: NAME, parameter: value, ... }");
    PipelineStep step;
    auto op = reader.text(item["op"], key + ".op");
    if (!op) return op.status();
    step.op = *op;
    const OpInfo* info = findPipelineOp(step.op);
    if (info == nullptr) return reader.error(key + ".op", "unknown operation", step.op);
    for (const std::string& name : item.keys()) {
      if (name == "op") continue;
      if (name == "image") {
        auto image = reader.text(item[name], key + ".image");
        if (!image) return image.status();
        step.image_param = *image;
        continue;
      }
      const bool known = std::any_of(info->parameters.begin(), info->parameters.end(),
                                     [&](const OpParameter& parameter) { return parameter.name == name; });
      if (!known) return reader.error(key + "." + name, "not a parameter of " + step.op);
      auto value = reader.number(item[name], key + "." + name);
      if (!value) return value.status();
      step.params[name] = *value;
    }
    steps.push_back(std::move(step));
  }
  Pipeline pipeline(std::move(steps));
  pipeline.base_directory = file.parent_path();
  if (Status status = pipeline.validate(); !status) return reader.error("pipeline", status.message());
  return pipeline;
}

Result<SeamPick> readPick(const NodeReader& reader, const cv::FileNode& node, const std::string& key) {
  if (!node.isMap()) {
    return reader.error(
        key, "must be a map { kind: seed|area|line|arc, x, y[, width, height][, x2, y2][, x3, y3], radius }");
  }
  auto kind = reader.text(node["kind"], key + ".kind");
  if (!kind) return kind.status();
  SeamPick pick;
  if (*kind == "seed") {
    pick.kind = SeamPick::Kind::kSeed;
  } else if (*kind == "area") {
    pick.kind = SeamPick::Kind::kArea;
  } else if (*kind == "line") {
    pick.kind = SeamPick::Kind::kLine;
  } else if (*kind == "arc") {
    pick.kind = SeamPick::Kind::kArc;
  } else {
    return reader.error(key + ".kind", "use seed, area, line or arc", *kind);
  }
  auto x = reader.number(node["x"], key + ".x");
  if (!x) return x.status();
  auto y = reader.number(node["y"], key + ".y");
  if (!y) return y.status();
  pick.point = {*x, *y};
  if (pick.kind == SeamPick::Kind::kArea) {
    auto width = reader.number(node["width"], key + ".width");
    if (!width) return width.status();
    if (*width <= 0) return reader.error(key + ".width", "must be > 0", formatNumber(*width));
    auto height = reader.number(node["height"], key + ".height");
    if (!height) return height.status();
    if (*height <= 0) return reader.error(key + ".height", "must be > 0", formatNumber(*height));
    pick.size = {*width, *height};
  }
  if (pick.kind == SeamPick::Kind::kLine || pick.kind == SeamPick::Kind::kArc) {
    auto x2 = reader.number(node["x2"], key + ".x2");
    if (!x2) return x2.status();
    auto y2 = reader.number(node["y2"], key + ".y2");
    if (!y2) return y2.status();
    pick.end = {*x2, *y2};
  }
  if (pick.kind == SeamPick::Kind::kArc) {  // x3, y3: the point on the arc between its ends
    auto x3 = reader.number(node["x3"], key + ".x3");
    if (!x3) return x3.status();
    auto y3 = reader.number(node["y3"], key + ".y3");
    if (!y3) return y3.status();
    pick.through = {*x3, *y3};
  }
  if (!node["radius"].empty()) {
    auto radius = reader.integerIn(node["radius"], key + ".radius", 0, 1000);
    if (!radius) return radius.status();
    pick.click_radius = *radius;
  }
  return pick;
}

Result<std::vector<ProjectSeam>> readSeams(const NodeReader& reader, const cv::FileNode& node, cv::Size& size) {
  std::vector<ProjectSeam> seams;
  if (node.empty() || node.isNone()) return seams;
  if (!node.isMap()) return reader.error("seams", "must be a map { image_width, image_height, list }");
  auto width = reader.integerIn(node["image_width"], "seams.image_width", 1, 1 << 20);
  if (!width) return width.status();
  auto height = reader.integerIn(node["image_height"], "seams.image_height", 1, 1 << 20);
  if (!height) return height.status();
  size = {*width, *height};
  const cv::FileNode list = node["list"];
  if (list.empty() || list.isNone()) return seams;
  if (!list.isSeq()) return reader.error("seams.list", "must be a sequence of seams");
  int index = 0;
  int last_id = 0;
  for (const cv::FileNode& item : list) {
    ++index;
    const std::string key = detail::concat("seams.list[", index, "]");
    if (!item.isMap()) return reader.error(key, "must be a map { id, colour, origin, ... }");
    ProjectSeam seam;
    auto id = reader.integerIn(item["id"], key + ".id", 1, std::numeric_limits<int>::max());
    if (!id) return id.status();
    if (*id <= last_id) return reader.error(key + ".id", "ids must increase in pick order", std::to_string(*id));
    last_id = seam.id = *id;
    auto colour_text = reader.text(item["colour"], key + ".colour");
    if (!colour_text) return colour_text.status();
    auto colour = colourFromHex(*colour_text);
    if (!colour) return reader.error(key + ".colour", "must be #rrggbb", *colour_text);
    seam.colour = *colour;
    auto origin = reader.text(item["origin"], key + ".origin");
    if (!origin) return origin.status();
    if (*origin == "edge") {
      seam.origin = Seam::Origin::Edge;
    } else if (*origin == "drawn") {
      seam.origin = Seam::Origin::Drawn;
    } else {
      return reader.error(key + ".origin", "use edge or drawn", *origin);
    }
    if (!item["pick"].empty()) {
      auto pick = readPick(reader, item["pick"], key + ".pick");
      if (!pick) return pick.status();
      seam.pick = *pick;
    }
    if (!item["pixels"].empty()) {
      auto pixels = reader.points(item["pixels"], key + ".pixels");
      if (!pixels) return pixels.status();
      for (const cv::Point& p : *pixels) {
        if (!cv::Rect(cv::Point(), size).contains(p)) {
          return reader.error(key + ".pixels",
                              detail::concat("pixel outside the ", size.width, "x", size.height, " image"),
                              detail::concat(p.x, ", ", p.y));
        }
      }
      seam.pixels = *pixels;
    }
    if (!item["vertices"].empty()) {
      auto vertices = reader.points(item["vertices"], key + ".vertices");
      if (!vertices) return vertices.status();
      seam.vertices = *vertices;
    }
    if (seam.origin == Seam::Origin::Edge && seam.pixels.empty() && !seam.pick) {
      return reader.error(key, "an edge seam needs its pixels or its pick");
    }
    if (seam.origin == Seam::Origin::Drawn && seam.vertices.empty()) {
      return reader.error(key + ".vertices", "a drawn seam needs the points it was drawn through");
    }
    seams.push_back(std::move(seam));
  }
  return seams;
}

// Per point: x y z (mm), yaw pitch roll (rad, exact round trip), residual (px), sigma (mm), u v of the reference
// and the other view (px), polyline, interpolated (0/1).
constexpr std::size_t kResultColumns = 14;

Result<std::vector<SeamPath>> readResults(const NodeReader& reader, const cv::FileNode& node) {
  std::vector<SeamPath> paths;
  if (node.empty() || node.isNone()) return paths;
  if (!node.isSeq()) return reader.error("results", "must be a sequence of seam paths");
  int index = 0;
  for (const cv::FileNode& item : node) {
    ++index;
    const std::string key = detail::concat("results[", index, "]");
    if (!item.isMap()) return reader.error(key, "must be a map { seam, colour, frame, length_mm, points }");
    SeamPath path;
    auto seam = reader.integer(item["seam"], key + ".seam");
    if (!seam) return seam.status();
    path.seam_id = *seam;
    auto colour = reader.text(item["colour"], key + ".colour");
    if (!colour) return colour.status();
    if (!colourFromHex(*colour)) return reader.error(key + ".colour", "must be #rrggbb", *colour);
    path.colour = *colour;
    auto frame = reader.text(item["frame"], key + ".frame");
    if (!frame) return frame.status();
    path.frame = *frame;
    auto length = reader.number(item["length_mm"], key + ".length_mm");
    if (!length) return length.status();
    path.length_mm = *length;
    auto values = reader.numbers(item["points"], key + ".points", kResultColumns);
    if (!values) return values.status();
    for (std::size_t i = 0; i < values->size(); i += kResultColumns) {
      const double* v = values->data() + i;
      PathPoint point;
      point.position = {v[0], v[1], v[2]};
      point.angles = {v[3], v[4], v[5]};
      point.rotation = rotationFromSeedEuler(point.angles);
      point.residual_px = v[6];
      point.sigma_mm = v[7];
      point.reference_pixel = {v[8], v[9]};
      point.other_pixel = {v[10], v[11]};
      point.polyline = static_cast<int>(v[12]);
      point.interpolated = v[13] != 0;
      path.points.push_back(point);
    }
    paths.push_back(std::move(path));
  }
  return paths;
}

void writePoints(cv::FileStorage& storage, const std::string& key, const std::vector<cv::Point>& points) {
  storage << key << "[:";
  for (const cv::Point& p : points) storage << p.x << p.y;
  storage << "]";
}

// A rigid 4x4 pose, row-major, 16 numbers (17 significant digits: exact round trip).
void writePose(cv::FileStorage& storage, const std::string& key, const Isometry3& pose) {
  storage << key << "[:";
  for (int row = 0; row < 4; ++row) {
    for (int column = 0; column < 4; ++column) storage << pose.matrix()(row, column);
  }
  storage << "]";
}

Result<Isometry3> readPose(const NodeReader& reader, const cv::FileNode& node, const std::string& key) {
  auto values = reader.numbers(node, key, 1);
  if (!values) return values.status();
  if (values->size() != 16)
    return reader.error(key, "must hold 16 numbers (a 4x4 pose)", std::to_string(values->size()));
  Eigen::Matrix4d matrix;
  for (int row = 0; row < 4; ++row) {
    for (int column = 0; column < 4; ++column)
      matrix(row, column) = (*values)[static_cast<std::size_t>(row * 4 + column)];
  }
  if (matrix.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) return reader.error(key, "last row must be 0 0 0 1");
  if (!isRotation(matrix.topLeftCorner<3, 3>(), 1e-6)) return reader.error(key, "rotation is not orthonormal (det +1)");
  Isometry3 pose = Isometry3::Identity();
  pose.matrix() = matrix;
  return pose;
}

Status writeProjectTo(cv::FileStorage& storage, const std::filesystem::path& file, const Project& project) {
  const std::filesystem::path folder = std::filesystem::absolute(file).parent_path();
  const JobFiles& files = project.files;
  storage << "format"
          << "seampilot-project";
  storage << "version" << kProjectFormatVersion;
  storage << "capture_mode" << (project.moved_camera ? "moved_camera" : captureModeName(files.mode));
  storage << "rig" << relativeTo(folder, files.rig);
  storage << "images"
          << "{";
  if (files.mode == CaptureMode::kPsvs) {
    storage << "complex" << relativeTo(folder, files.complex);
  } else {
    storage << "left" << relativeTo(folder, files.left) << "right" << relativeTo(folder, files.right);
  }
  storage << "}";
  if (!files.handeye.empty()) storage << "handeye" << relativeTo(folder, files.handeye);
  if (!files.flange.empty()) storage << "flange" << relativeTo(folder, files.flange);
  if (project.moved_camera) {
    storage << "moved_camera"
            << "{";
    writePose(storage, "world_from_flange_first", project.moved_camera->world_from_flange_first);
    writePose(storage, "world_from_flange_second", project.moved_camera->world_from_flange_second);
    storage << "}";
  }
  storage << "pipeline"
          << "[";
  for (const PipelineStep& step : project.pipeline.steps) {
    storage << "{"
            << "op" << step.op;
    const OpInfo* info = findPipelineOp(step.op);
    for (const OpParameter& parameter : info->parameters) {
      const auto it = step.params.find(parameter.name);
      if (it != step.params.end()) storage << parameter.name << it->second;
    }
    if (!step.image_param.empty()) storage << "image" << step.image_param;
    storage << "}";
  }
  storage << "]";
  const PathParameters& parameters = project.parameters;
  storage << "path"
          << "{";
  storage << "max_seeds" << parameters.max_seeds << "points" << parameters.points;
  storage << "follow_ends_px" << parameters.follow_ends_px;
  storage << "profile" << profileOptionName(parameters.profile);
  storage << "min_depth_mm" << parameters.depth.min_mm << "max_depth_mm" << parameters.depth.max_mm;
  storage << "click_radius" << project.click_radius;
  storage << "}";
  if (!project.seams.empty()) {
    storage << "seams"
            << "{";
    storage << "image_width" << project.seam_image_size.width << "image_height" << project.seam_image_size.height;
    storage << "list"
            << "[";
    for (const ProjectSeam& seam : project.seams) {
      storage << "{"
              << "id" << seam.id << "colour" << colourHex(seam.colour);
      storage << "origin" << (seam.origin == Seam::Origin::Edge ? "edge" : "drawn");
      if (seam.pick) {
        const SeamPick& pick = *seam.pick;
        storage << "pick"
                << "{"
                << "kind"
                << (pick.kind == SeamPick::Kind::kSeed   ? "seed"
                    : pick.kind == SeamPick::Kind::kArea ? "area"
                    : pick.kind == SeamPick::Kind::kArc  ? "arc"
                                                         : "line");
        storage << "x" << pick.point.x << "y" << pick.point.y;
        if (pick.kind == SeamPick::Kind::kArea) storage << "width" << pick.size.width << "height" << pick.size.height;
        if (pick.kind == SeamPick::Kind::kLine || pick.kind == SeamPick::Kind::kArc)
          storage << "x2" << pick.end.x << "y2" << pick.end.y;
        if (pick.kind == SeamPick::Kind::kArc) storage << "x3" << pick.through.x << "y3" << pick.through.y;
        storage << "radius" << pick.click_radius << "}";
      }
      if (!seam.vertices.empty()) writePoints(storage, "vertices", seam.vertices);
      if (!seam.pixels.empty()) writePoints(storage, "pixels", seam.pixels);
      storage << "}";
    }
    storage << "]"
            << "}";
  }
  if (!project.results.empty()) {
    storage << "results"
            << "[";
    for (const SeamPath& path : project.results) {
      storage << "{"
              << "seam" << path.seam_id << "colour" << path.colour << "frame" << path.frame;
      storage << "length_mm" << path.length_mm;
      storage << "points"
              << "[:";
      for (const PathPoint& p : path.points) {
        storage << p.position.x() << p.position.y() << p.position.z();
        storage << p.angles.yaw << p.angles.pitch << p.angles.roll;
        storage << p.residual_px << p.sigma_mm << p.reference_pixel.x << p.reference_pixel.y;
        storage << p.other_pixel.x << p.other_pixel.y << p.polyline << (p.interpolated ? 1 : 0);
      }
      storage << "]"
              << "}";
    }
    storage << "]";
  }
  return Status::ok();
}

Status checkWritable(const std::filesystem::path& file, const Project& project) {
  if (project.files.rig.empty()) return Status::error(file.string() + ": the project has no rig; nothing written");
  if (project.moved_camera && project.files.mode != CaptureMode::kStereo) {
    return Status::error(file.string() + ": a moved-camera project is a stereo pair; nothing written");
  }
  if (project.moved_camera && project.files.handeye.empty()) {
    return Status::error(file.string() + ": a moved-camera project needs its hand-eye file; nothing written");
  }
  if (Status status = project.pipeline.validate(); !status) {
    return Status::error(file.string() + ": " + status.message() + "; nothing written");
  }
  if (Status status = project.parameters.validate(); !status) {
    return Status::error(file.string() + ": " + status.message() + "; nothing written");
  }
  return Status::ok();
}

}  // namespace

bool ProjectSeam::operator==(const ProjectSeam& other) const {
  const bool same_pick = pick.has_value() == other.pick.has_value() &&
                         (!pick || (pick->kind == other.pick->kind && pick->point == other.pick->point &&
                                    pick->size == other.pick->size && pick->click_radius == other.pick->click_radius &&
                                    pick->end == other.pick->end && pick->through == other.pick->through));
  return id == other.id && colour == other.colour && origin == other.origin && same_pick && pixels == other.pixels &&
         vertices == other.vertices;
}

Result<Project> readProject(const std::filesystem::path& file) {
  auto opened = YamlReader::open(file);
  if (!opened) return opened.status();
  const YamlReader& yaml = *opened;
  const NodeReader reader(file);
  Project project;
  auto format = yaml.readString("format");
  if (!format) return format.status();
  if (*format != "seampilot-project") return yaml.error("format", "must be seampilot-project", *format);
  auto version = yaml.readInt("version");
  if (!version) return version.status();
  if (*version != kProjectFormatVersion) {
    return yaml.error("version", detail::concat("this SeamPilot reads version ", kProjectFormatVersion),
                      std::to_string(*version));
  }
  auto mode_text = yaml.readString("capture_mode");
  if (!mode_text) return mode_text.status();
  // moved_camera: one camera moved by the robot, its two views read as a stereo pair.
  const bool moved = *mode_text == "moved_camera";
  auto mode = moved ? Result<CaptureMode>(CaptureMode::kStereo) : captureModeFromString(*mode_text);
  if (!mode) return yaml.error("capture_mode", "use psvs or stereo (or moved_camera)", *mode_text);
  project.files.mode = *mode;
  auto rig = reader.path(yaml.node("rig"), "rig", true);
  if (!rig) return rig.status();
  project.files.rig = *rig;
  const cv::FileNode images = yaml.node("images");
  if (images.empty() || images.isNone()) return yaml.error("images", "missing");
  if (!images.isMap()) return yaml.error("images", "must be a map { complex } or { left, right }");
  if (*mode == CaptureMode::kPsvs) {
    auto complex = reader.path(images["complex"], "images.complex", true);
    if (!complex) return complex.status();
    project.files.complex = *complex;
  } else {
    auto left = reader.path(images["left"], "images.left", true);
    if (!left) return left.status();
    auto right = reader.path(images["right"], "images.right", true);
    if (!right) return right.status();
    project.files.left = *left;
    project.files.right = *right;
  }
  auto handeye = reader.path(yaml.node("handeye"), "handeye", false);
  if (!handeye) return handeye.status();
  auto flange = reader.path(yaml.node("flange"), "flange", false);
  if (!flange) return flange.status();
  if (moved && handeye->empty()) return yaml.error("handeye", "a moved_camera project needs its hand-eye F_T_C");
  if (!moved && handeye->empty() != flange->empty()) {
    return yaml.error(handeye->empty() ? "handeye" : "flange", "handeye and flange go together");
  }
  if (moved) {
    const cv::FileNode poses = yaml.node("moved_camera");
    if (poses.empty() || poses.isNone()) return yaml.error("moved_camera", "missing (the two flange poses)");
    if (!poses.isMap())
      return yaml.error("moved_camera", "must be a map { world_from_flange_first, world_from_flange_second }");
    MovedCameraCapture capture;
    auto first = readPose(reader, poses["world_from_flange_first"], "moved_camera.world_from_flange_first");
    if (!first) return first.status();
    auto second = readPose(reader, poses["world_from_flange_second"], "moved_camera.world_from_flange_second");
    if (!second) return second.status();
    capture.world_from_flange_first = *first;
    capture.world_from_flange_second = *second;
    project.moved_camera = capture;
  }
  project.files.handeye = *handeye;
  project.files.flange = *flange;
  auto pipeline = readPipelineSteps(reader, yaml.node("pipeline"), file);
  if (!pipeline) return pipeline.status();
  project.pipeline = *pipeline;

  const cv::FileNode path = yaml.node("path");
  if (!path.empty() && !path.isNone()) {
    if (!path.isMap()) return yaml.error("path", "must be a map { max_seeds, points, profile, ... }");
    PathParameters& parameters = project.parameters;
    if (!path["max_seeds"].empty()) {
      auto value = reader.integerIn(path["max_seeds"], "path.max_seeds", 2, 100);
      if (!value) return value.status();
      parameters.max_seeds = *value;
    }
    if (!path["points"].empty()) {
      auto value = reader.integerIn(path["points"], "path.points", 3, 1000);
      if (!value) return value.status();
      parameters.points = *value;
    }
    if (!path["follow_ends_px"].empty()) {
      auto value = reader.integerIn(path["follow_ends_px"], "path.follow_ends_px", 0, 10000);
      if (!value) return value.status();
      parameters.follow_ends_px = *value;
    }
    if (!path["profile"].empty()) {
      auto text = reader.text(path["profile"], "path.profile");
      if (!text) return text.status();
      auto profile = profileFromOptionName(*text);
      if (!profile) return reader.error("path.profile", "use auto, line, bright or step", *text);
      parameters.profile = *profile;
    }
    if (!path["min_depth_mm"].empty()) {
      auto value = reader.number(path["min_depth_mm"], "path.min_depth_mm");
      if (!value) return value.status();
      if (*value <= 0) return reader.error("path.min_depth_mm", "must be > 0", formatNumber(*value));
      parameters.depth.min_mm = *value;
    }
    if (!path["max_depth_mm"].empty()) {
      auto value = reader.number(path["max_depth_mm"], "path.max_depth_mm");
      if (!value) return value.status();
      if (*value <= parameters.depth.min_mm) {
        return reader.error("path.max_depth_mm", "must be > path.min_depth_mm", formatNumber(*value));
      }
      parameters.depth.max_mm = *value;
    }
    if (!path["click_radius"].empty()) {
      auto value = reader.integerIn(path["click_radius"], "path.click_radius", 0, 1000);
      if (!value) return value.status();
      project.click_radius = *value;
    }
  }
  auto seams = readSeams(reader, yaml.node("seams"), project.seam_image_size);
  if (!seams) return seams.status();
  project.seams = *seams;
  auto results = readResults(reader, yaml.node("results"));
  if (!results) return results.status();
  project.results = *results;
  return project;
}

Result<std::string> projectToYaml(const std::filesystem::path& file, const Project& project) {
  if (Status status = checkWritable(file, project); !status) return status;
  try {
    cv::FileStorage storage(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (Status status = writeProjectTo(storage, file, project); !status) return status;
    return storage.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return Status::error(file.string() + ": " + e.what());
  }
}

Status writeProject(const std::filesystem::path& file, const Project& project) {
  auto text = projectToYaml(file, project);
  if (!text) return text.status();
  return writeTextFileAtomically(file, *text);
}

Result<JobRig> movedCameraJobRig(PinholeCamera camera, cv::Size image_size, const Isometry3& flange_from_camera,
                                 const MovedCameraCapture& capture, double min_baseline_mm) {
  if (camera.width == 0 && camera.height == 0) {
    camera.width = image_size.width;
    camera.height = image_size.height;
  }
  auto moved = movedCameraRig(camera, capture.world_from_flange_first, capture.world_from_flange_second,
                              flange_from_camera, min_baseline_mm);
  if (!moved) return moved.status();
  JobRig rig;
  rig.mode = CaptureMode::kStereo;
  rig.stereo = moved->rig;
  rig.flange_from_camera = flange_from_camera;
  rig.world_from_flange = capture.world_from_flange_first;
  return rig;
}

Status loadProjectInputs(const Project& project, SeamJob& job) {
  if (!project.moved_camera) return job.loadInputs(project.files);
  const JobFiles& files = project.files;
  auto stereo = readStereoRig(files.rig);
  if (!stereo) return stereo.status();
  auto flange_from_camera = readHandEye(files.handeye);
  if (!flange_from_camera) return flange_from_camera.status();
  auto first = readWorkflowImage(files.left, "view 1");
  if (!first) return first.status();
  auto second = readWorkflowImage(files.right, "view 2");
  if (!second) return second.status();
  auto rig = movedCameraJobRig(stereo->left, first->size(), *flange_from_camera, *project.moved_camera);
  if (!rig) return Status::error(files.rig.string() + ": " + rig.message());
  return job.setInputs(*rig, *first, *second, files.rig.string() + " (moved camera)");
}

std::vector<ProjectSeam> projectSeamsFrom(const SeamSet& seams, const std::map<int, SeamPick>& picks) {
  std::vector<ProjectSeam> result;
  for (const Seam& seam : seams.seams()) {
    ProjectSeam saved;
    saved.id = seam.id;
    saved.colour = seam.color;
    saved.origin = seam.origin;
    saved.pixels = seam.pixels;
    saved.vertices = seam.vertices;
    if (const auto it = picks.find(seam.id); it != picks.end()) saved.pick = it->second;
    result.push_back(std::move(saved));
  }
  return result;
}

namespace {

// Three drawn points are a polyline or an arc through them; the file keeps the points (and
// for a PSVS the pick). An arc pick says arc; else the saved pixels decide: an arc when they
// all lie on the arc's rasterisation but not all on the polyline's.
bool drawnAsArc(const ProjectSeam& seam, cv::Size size) {
  if (seam.origin != Seam::Origin::Drawn || seam.vertices.size() != 3) return false;
  if (seam.pick && seam.pick->kind == SeamPick::Kind::kArc) return true;
  if (seam.pixels.empty()) return false;
  SeamSet scratch(size);
  int arc_id = 0, polyline_id = 0;
  if (!scratch.addArcThrough(seam.vertices[0], seam.vertices[1], seam.vertices[2], &arc_id)) return false;
  if (!scratch.addPolyline(seam.vertices, &polyline_id)) return true;
  auto covers = [&](int id) {
    const Seam* drawn = scratch.find(id);
    return std::all_of(seam.pixels.begin(), seam.pixels.end(), [&](const cv::Point& p) { return drawn->contains(p); });
  };
  return covers(arc_id) && !covers(polyline_id);
}

}  // namespace

Status restoreProjectSeams(const std::vector<ProjectSeam>& saved, SeamJob& job) {
  SeamSet& seams = job.seams();
  const cv::Size size = seams.imageSize();
  if (!saved.empty() && size.width == 0) return Status::error("load the images before the seams");
  seams = SeamSet(size);
  // A fresh set hands out ids 1, 2, ... and never reuses one: burn the ids the project skips
  // (seams that were removed) with a one-pixel drawn seam removed at once.
  int next_id = 1;
  for (const ProjectSeam& seam : saved) {
    const std::string name = "seam " + std::to_string(seam.id);
    if (seam.id < next_id) return Status::error(name + ": ids must increase in pick order");
    for (; next_id < seam.id; ++next_id) {
      int burnt = 0;
      if (Status status = seams.addLine({0, 0}, {0, 0}, &burnt); !status) return status;
      if (Status status = seams.remove(burnt); !status) return status;
    }
    std::vector<cv::Point> expected = seam.pixels;
    std::sort(expected.begin(), expected.end(), rowMajorLess);
    expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
    int id = 0;
    Status status;
    if (seam.origin == Seam::Origin::Edge && !expected.empty()) {
      cv::Mat mask(size, CV_8UC1, cv::Scalar(0));
      for (const cv::Point& p : expected) mask.at<std::uint8_t>(p) = 255;
      status = seams.addByArea(mask, cv::Rect(cv::Point(), size), &id);
    } else if (seam.origin == Seam::Origin::Edge) {
      status = job.addPick(*seam.pick, &id);
    } else if (seam.vertices.size() == 2) {
      status = seams.addLine(seam.vertices[0], seam.vertices[1], &id);
    } else if (drawnAsArc(seam, size)) {
      status = seams.addArcThrough(seam.vertices[0], seam.vertices[1], seam.vertices[2], &id);
    } else {
      status = seams.addPolyline(seam.vertices, &id);
    }
    if (!status) return Status::error(name + ": " + status.message());
    ++next_id;
    if (seam.origin == Seam::Origin::Drawn && !expected.empty() && seams.find(id)->pixels != expected) {
      // Pixels erased after drawing: erase them again where no other seam has them.
      const cv::Mat labels = seams.labelImage();
      for (const cv::Point& p : std::vector<cv::Point>(seams.find(id)->pixels)) {
        if (std::binary_search(expected.begin(), expected.end(), p, rowMajorLess)) continue;
        if (labels.at<int>(p) != id) continue;
        if (Status erased = seams.erase(cv::Rect(p, cv::Size(1, 1))); !erased) return erased;
      }
    }
    const Seam* made = seams.find(id);
    if (made == nullptr || made->pixels != expected) {
      if (!expected.empty())
        return Status::error(name + ": its pixels cannot be restored (they overlap an earlier seam)");
    }
    if (Status recoloured = seams.recolor(id, seam.colour); !recoloured) return recoloured;
  }
  seams.clearHistory();
  return Status::ok();
}

}  // namespace seampilot
