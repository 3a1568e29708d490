#include "seampilot/core/yaml_io.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <opencv2/core/eigen.hpp>
#include <set>
#include <string_view>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/yaml_text_check.h"

namespace seampilot {
namespace {

// cv::Exception's text without OpenCV's source location. Parse errors carry
// "FILE(LINE): what" in `func` (OpenCV passes its arguments that way round).
std::string describeCvException(const cv::Exception& e) {
  if (e.code == cv::Error::StsParseError) {
    const std::string& text = e.func;
    const size_t open = text.rfind('(', text.find("): "));
    const size_t close = text.find("): ");
    if (open != std::string::npos && close != std::string::npos && open < close) {
      return "line " + text.substr(open + 1, close - open - 1) + ": " + text.substr(close + 3);
    }
    return text;
  }
  return e.err.empty() ? std::string(e.what()) : e.err;
}

std::string nodeText(const cv::FileNode& node) {
  if (node.isString()) {
    std::string quoted(1, '"');  // built by appending: GCC 12 warns (-Wrestrict) on "\"" + string
    quoted.append(static_cast<std::string>(node)).push_back('"');
    return quoted;
  }
  if (node.isInt()) return std::to_string(static_cast<int>(node));
  if (node.isReal()) return formatNumber(static_cast<double>(node));
  if (node.isMap()) return "a map";
  if (node.isSeq()) return "a list of " + std::to_string(node.size());
  return "nothing";
}

std::string shapeText(int rows, int cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

}  // namespace

std::string yamlKeyError(const std::filesystem::path& file, const std::string& key, const std::string& what,
                         const std::string& got) {
  std::string message = file.string() + ": key '" + key + "': " + what;
  if (!got.empty()) message += " (got " + got + ")";
  return message;
}

std::string formatNumber(double value) {
  if (std::isnan(value)) return "nan";  // printf may say "-nan"
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

std::string yamlTextProblem(std::string_view text) {
  // SeamPilot files are single documents of plain text, the way cv::FileStorage writes them:
  // a '%YAML' directive, '---' alone, then keys. OpenCV 4.6's YAML parser never returns
  // (100% CPU, fuzz findings in tests/fuzz/regressions/*/opencv_yaml_hang*) on control
  // bytes, on '---' or '...' followed by text on the same line, on directives after the
  // document has begun and on lines indented less than the first key. None of those occur
  // in a valid SeamPilot file, so they are refused here, naming the line, before OpenCV
  // parses anything.
  std::size_t root_indent = std::string::npos;
  int root_line = 0, line_number = 0;
  bool document_started = false, document_ended = false;
  for (std::size_t begin = 0; begin < text.size();) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(begin, end - begin);
    begin = end + 1;
    ++line_number;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const auto byte = static_cast<unsigned char>(line[i]);
      if ((byte < 0x20 && byte != '\t' && byte != '\r') || byte == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", byte);
        return detail::concat("line ", line_number, " holds the control byte ", hex, " (a YAML file is text)");
      }
      if (byte >= 0x80) {  // UTF-8: a lead byte and its continuation bytes
        const int length = byte >= 0xf0 && byte < 0xf5 ? 4 : byte >= 0xe0 ? 3 : byte >= 0xc2 && byte < 0xe0 ? 2 : 0;
        bool valid = length > 0 && i + length <= line.size();
        for (int k = 1; valid && k < length; ++k) valid = (static_cast<unsigned char>(line[i + k]) & 0xc0) == 0x80;
        if (!valid) return detail::concat("line ", line_number, " is not UTF-8 text");
        i += length - 1;
      }
    }
    const std::size_t indent = line.find_first_not_of(" \t\r");
    if (indent == std::string_view::npos || line[indent] == '#') continue;
    const std::string_view marker = line.substr(indent, 3);
    // Indented, a marker is text to YAML but not to OpenCV: '  ...- { op: median }' in a
    // flow-mapping list hangs it (pipeline fuzz finding).
    if (indent > 0 && (marker == "---" || marker == "...")) {
      return detail::concat("line ", line_number, ": '", marker, "' may only start a line, at its first column");
    }
    if (indent == 0 && (marker == "---" || marker == "...")) {
      const std::size_t rest = line.find_first_not_of(" \t\r", 3);
      if (rest != std::string_view::npos && line[rest] != '#') {
        return detail::concat("line ", line_number, ": '", marker, "' must stand alone on its line");
      }
      if (marker == "---") {
        if (document_started) return detail::concat("line ", line_number, ": a second YAML document ('---')");
        document_started = true;
      } else {
        document_ended = true;
      }
      continue;
    }
    if (document_ended) return detail::concat("line ", line_number, ": text after the end of the document ('...')");
    if (line[indent] == '%') {
      if (document_started || root_indent != std::string::npos || indent != 0) {
        return detail::concat("line ", line_number, ": a '%' directive inside the document");
      }
      continue;
    }
    document_started = true;
    if (root_indent == std::string::npos) {
      root_indent = indent;
      root_line = line_number;
    } else if (indent < root_indent) {
      return detail::concat("line ", line_number, " is indented less than the first key (line ", root_line, ")");
    }
  }
  return {};
}

Result<YamlReader> YamlReader::open(const std::filesystem::path& file) {
  std::error_code error;
  if (!std::filesystem::exists(file, error)) return Status::error(file.string() + ": file does not exist");
  if (!std::filesystem::is_regular_file(file, error)) return Status::error(file.string() + ": not a regular file");
  if (std::filesystem::file_size(file, error) == 0 && !error) return Status::error(file.string() + ": file is empty");
  {
    std::ifstream in(file, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (const std::string problem = yamlTextProblem(text); !problem.empty())
      return Status::error(file.string() + ": not a readable YAML file: " + problem);
  }
  auto storage = std::make_shared<cv::FileStorage>();
  try {
    if (!storage->open(file.string(), cv::FileStorage::READ) || !storage->isOpened()) {
      return Status::error(file.string() + ": cannot open for reading");
    }
  } catch (const cv::Exception& e) {
    return Status::error(file.string() + ": not a readable YAML file: " + describeCvException(e));
  } catch (const std::exception& e) {
    // OpenCV's parser also lets std::length_error out of some corrupt files (fuzz finding).
    return Status::error(file.string() + ": not a readable YAML file (" + e.what() + ")");
  }
  const cv::FileNode root = storage->root();
  if (!root.isMap())
    return Status::error(file.string() + ": not a YAML map of keys (top level is " + nodeText(root) + ")");
  std::set<std::string> seen;
  for (const cv::FileNode& child : root) {
    if (!seen.insert(child.name()).second) {
      return Status::error(yamlKeyError(file, child.name(), "appears more than once"));
    }
  }
  return YamlReader(file, std::move(storage));
}

bool YamlReader::has(const std::string& key) const {
  return !node(key).empty();
}

std::vector<std::string> YamlReader::keys() const {
  return storage_->root().keys();
}

cv::FileNode YamlReader::node(const std::string& key) const {
  return storage_->root()[key];
}

Status YamlReader::error(const std::string& key, const std::string& what, const std::string& got) const {
  return Status::error(yamlKeyError(file_, key, what, got));
}

Result<std::optional<double>> YamlReader::readOptionalDouble(const std::string& key) const {
  const cv::FileNode value = node(key);
  if (value.empty()) return std::optional<double>();
  if (!value.isInt() && !value.isReal()) return error(key, "must be a number", nodeText(value));
  const double number = static_cast<double>(value);
  if (!std::isfinite(number)) return error(key, "must be finite", formatNumber(number));
  return std::optional<double>(number);
}

Result<double> YamlReader::readDouble(const std::string& key) const {
  auto value = readOptionalDouble(key);
  if (!value) return value.status();
  if (!value->has_value()) return error(key, "missing");
  return **value;
}

Result<std::optional<int>> YamlReader::readOptionalInt(const std::string& key) const {
  const cv::FileNode value = node(key);
  if (value.empty()) return std::optional<int>();
  if (value.isInt()) return std::optional<int>(static_cast<int>(value));
  if (!value.isReal()) return error(key, "must be an integer", nodeText(value));
  const double number = static_cast<double>(value);
  if (!std::isfinite(number) || number != std::floor(number)) {
    return error(key, "must be an integer", formatNumber(number));
  }
  if (number < std::numeric_limits<int>::min() || number > std::numeric_limits<int>::max()) {
    return error(key, "is out of the integer range", formatNumber(number));
  }
  return std::optional<int>(static_cast<int>(number));
}

Result<int> YamlReader::readInt(const std::string& key) const {
  auto value = readOptionalInt(key);
  if (!value) return value.status();
  if (!value->has_value()) return error(key, "missing");
  return **value;
}

Result<std::optional<std::string>> YamlReader::readOptionalString(const std::string& key) const {
  const cv::FileNode value = node(key);
  if (value.empty()) return std::optional<std::string>();
  if (!value.isString()) return error(key, "must be a string", nodeText(value));
  return std::optional<std::string>(static_cast<std::string>(value));
}

Result<std::string> YamlReader::readString(const std::string& key) const {
  auto value = readOptionalString(key);
  if (!value) return value.status();
  if (!value->has_value()) return error(key, "missing");
  return **value;
}

// Any one-channel !!opencv-matrix as CV_64F, finite. Checks what cv::read would assert on
// first, so the message can say what is wrong.
Result<cv::Mat> YamlReader::readAnyMatrix(const std::string& key) const {
  const cv::FileNode value = node(key);
  if (value.empty()) return error(key, "missing");
  const char* kNotMatrix = "must be an !!opencv-matrix with rows, cols, dt and data";
  if (!value.isMap()) return error(key, kNotMatrix, nodeText(value));
  const cv::FileNode rows = value["rows"], cols = value["cols"], dt = value["dt"], data = value["data"];
  if (!rows.isInt() || !cols.isInt() || !dt.isString() || !data.isSeq()) return error(key, kNotMatrix);
  const int row_count = static_cast<int>(rows), col_count = static_cast<int>(cols);
  if (row_count <= 0 || col_count <= 0) return error(key, "must not be empty", shapeText(row_count, col_count));
  // dt is "[channels]type", e.g. "d" or "3d".
  const std::string type = static_cast<std::string>(dt);
  size_t digits = 0;
  while (digits < type.size() && std::isdigit(static_cast<unsigned char>(type[digits]))) ++digits;
  if (digits == type.size()) return error(key, "dt must name an element type (d, f, i, ...)", "dt: " + type);
  if (digits > 0 && type.substr(0, digits) != "1") return error(key, "must have one channel (dt: d)", "dt: " + type);
  const size_t expected = static_cast<size_t>(row_count) * static_cast<size_t>(col_count);
  if (data.size() != expected) {
    return error(key, "data must hold rows x cols = " + std::to_string(expected) + " values",
                 std::to_string(data.size()) + " values");
  }
  for (const cv::FileNode& element : data) {
    if (!element.isInt() && !element.isReal()) return error(key, "data must be numbers", nodeText(element));
  }
  cv::Mat matrix;
  try {
    value >> matrix;
    if (matrix.channels() != 1) return error(key, "must have one channel (dt: d)", "dt: " + type);
    matrix.convertTo(matrix, CV_64F);
  } catch (const cv::Exception& e) {
    return error(key, "is not a readable matrix: " + describeCvException(e));
  }
  for (int r = 0; r < matrix.rows; ++r) {
    for (int c = 0; c < matrix.cols; ++c) {
      const double element = matrix.at<double>(r, c);
      if (!std::isfinite(element)) {
        return error(key, "value (" + std::to_string(r) + ", " + std::to_string(c) + ") must be finite",
                     formatNumber(element));
      }
    }
  }
  return matrix;
}

Result<std::optional<cv::Mat>> YamlReader::readOptionalMatrix(const std::string& key, int rows, int cols) const {
  if (!has(key)) return std::optional<cv::Mat>();
  auto matrix = readAnyMatrix(key);
  if (!matrix) return matrix.status();
  if (matrix->rows != rows || matrix->cols != cols) {
    return error(key, "must be a " + shapeText(rows, cols) + " matrix", shapeText(matrix->rows, matrix->cols));
  }
  return std::optional<cv::Mat>(std::move(matrix).value());
}

Result<cv::Mat> YamlReader::readMatrix(const std::string& key, int rows, int cols) const {
  if (!has(key)) return error(key, "missing");
  auto matrix = readOptionalMatrix(key, rows, cols);
  if (!matrix) return matrix.status();
  return std::move(matrix).value().value();
}

Result<std::optional<cv::Mat>> YamlReader::readOptionalVector(const std::string& key,
                                                              const std::vector<int>& lengths) const {
  if (!has(key)) return std::optional<cv::Mat>();
  auto matrix = readAnyMatrix(key);
  if (!matrix) return matrix.status();
  const int length = static_cast<int>(matrix->total());
  bool allowed = false;
  std::string choices;
  for (int candidate : lengths) {
    allowed = allowed || candidate == length;
    choices += (choices.empty() ? "" : ", ") + std::to_string(candidate);
  }
  if ((matrix->rows != 1 && matrix->cols != 1) || !allowed) {
    return error(key, "must be a 1xN or Nx1 vector with N in {" + choices + "}", shapeText(matrix->rows, matrix->cols));
  }
  return std::optional<cv::Mat>(matrix->reshape(1, 1).clone());
}

Result<cv::Mat> YamlReader::readVector(const std::string& key, const std::vector<int>& lengths) const {
  if (!has(key)) return error(key, "missing");
  auto vector = readOptionalVector(key, lengths);
  if (!vector) return vector.status();
  return std::move(vector).value().value();
}

Status checkRotation(const std::filesystem::path& file, const std::string& key, const Eigen::Matrix3d& rotation,
                     double tolerance) {
  if (!rotation.allFinite()) return Status::error(yamlKeyError(file, key, "rotation must be finite"));
  const double orthogonality = (rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double determinant = rotation.determinant();
  if (orthogonality > tolerance || std::abs(determinant - 1.0) > tolerance) {
    return Status::error(
        yamlKeyError(file, key, "is not a rotation (orthonormal with det +1 within " + formatNumber(tolerance) + ")",
                     "max |R^T R - I| = " + formatNumber(orthogonality) + ", det = " + formatNumber(determinant)));
  }
  return Status::ok();
}

Status checkRigidTransform(const std::filesystem::path& file, const std::string& key, const Eigen::Matrix4d& matrix,
                           double tolerance) {
  if (!matrix.allFinite()) return Status::error(yamlKeyError(file, key, "values must be finite"));
  const Eigen::RowVector4d last_row = matrix.row(3);
  if ((last_row - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-12) {
    return Status::error(yamlKeyError(file, key, "last row must be 0 0 0 1",
                                      formatNumber(last_row[0]) + " " + formatNumber(last_row[1]) + " " +
                                          formatNumber(last_row[2]) + " " + formatNumber(last_row[3])));
  }
  return checkRotation(file, key, matrix.topLeftCorner<3, 3>(), tolerance);
}

Result<Eigen::Matrix3d> YamlReader::readRotation(const std::string& key, double tolerance) const {
  auto matrix = readMatrix(key, 3, 3);
  if (!matrix) return matrix.status();
  Eigen::Matrix3d rotation;
  cv::cv2eigen(*matrix, rotation);
  if (Status status = checkRotation(file_, key, rotation, tolerance); !status) return status;
  if (!isRotation(rotation, 1e-12)) rotation = nearestRotation(rotation);
  return rotation;
}

Result<Isometry3> YamlReader::readRigidTransform(const std::string& key, double tolerance) const {
  auto matrix = readMatrix(key, 4, 4);
  if (!matrix) return matrix.status();
  Eigen::Matrix4d transform;
  cv::cv2eigen(*matrix, transform);
  if (Status status = checkRigidTransform(file_, key, transform, tolerance); !status) return status;
  Eigen::Matrix3d rotation = transform.topLeftCorner<3, 3>();
  if (!isRotation(rotation, 1e-12)) rotation = nearestRotation(rotation);
  Isometry3 result = Isometry3::Identity();
  result.linear() = rotation;
  result.translation() = transform.topRightCorner<3, 1>();
  return result;
}

Status writeYamlFile(const std::filesystem::path& target, const std::function<Status(cv::FileStorage&)>& write) {
  // Into memory first: cv::FileStorage ignores write errors, so writing the file itself would
  // rename a truncated file over the old one on a full disk. writeTextFileAtomically checks.
  std::string text;
  try {
    cv::FileStorage storage(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!storage.isOpened()) return Status::error(target.string() + ": cannot start the YAML text");
    if (Status status = write(storage); !status) return status;
    text = storage.releaseAndGetString();
  } catch (const cv::Exception& e) {
    return Status::error(target.string() + ": cannot write: " + describeCvException(e));
  }
  return writeTextFileAtomically(target, text);
}

cv::Mat toCvMat(const Eigen::MatrixXd& matrix) {
  cv::Mat result;
  cv::eigen2cv(matrix, result);
  return result;
}

}  // namespace seampilot
