#include "seampilot/core/calibration.h"

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/triangulation.h"
#include "seampilot/core/yaml_io.h"
#include "seampilot/core/yaml_text_check.h"

namespace seampilot {
namespace {

constexpr int kUnsupportedFlags = cv::CALIB_THIN_PRISM_MODEL | cv::CALIB_TILTED_MODEL;

std::string sizeText(cv::Size size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

std::string fixed(double value, int digits = 3) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << value;
  return out.str();
}

Isometry3 isometryFromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat rotation;
  cv::Rodrigues(rvec, rotation);
  Eigen::Matrix3d r;
  cv::cv2eigen(rotation, r);
  Isometry3 pose = Isometry3::Identity();
  pose.linear() = nearestRotation(r);
  pose.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return pose;
}

double combinedRms(double a, size_t na, double b, size_t nb) {
  return std::sqrt((a * a * static_cast<double>(na) + b * b * static_cast<double>(nb)) / static_cast<double>(na + nb));
}

// Pinhole parameters in kIntrinsicParameterNames order (the first 12).
std::vector<double> parameterVector(const PinholeCamera& camera) {
  std::vector<double> values = {camera.fx, camera.fy, camera.cx, camera.cy};
  values.insert(values.end(), camera.distortion.begin(), camera.distortion.begin() + 4);  // k1 k2 p1 p2
  values.push_back(camera.distortion[4]);                                                 // k3
  values.push_back(camera.distortion[5]);
  values.push_back(camera.distortion[6]);
  values.push_back(camera.distortion[7]);
  return values;
}

Status checkFlags(int flags) {
  if (flags & kUnsupportedFlags)
    return Status::error("calibration flags: thin-prism and tilted models are not supported by PinholeCamera");
  return Status::ok();
}

// Ideal (undistorted) pixel of a raw pixel.
Eigen::Vector2d idealPixel(const PinholeCamera& camera, const cv::Point2f& pixel) {
  const Eigen::Vector3d ray = camera.unproject(Eigen::Vector2d(pixel.x, pixel.y));
  return Eigen::Vector2d(camera.fx * ray.x() + camera.skew * ray.y() + camera.cx, camera.fy * ray.y() + camera.cy);
}

Eigen::Matrix3d fundamentalMatrix(const StereoRig& rig) {
  const Eigen::Matrix3d r = rig.right_from_left.rotation();
  const Eigen::Vector3d t = rig.right_from_left.translation();
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  const Eigen::Matrix3d k1 = rig.left.cameraMatrix();
  const Eigen::Matrix3d k2 = rig.right.cameraMatrix();
  return k2.inverse().transpose() * tx * r * k1.inverse();
}

Status checkDetectionPoints(const BoardSpec& board, const std::string& name, const BoardDetection& detection) {
  const std::string prefix = "view '" + name + "': ";
  const auto& ids = detection.point_ids;
  if (ids.empty()) {
    if (static_cast<int>(detection.image_points.size()) != board.pointCount()) {
      return Status::error(prefix + std::to_string(detection.image_points.size()) + " points detected, board " +
                           board.toString() + " has " + std::to_string(board.pointCount()));
    }
    return Status::ok();
  }
  if (ids.size() != detection.image_points.size()) {
    return Status::error(prefix + std::to_string(ids.size()) + " point ids for " +
                         std::to_string(detection.image_points.size()) + " points");
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < 0 || ids[i] >= board.pointCount()) {
      return Status::error(prefix + "point id " + std::to_string(ids[i]) + " is not a corner of board " +
                           board.toString() + " (0.." + std::to_string(board.pointCount() - 1) + ")");
    }
    if (i > 0 && ids[i] <= ids[i - 1]) return Status::error(prefix + "point ids are not ascending");
  }
  if (static_cast<int>(ids.size()) < kMinPartialBoardPoints) {
    return Status::error(prefix + std::to_string(ids.size()) + " corners, at least " +
                         std::to_string(kMinPartialBoardPoints) + " are needed");
  }
  if (boardPointsCollinear(board.objectPointsOf(ids))) return Status::error(prefix + "all corners lie on one line");
  return Status::ok();
}

// The two detections restricted to the board points both hold (ascending ids).
void keepCommonPoints(BoardDetection& left, BoardDetection& right) {
  if (left.point_ids.empty() && right.point_ids.empty()) return;
  auto idsOf = [](const BoardDetection& d) {
    if (!d.point_ids.empty()) return d.point_ids;
    std::vector<int> all(d.image_points.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    return all;
  };
  const std::vector<int> left_ids = idsOf(left), right_ids = idsOf(right);
  BoardDetection new_left = left, new_right = right;
  new_left.point_ids.clear();
  new_left.image_points.clear();
  new_right.point_ids.clear();
  new_right.image_points.clear();
  size_t a = 0, b = 0;
  while (a < left_ids.size() && b < right_ids.size()) {
    if (left_ids[a] < right_ids[b]) {
      ++a;
    } else if (right_ids[b] < left_ids[a]) {
      ++b;
    } else {
      new_left.point_ids.push_back(left_ids[a]);
      new_left.image_points.push_back(left.image_points[a++]);
      new_right.point_ids.push_back(right_ids[b]);
      new_right.image_points.push_back(right.image_points[b++]);
    }
  }
  left = std::move(new_left);
  right = std::move(new_right);
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Intrinsics

Coverage computeCoverage(const std::vector<std::vector<cv::Point2f>>& image_points, cv::Size image_size, int grid_cols,
                         int grid_rows, int board_cols, int board_rows) {
  SP_CHECK(grid_cols > 0 && grid_rows > 0 && image_size.width > 0 && image_size.height > 0);
  Coverage coverage;
  coverage.grid_cols = grid_cols;
  coverage.grid_rows = grid_rows;
  coverage.cell_counts = cv::Mat::zeros(grid_rows, grid_cols, CV_32S);
  cv::Mat mask = cv::Mat::zeros(image_size, CV_8U);
  for (const auto& points : image_points) {
    for (const auto& p : points) {
      const int cx = std::clamp(static_cast<int>(p.x * grid_cols / image_size.width), 0, grid_cols - 1);
      const int cy = std::clamp(static_cast<int>(p.y * grid_rows / image_size.height), 0, grid_rows - 1);
      coverage.cell_counts.at<int>(cy, cx) += 1;
    }
    if (static_cast<int>(points.size()) == board_cols * board_rows && board_cols > 1 && board_rows > 1) {
      // The outline of the point grid.
      std::vector<cv::Point> outline = {points[0], points[board_cols - 1], points[points.size() - 1],
                                        points[points.size() - board_cols]};
      cv::fillConvexPoly(mask, outline, cv::Scalar(255));
    } else if (points.size() >= 3) {
      std::vector<cv::Point2f> hull;
      cv::convexHull(points, hull);
      std::vector<cv::Point> hull_int(hull.begin(), hull.end());
      cv::fillConvexPoly(mask, hull_int, cv::Scalar(255));
    }
  }
  coverage.cell_fraction = static_cast<double>(cv::countNonZero(coverage.cell_counts)) / (grid_cols * grid_rows);
  coverage.area_fraction = static_cast<double>(cv::countNonZero(mask)) / (image_size.area());
  return coverage;
}

Result<IntrinsicsCalibration> calibrateIntrinsics(const BoardSpec& board, const std::vector<CalibrationView>& views,
                                                  const IntrinsicsOptions& options) {
  if (Status status = checkFlags(options.flags); !status) return status;
  IntrinsicsCalibration result;
  result.board = board;
  result.flags = options.flags;
  cv::Size image_size;
  std::string size_source;
  for (const auto& view : views) {
    if (view.detection.image_size.area() > 0) {
      if (image_size.area() == 0) {
        image_size = view.detection.image_size;
        size_source = view.name;
      } else if (view.detection.image_size != image_size) {
        return Status::error("image '" + view.name + "' is " + sizeText(view.detection.image_size) + ", but '" +
                             size_source + "' is " + sizeText(image_size) + ": all views must have one size");
      }
    }
    if (!view.detection.found) {
      result.skipped_views.push_back(view.name);
      continue;
    }
    if (Status status = checkDetectionPoints(board, view.name, view.detection); !status) return status;
    result.view_names.push_back(view.name);
    result.image_points.push_back(view.detection.image_points);
    result.point_ids.push_back(view.detection.point_ids);
  }
  const int used = static_cast<int>(result.view_names.size());
  if (used < std::max(options.min_views, 1)) {
    std::string message = "too few views: the board " + board.toString() + " was found in " + std::to_string(used) +
                          " of " + std::to_string(views.size()) + " images, at least " +
                          std::to_string(options.min_views) + " are needed";
    if (!result.skipped_views.empty()) {
      message += " (not found in:";
      for (const auto& name : result.skipped_views) message += " " + name;
      message += ")";
    }
    return Status::error(message);
  }
  std::vector<std::vector<cv::Point3f>> object_points;
  for (const auto& ids : result.point_ids) object_points.push_back(board.objectPointsOf(ids));
  cv::Mat camera_matrix, distortion, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    result.rms_px =
        cv::calibrateCamera(object_points, result.image_points, image_size, camera_matrix, distortion, rvecs, tvecs,
                            std_intrinsics, std_extrinsics, per_view, options.flags,
                            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, DBL_EPSILON));
  } catch (const cv::Exception& e) {
    return Status::error("cv::calibrateCamera failed: " + e.msg);
  }
  if (!std::isfinite(result.rms_px)) return Status::error("cv::calibrateCamera gave a non-finite RMS");
  if (distortion.total() > 8) distortion = distortion.colRange(0, 8).clone();
  result.camera = PinholeCamera::fromOpenCv(camera_matrix, distortion.reshape(1, 1), image_size);
  for (int i = 0; i < used; ++i) {
    result.per_view_rms_px.push_back(per_view.at<double>(i));
    result.camera_from_board.push_back(
        isometryFromRvecTvec(rvecs[static_cast<size_t>(i)], tvecs[static_cast<size_t>(i)]));
  }
  for (int i = 0; i < static_cast<int>(std_intrinsics.total()) && i < 18; ++i)
    result.std_deviations.push_back(std_intrinsics.at<double>(i));
  result.std_deviations.resize(18, 0.0);
  result.coverage = computeCoverage(result.image_points, image_size, options.coverage_cols, options.coverage_rows,
                                    board.cols, board.rows);
  return result;
}

Result<IntrinsicsCalibration> recalibrateWithout(const BoardSpec& board, const std::vector<CalibrationView>& views,
                                                 const std::vector<std::string>& drop,
                                                 const IntrinsicsOptions& options) {
  std::vector<CalibrationView> kept;
  std::set<std::string> names(drop.begin(), drop.end());
  for (const auto& name : drop) {
    if (std::none_of(views.begin(), views.end(), [&](const CalibrationView& v) { return v.name == name; }))
      return Status::error("cannot drop view '" + name + "': there is no view of that name");
  }
  for (const auto& view : views)
    if (!names.count(view.name)) kept.push_back(view);
  return calibrateIntrinsics(board, kept, options);
}

// ---------------------------------------------------------------------------------------
// Camera files

namespace {

Status checkCameraMatrix(const std::filesystem::path& file, const std::string& key, const cv::Mat& k) {
  if (!(k.at<double>(0, 0) > 0))
    return Status::error(yamlKeyError(file, key, "fx must be > 0", formatNumber(k.at<double>(0, 0))));
  if (!(k.at<double>(1, 1) > 0))
    return Status::error(yamlKeyError(file, key, "fy must be > 0", formatNumber(k.at<double>(1, 1))));
  if (std::abs(k.at<double>(1, 0)) > 1e-12 || std::abs(k.at<double>(2, 0)) > 1e-12 ||
      std::abs(k.at<double>(2, 1)) > 1e-12 || std::abs(k.at<double>(2, 2) - 1.0) > 1e-9) {
    return Status::error(yamlKeyError(file, key, "must be upper triangular with K(2,2) = 1"));
  }
  return Status::ok();
}

Status checkDistortion(const std::filesystem::path& file, const std::string& key, const cv::Mat& d) {
  for (int i = 8; i < static_cast<int>(d.total()); ++i) {
    if (d.at<double>(i) != 0.0)
      return Status::error(yamlKeyError(file, key, "coefficients from index 8 on are not modelled and must be 0",
                                        formatNumber(d.at<double>(i))));
  }
  return Status::ok();
}

cv::Mat firstEight(const cv::Mat& d) {
  cv::Mat row = d.reshape(1, 1);
  return row.cols > 8 ? row.colRange(0, 8).clone() : row.clone();
}

std::string rowData(const std::vector<double>& values) {
  std::ostringstream out;
  out << std::setprecision(17) << "[";
  for (size_t i = 0; i < values.size(); ++i) out << (i ? ", " : "") << values[i];
  out << "]";
  return out.str();
}

}  // namespace

Status writeOpenCvCameraFile(const std::filesystem::path& file, const IntrinsicsCalibration& calibration) {
  if (Status status = calibration.camera.validate(); !status)
    return Status::error(file.string() + ": " + status.message() + "; nothing written");
  return writeYamlFile(file, [&](cv::FileStorage& fs) -> Status {
    const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    char time_text[64];
    std::strftime(time_text, sizeof(time_text), "%c", std::gmtime(&now));
    fs << "calibration_time" << std::string(time_text);
    fs << "nr_of_frames" << static_cast<int>(calibration.view_names.size());
    fs << "image_width" << calibration.camera.width;
    fs << "image_height" << calibration.camera.height;
    fs << "board_width" << calibration.board.cols;
    fs << "board_height" << calibration.board.rows;
    fs << "square_size" << calibration.board.square_mm;
    fs << "board" << calibration.board.toString();
    fs << "flags" << calibration.flags;
    fs << "camera_matrix" << calibration.camera.cameraMatrixCv();
    fs << "distortion_coefficients" << calibration.camera.distortionCv();
    fs << "avg_reprojection_error" << calibration.rms_px;
    fs << "per_view_reprojection_errors" << cv::Mat(calibration.per_view_rms_px, true);
    fs << "view_names"
       << "[";
    for (const auto& name : calibration.view_names) fs << name;
    fs << "]";
    return Status::ok();
  });
}

Result<CameraFile> readOpenCvCameraFile(const std::filesystem::path& file) {
  auto yaml = YamlReader::open(file);
  if (!yaml) return yaml.status();
  auto width = yaml->readInt("image_width");
  if (!width) return width.status();
  auto height = yaml->readInt("image_height");
  if (!height) return height.status();
  if (*width <= 0) return yaml->error("image_width", "must be > 0", std::to_string(*width));
  if (*height <= 0) return yaml->error("image_height", "must be > 0", std::to_string(*height));
  auto k = yaml->readMatrix("camera_matrix", 3, 3);
  if (!k) return k.status();
  if (Status status = checkCameraMatrix(file, "camera_matrix", *k); !status) return status;
  auto d = yaml->readVector("distortion_coefficients", {4, 5, 8, 12, 14});
  if (!d) return d.status();
  if (Status status = checkDistortion(file, "distortion_coefficients", *d); !status) return status;
  CameraFile result;
  result.camera = PinholeCamera::fromOpenCv(*k, firstEight(*d), cv::Size(*width, *height));
  auto rms = yaml->readOptionalDouble("avg_reprojection_error");
  if (!rms) return rms.status();
  if (rms->has_value()) result.avg_reprojection_error_px = **rms;
  if (yaml->has("per_view_reprojection_errors")) {
    const cv::FileNode node = yaml->node("per_view_reprojection_errors");
    cv::Mat errors;
    try {
      node >> errors;
    } catch (const cv::Exception&) {
      return yaml->error("per_view_reprojection_errors", "is not a matrix");
    }
    errors.convertTo(errors, CV_64F);
    for (size_t i = 0; i < errors.total(); ++i)
      result.per_view_reprojection_errors_px.push_back(errors.at<double>(static_cast<int>(i)));
  }
  if (Status status = result.camera.validate(); !status) return Status::error(file.string() + ": " + status.message());
  return result;
}

Status writeRosCameraInfo(const std::filesystem::path& file, const PinholeCamera& camera,
                          const std::string& camera_name) {
  if (Status status = camera.validate(); !status)
    return Status::error(file.string() + ": " + status.message() + "; nothing written");
  const bool rational = camera.distortion[5] != 0.0 || camera.distortion[6] != 0.0 || camera.distortion[7] != 0.0;
  std::vector<double> d(camera.distortion.begin(), camera.distortion.begin() + (rational ? 8 : 5));
  const Eigen::Matrix3d k = camera.cameraMatrix();
  std::vector<double> kv, pv;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) kv.push_back(k(r, c));
    for (int c = 0; c < 4; ++c) pv.push_back(c < 3 ? k(r, c) : 0.0);
  }
  std::ostringstream out;
  out << "image_width: " << camera.width << "\n"
      << "image_height: " << camera.height << "\n"
      << "camera_name: " << camera_name << "\n"
      << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: " << rowData(kv) << "\n"
      << "distortion_model: " << (rational ? "rational_polynomial" : "plumb_bob") << "\n"
      << "distortion_coefficients:\n  rows: 1\n  cols: " << d.size() << "\n  data: " << rowData(d) << "\n"
      << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: " << rowData({1, 0, 0, 0, 1, 0, 0, 0, 1}) << "\n"
      << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: " << rowData(pv) << "\n";
  return writeTextFileAtomically(file, out.str());
}

Result<PinholeCamera> readRosCameraInfo(const std::filesystem::path& file) {
  std::ifstream stream(file);
  if (!stream) return Status::error(file.string() + ": cannot open the file");
  std::stringstream content;
  content << stream.rdbuf();
  std::string text = content.str();
  if (text.empty()) return Status::error(file.string() + ": the file is empty");
  // Input that hangs OpenCV 4.6's parser is refused first, as in every YAML loader.
  if (const std::string problem = yamlTextProblem(text); !problem.empty())
    return Status::error(file.string() + ": not valid YAML: " + problem);
  // ROS writes plain YAML; cv::FileStorage wants its directive first.
  if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n---\n" + text;
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    return Status::error(file.string() + ": not valid YAML: " + e.msg);
  } catch (const std::exception& e) {
    // OpenCV's parser lets std::length_error out of some corrupt files (fuzz finding).
    return Status::error(file.string() + ": not valid YAML (" + e.what() + ")");
  }
  if (!fs.isOpened()) return Status::error(file.string() + ": not valid YAML");
  auto readInt = [&](const std::string& key) -> Result<int> {
    const cv::FileNode node = fs[key];
    if (node.empty()) return Status::error(yamlKeyError(file, key, "missing"));
    if (!node.isInt()) return Status::error(yamlKeyError(file, key, "must be an integer"));
    return static_cast<int>(node);
  };
  auto readData = [&](const std::string& key, const std::vector<size_t>& lengths) -> Result<std::vector<double>> {
    const cv::FileNode node = fs[key];
    if (node.empty()) return Status::error(yamlKeyError(file, key, "missing"));
    const cv::FileNode data = node["data"];
    if (data.empty() || !data.isSeq()) return Status::error(yamlKeyError(file, key + ".data", "missing or not a list"));
    std::vector<double> values;
    for (const auto& item : data) {
      if (!item.isReal() && !item.isInt())
        return Status::error(yamlKeyError(file, key + ".data", "holds a non-number"));
      values.push_back(static_cast<double>(item));
      if (!std::isfinite(values.back()))
        return Status::error(yamlKeyError(file, key + ".data", "holds a non-finite value"));
    }
    if (std::find(lengths.begin(), lengths.end(), values.size()) == lengths.end())
      return Status::error(
          yamlKeyError(file, key + ".data", "has the wrong number of values", std::to_string(values.size())));
    return values;
  };
  auto width = readInt("image_width");
  if (!width) return width.status();
  auto height = readInt("image_height");
  if (!height) return height.status();
  if (*width <= 0 || *height <= 0)
    return Status::error(yamlKeyError(file, *width <= 0 ? "image_width" : "image_height", "must be > 0"));
  auto k = readData("camera_matrix", {9});
  if (!k) return k.status();
  cv::Mat km(3, 3, CV_64F, k->data());
  if (Status status = checkCameraMatrix(file, "camera_matrix", km); !status) return status;
  auto d = readData("distortion_coefficients", {0, 4, 5, 8});
  if (!d) return d.status();
  const cv::FileNode model = fs["distortion_model"];
  if (!model.empty()) {
    const std::string name = static_cast<std::string>(model);
    if (name != "plumb_bob" && name != "rational_polynomial")
      return Status::error(yamlKeyError(file, "distortion_model", "must be plumb_bob or rational_polynomial", name));
  }
  cv::Mat dm = d->empty() ? cv::Mat() : cv::Mat(1, static_cast<int>(d->size()), CV_64F, d->data()).clone();
  PinholeCamera camera = PinholeCamera::fromOpenCv(km.clone(), dm, cv::Size(*width, *height));
  if (Status status = camera.validate(); !status) return Status::error(file.string() + ": " + status.message());
  return camera;
}

Result<PinholeCamera> readCameraFile(const std::filesystem::path& file) {
  std::ifstream stream(file);
  if (!stream) return Status::error(file.string() + ": cannot open the file");
  std::string first;
  std::getline(stream, first);
  if (first.rfind("%YAML", 0) == 0) {
    auto camera = readOpenCvCameraFile(file);
    if (!camera) return camera.status();
    return camera->camera;
  }
  return readRosCameraInfo(file);
}

// ---------------------------------------------------------------------------------------
// Reports (one camera)

namespace {

nlohmann::json cameraJson(const PinholeCamera& camera) {
  nlohmann::json j;
  j["image_width"] = camera.width;
  j["image_height"] = camera.height;
  j["fx"] = camera.fx;
  j["fy"] = camera.fy;
  j["cx"] = camera.cx;
  j["cy"] = camera.cy;
  j["skew"] = camera.skew;
  j["distortion_k1_k2_p1_p2_k3_k4_k5_k6"] = std::vector<double>(camera.distortion.begin(), camera.distortion.end());
  return j;
}

nlohmann::json intrinsicsJson(const IntrinsicsCalibration& c) {
  nlohmann::json j;
  j["board"] = c.board.toString();
  j["camera"] = cameraJson(c.camera);
  j["flags"] = c.flags;
  j["rms_px"] = c.rms_px;
  j["views"] = nlohmann::json::array();
  for (size_t i = 0; i < c.view_names.size(); ++i)
    j["views"].push_back({{"name", c.view_names[i]}, {"rms_px", c.per_view_rms_px[i]}});
  j["skipped_views"] = c.skipped_views;
  nlohmann::json std_dev;
  for (size_t i = 0; i < c.std_deviations.size() && i < 12; ++i)
    std_dev[kIntrinsicParameterNames[i]] = c.std_deviations[i];
  j["std_deviations"] = std_dev;
  j["coverage"] = {{"grid", std::to_string(c.coverage.grid_cols) + "x" + std::to_string(c.coverage.grid_rows)},
                   {"cell_fraction", c.coverage.cell_fraction},
                   {"area_fraction", c.coverage.area_fraction}};
  return j;
}

std::string verdictForRms(double rms) {
  if (rms <= 0.3) return "good";
  if (rms <= 0.6) return "marginal";
  return "bad";
}

void appendIntrinsicsText(std::ostringstream& out, const IntrinsicsCalibration& c, const std::string& title) {
  out << title << ": " << c.view_names.size() << " views, RMS " << fixed(c.rms_px) << " px (" << verdictForRms(c.rms_px)
      << ")\n";
  const auto& s = c.std_deviations;
  out << "  fx " << fixed(c.camera.fx, 2) << " +- " << fixed(s[0], 2) << "  fy " << fixed(c.camera.fy, 2) << " +- "
      << fixed(s[1], 2) << "  cx " << fixed(c.camera.cx, 2) << " +- " << fixed(s[2], 2) << "  cy "
      << fixed(c.camera.cy, 2) << " +- " << fixed(s[3], 2) << " px\n";
  out << "  k1 " << fixed(c.camera.distortion[0], 5) << "  k2 " << fixed(c.camera.distortion[1], 5) << "  p1 "
      << fixed(c.camera.distortion[2], 5) << "  p2 " << fixed(c.camera.distortion[3], 5) << "  k3 "
      << fixed(c.camera.distortion[4], 5) << "\n";
  out << "  coverage: " << fixed(100 * c.coverage.cell_fraction, 0) << " % of " << c.coverage.grid_cols << "x"
      << c.coverage.grid_rows << " cells, " << fixed(100 * c.coverage.area_fraction, 0) << " % of the image area";
  if (c.coverage.cell_fraction < 0.6) out << " (low: move the board towards the empty corners)";
  out << "\n  per view:";
  for (size_t i = 0; i < c.view_names.size(); ++i)
    out << "\n    " << c.view_names[i] << "  " << fixed(c.per_view_rms_px[i]) << " px";
  out << "\n";
  if (!c.skipped_views.empty()) {
    out << "  board not found in:";
    for (const auto& name : c.skipped_views) out << " " << name;
    out << "\n";
  }
}

}  // namespace

std::string intrinsicsReportJson(const IntrinsicsCalibration& calibration) {
  nlohmann::json j = intrinsicsJson(calibration);
  j["kind"] = "intrinsics";
  j["verdict"] = verdictForRms(calibration.rms_px);
  return j.dump(2) + "\n";
}

std::string intrinsicsReportText(const IntrinsicsCalibration& calibration) {
  std::ostringstream out;
  appendIntrinsicsText(out, calibration, "Camera intrinsics (" + calibration.board.toString() + ")");
  return out.str();
}

// ---------------------------------------------------------------------------------------
// Two cameras

double averageEpipolarError(const StereoRig& rig, const std::vector<cv::Point2f>& left,
                            const std::vector<cv::Point2f>& right) {
  SP_CHECK_EQ(left.size(), right.size());
  if (left.empty()) return 0.0;
  const Eigen::Matrix3d f = fundamentalMatrix(rig);
  double sum = 0.0;
  for (size_t i = 0; i < left.size(); ++i) {
    const Eigen::Vector2d pl = idealPixel(rig.left, left[i]);
    const Eigen::Vector2d pr = idealPixel(rig.right, right[i]);
    const Eigen::Vector3d hl(pl.x(), pl.y(), 1.0), hr(pr.x(), pr.y(), 1.0);
    const Eigen::Vector3d line_right = f * hl;             // in the right image
    const Eigen::Vector3d line_left = f.transpose() * hr;  // in the left image
    sum += std::abs(hr.dot(line_right)) / line_right.head<2>().norm() +
           std::abs(hl.dot(line_left)) / line_left.head<2>().norm();
  }
  return sum / static_cast<double>(left.size());
}

std::vector<Eigen::Vector3d> triangulateCorners(const StereoRig& rig, const std::vector<cv::Point2f>& left,
                                                const std::vector<cv::Point2f>& right) {
  SP_CHECK_EQ(left.size(), right.size());
  auto triangulator = StereoTriangulator::create(rig.leftProjection(), rig.rightProjection());
  SP_CHECK(triangulator.isOk(), triangulator.message());
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < left.size(); ++i) {
    auto point = triangulator->triangulate(idealPixel(rig.left, left[i]), idealPixel(rig.right, right[i]));
    points.push_back(point ? point->position : Eigen::Vector3d::Constant(std::nan("")));
  }
  return points;
}

Result<StereoCalibration> calibrateStereo(const BoardSpec& board, const std::vector<StereoView>& views,
                                          const StereoOptions& options) {
  StereoCalibration result;
  result.board = board;
  std::vector<CalibrationView> left_views, right_views;
  std::vector<std::string> used_names;
  cv::Size left_size, right_size;
  for (const auto& view : views) {
    for (const auto* detection : {&view.left, &view.right}) {
      cv::Size& size = detection == &view.left ? left_size : right_size;
      if (detection->image_size.area() == 0) continue;
      if (size.area() == 0) size = detection->image_size;
      if (detection->image_size != size) {
        return Status::error("pair '" + view.name + "': " + (detection == &view.left ? "left" : "right") +
                             " image is " + sizeText(detection->image_size) + ", earlier ones are " + sizeText(size));
      }
    }
    if (left_size.area() > 0 && right_size.area() > 0 && left_size != right_size) {
      return Status::error("pair '" + view.name + "': left images are " + sizeText(left_size) + " but right images " +
                           sizeText(right_size) + ": both cameras must have one size");
    }
    if (!view.left.found || !view.right.found) {
      const std::string where = !view.left.found && !view.right.found ? "either image"
                                : !view.left.found                    ? "the left image"
                                                                      : "the right image";
      result.skipped_pairs.push_back(view.name + " (board not found in " + where + ")");
      continue;
    }
    BoardDetection left_detection = view.left, right_detection = view.right;
    keepCommonPoints(left_detection, right_detection);
    if (!view.left.point_ids.empty() || !view.right.point_ids.empty()) {
      const std::vector<int>& common = left_detection.point_ids;
      if (static_cast<int>(common.size()) < kMinPartialBoardPoints ||
          boardPointsCollinear(board.objectPointsOf(common))) {
        result.skipped_pairs.push_back(view.name + " (only " + std::to_string(common.size()) +
                                       " corners seen in both images" +
                                       (common.size() >= 3 ? ", on one line or too few)" : ")"));
        continue;
      }
    }
    left_views.push_back({view.name, left_detection});
    right_views.push_back({view.name, right_detection});
    used_names.push_back(view.name);
  }
  const int used = static_cast<int>(used_names.size());
  if (used < std::max(options.intrinsics.min_views, 1)) {
    std::string message = "too few pairs: the board " + board.toString() + " was found in both images of " +
                          std::to_string(used) + " of " + std::to_string(views.size()) + " pairs, at least " +
                          std::to_string(options.intrinsics.min_views) + " are needed";
    for (const auto& skipped : result.skipped_pairs) message += "; " + skipped;
    return Status::error(message);
  }
  auto left = calibrateIntrinsics(board, left_views, options.intrinsics);
  if (!left) return Status::error("left camera: " + left.message());
  auto right = calibrateIntrinsics(board, right_views, options.intrinsics);
  if (!right) return Status::error("right camera: " + right.message());
  result.left_mono = *left;
  result.right_mono = *right;
  size_t point_total = 0;
  std::vector<std::vector<cv::Point3f>> object;
  for (const auto& ids : left->point_ids) {
    object.push_back(board.objectPointsOf(ids));
    point_total += object.back().size();
  }
  result.mono_rms_px = combinedRms(left->rms_px, point_total, right->rms_px, point_total);

  cv::Mat k1 = left->camera.cameraMatrixCv(), d1 = left->camera.distortionCv();
  cv::Mat k2 = right->camera.cameraMatrixCv(), d2 = right->camera.distortionCv();
  cv::Mat rotation, translation, essential, fundamental, per_view;
  int flags =
      options.intrinsics.flags | (options.refine_intrinsics ? cv::CALIB_USE_INTRINSIC_GUESS : cv::CALIB_FIX_INTRINSIC);
  try {
    result.rms_px =
        cv::stereoCalibrate(object, left->image_points, right->image_points, k1, d1, k2, d2,
                            left->camera.width > 0 ? cv::Size(left->camera.width, left->camera.height) : left_size,
                            rotation, translation, essential, fundamental, per_view, flags,
                            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-10));
  } catch (const cv::Exception& e) {
    return Status::error("cv::stereoCalibrate failed: " + e.msg);
  }
  if (!std::isfinite(result.rms_px)) return Status::error("cv::stereoCalibrate gave a non-finite RMS");
  const cv::Size size(left->camera.width, left->camera.height);
  result.rig.left = PinholeCamera::fromOpenCv(k1, firstEight(d1), size);
  result.rig.right = PinholeCamera::fromOpenCv(k2, firstEight(d2), size);
  Eigen::Matrix3d r;
  cv::cv2eigen(rotation, r);
  result.rig.right_from_left = Isometry3::Identity();
  result.rig.right_from_left.linear() = nearestRotation(r);
  result.rig.right_from_left.translation() =
      Eigen::Vector3d(translation.at<double>(0), translation.at<double>(1), translation.at<double>(2));
  if (Status status = result.rig.validate(); !status) return Status::error("stereo result: " + status.message());
  result.rig.rectification = result.rig.computeRectification();
  result.essential = essential;
  result.fundamental = fundamental;

  std::vector<cv::Point2f> all_left, all_right;
  for (int i = 0; i < used; ++i) {
    StereoPairError pair;
    pair.name = used_names[static_cast<size_t>(i)];
    pair.left_rms_px = per_view.at<double>(i, 0);
    pair.right_rms_px = per_view.at<double>(i, 1);
    const auto& pl = left->image_points[static_cast<size_t>(i)];
    const auto& pr = right->image_points[static_cast<size_t>(i)];
    pair.epipolar_px = averageEpipolarError(result.rig, pl, pr);
    all_left.insert(all_left.end(), pl.begin(), pl.end());
    all_right.insert(all_right.end(), pr.begin(), pr.end());
    const Isometry3 own =
        right->camera_from_board[static_cast<size_t>(i)] * left->camera_from_board[static_cast<size_t>(i)].inverse();
    pair.relative_rotation_deg = radToDeg(rotationDistance(own.rotation(), result.rig.right_from_left.rotation()));
    pair.relative_translation_mm = (own.translation() - result.rig.right_from_left.translation()).norm();
    result.pairs.push_back(pair);
  }
  result.average_epipolar_error_px = averageEpipolarError(result.rig, all_left, all_right);

  // ---- Explanation ----
  const double ratio = result.rms_px / std::max(result.mono_rms_px, 1e-12);
  std::ostringstream verdict;
  verdict << "stereo RMS " << fixed(result.rms_px) << " px is " << fixed(ratio, 2) << " x the mono RMS "
          << fixed(result.mono_rms_px) << " px";
  const bool explain = ratio > options.explain_ratio;
  verdict << (explain ? ": too high, the two cameras' solutions disagree" : ": consistent with the mono calibrations");
  result.explanation.push_back(verdict.str());
  // Pairs: stereo error well above the median, or a relative pose far from the rig's.
  std::vector<double> stereo_errors, rotations, translations;
  for (const auto& p : result.pairs) {
    stereo_errors.push_back(std::hypot(p.left_rms_px, p.right_rms_px) / std::sqrt(2.0));
    rotations.push_back(p.relative_rotation_deg);
    translations.push_back(p.relative_translation_mm);
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  const double median_error = median(stereo_errors);
  const double median_rotation = median(rotations);
  const double median_translation = median(translations);
  const double baseline = result.rig.baseline();
  for (size_t i = 0; i < result.pairs.size(); ++i) {
    const auto& p = result.pairs[i];
    const size_t mono_index = i;
    const double mono = combinedRms(left->per_view_rms_px[mono_index], 1, right->per_view_rms_px[mono_index], 1);
    const bool high_error = stereo_errors[i] > 2.0 * median_error && stereo_errors[i] > 1.5 * mono;
    const bool pose_off =
        (p.relative_rotation_deg > 3.0 * median_rotation && p.relative_rotation_deg > 0.2) ||
        (p.relative_translation_mm > 3.0 * median_translation && p.relative_translation_mm > 0.01 * baseline);
    if ((explain || high_error) && (high_error || pose_off)) {
      result.explanation.push_back(
          "pair '" + p.name + "': stereo error " + fixed(stereo_errors[i]) + " px against " + fixed(mono) +
          " px mono; its own right-from-left differs from the rig's by " + fixed(p.relative_rotation_deg, 2) +
          " deg and " + fixed(p.relative_translation_mm, 2) +
          " mm: the two images were probably not taken at the same moment (or the board moved); drop it");
    }
  }
  if (explain) {
    // Parameters the joint solution moved by more than 3 sigma of the mono estimate.
    for (int camera_index = 0; camera_index < 2; ++camera_index) {
      const IntrinsicsCalibration& mono = camera_index == 0 ? *left : *right;
      const PinholeCamera& joint = camera_index == 0 ? result.rig.left : result.rig.right;
      const std::vector<double> before = parameterVector(mono.camera);
      const std::vector<double> after = parameterVector(joint);
      for (size_t k = 0; k < before.size(); ++k) {
        const double sigma = mono.std_deviations[k];
        if (sigma <= 0) continue;
        const double moved = (after[k] - before[k]) / sigma;
        if (std::abs(moved) > 3.0) {
          result.explanation.push_back(std::string(camera_index == 0 ? "left " : "right ") +
                                       kIntrinsicParameterNames[k] + " moved from " + fixed(before[k], 4) + " to " +
                                       fixed(after[k], 4) + " (" + fixed(moved, 1) +
                                       " sigma of the mono estimate): the mono views do not pin it down; add views "
                                       "that tilt the board and fill the image corners");
        }
      }
    }
  }
  return result;
}

std::string stereoReportJson(const StereoCalibration& c) {
  nlohmann::json j;
  j["kind"] = "stereo";
  j["board"] = c.board.toString();
  j["rms_px"] = c.rms_px;
  j["mono_rms_px"] = c.mono_rms_px;
  j["average_epipolar_error_px"] = c.average_epipolar_error_px;
  j["average_epipolar_error_definition"] = "per point |d_left| + |d_right| (OpenCV stereo_calib sample)";
  j["baseline_mm"] = c.rig.baseline();
  const Eigen::Vector3d t = c.rig.right_from_left.translation();
  j["T_mm"] = {t.x(), t.y(), t.z()};
  j["left"] = cameraJson(c.rig.left);
  j["right"] = cameraJson(c.rig.right);
  j["left_mono"] = intrinsicsJson(c.left_mono);
  j["right_mono"] = intrinsicsJson(c.right_mono);
  j["pairs"] = nlohmann::json::array();
  for (const auto& p : c.pairs) {
    j["pairs"].push_back({{"name", p.name},
                          {"left_rms_px", p.left_rms_px},
                          {"right_rms_px", p.right_rms_px},
                          {"epipolar_px", p.epipolar_px},
                          {"relative_pose_rotation_deg", p.relative_rotation_deg},
                          {"relative_pose_translation_mm", p.relative_translation_mm}});
  }
  j["skipped_pairs"] = c.skipped_pairs;
  j["explanation"] = c.explanation;
  j["verdict"] = verdictForRms(std::max(c.rms_px, c.average_epipolar_error_px));
  return j.dump(2) + "\n";
}

std::string stereoReportText(const StereoCalibration& c) {
  std::ostringstream out;
  out << "Stereo calibration (" << c.board.toString() << "): " << c.pairs.size() << " pairs\n";
  out << "  stereo RMS " << fixed(c.rms_px) << " px, mono RMS " << fixed(c.mono_rms_px)
      << " px, average epipolar error " << fixed(c.average_epipolar_error_px) << " px (|d_left| + |d_right|)\n";
  const Eigen::Vector3d t = c.rig.right_from_left.translation();
  out << "  baseline " << fixed(c.rig.baseline(), 3) << " mm, T = (" << fixed(t.x(), 3) << ", " << fixed(t.y(), 3)
      << ", " << fixed(t.z(), 3) << ") mm\n";
  out << "  verdict: " << verdictForRms(std::max(c.rms_px, c.average_epipolar_error_px)) << "\n";
  for (const auto& line : c.explanation) out << "  " << line << "\n";
  out << "  per pair (left / right RMS, epipolar, own relative pose vs rig):\n";
  for (const auto& p : c.pairs) {
    out << "    " << p.name << "  " << fixed(p.left_rms_px) << " / " << fixed(p.right_rms_px) << " px  "
        << fixed(p.epipolar_px) << " px  " << fixed(p.relative_rotation_deg, 3) << " deg "
        << fixed(p.relative_translation_mm, 3) << " mm\n";
  }
  if (!c.skipped_pairs.empty()) {
    out << "  skipped:\n";
    for (const auto& s : c.skipped_pairs) out << "    " << s << "\n";
  }
  appendIntrinsicsText(out, c.left_mono, "Left camera alone");
  appendIntrinsicsText(out, c.right_mono, "Right camera alone");
  return out.str();
}

Status writeStereoCalibration(const std::filesystem::path& dir, const StereoCalibration& calibration) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) return Status::error(dir.string() + ": cannot create the folder: " + error.message());
  if (Status status = writeStereoRig(dir, calibration.rig); !status) return status;
  IntrinsicsCalibration left = calibration.left_mono;
  left.camera = calibration.rig.left;
  IntrinsicsCalibration right = calibration.right_mono;
  right.camera = calibration.rig.right;
  // The stereo solution's errors, so each file's numbers belong to its camera matrix.
  double left_sum = 0.0, right_sum = 0.0;
  for (size_t i = 0; i < calibration.pairs.size(); ++i) {
    left.per_view_rms_px[i] = calibration.pairs[i].left_rms_px;
    right.per_view_rms_px[i] = calibration.pairs[i].right_rms_px;
    left_sum += left.per_view_rms_px[i] * left.per_view_rms_px[i];
    right_sum += right.per_view_rms_px[i] * right.per_view_rms_px[i];
  }
  if (!calibration.pairs.empty()) {
    left.rms_px = std::sqrt(left_sum / static_cast<double>(calibration.pairs.size()));
    right.rms_px = std::sqrt(right_sum / static_cast<double>(calibration.pairs.size()));
  }
  if (Status status = writeOpenCvCameraFile(dir / "left.yml", left); !status) return status;
  if (Status status = writeOpenCvCameraFile(dir / "right.yml", right); !status) return status;
  if (Status status = writeTextFileAtomically(dir / "report.json", stereoReportJson(calibration)); !status)
    return status;
  return writeTextFileAtomically(dir / "report.txt", stereoReportText(calibration));
}

}  // namespace seampilot
