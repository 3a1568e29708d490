// Reading and writing SeamPilot's cv::FileStorage YAML files (docs/file-formats.md), shared
// by every loader so that problems read the same everywhere:
//   "FILE: key 'K': what is wrong (got V)"
// Nothing here lets a cv::Exception escape: FileStorage throws on parse errors and on bad
// matrices, and each of those becomes a Status naming the file and the key.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "seampilot/core/error.h"
#include "seampilot/core/transform.h"

namespace seampilot {

// Rotations read from files may carry 6 significant digits (|R^T R - I| ~ 1e-6); 1e-4 accepts
// those and still rejects a matrix that is not a rotation at all.
inline constexpr double kFileRotationTolerance = 1e-4;

// "FILE: key 'K': what", plus " (got V)" when `got` is not empty.
std::string yamlKeyError(const std::filesystem::path& file, const std::string& key, const std::string& what,
                         const std::string& got = {});
// A number as the "got" part of a message: enough digits to see what the file holds.
std::string formatNumber(double value);

// An opened YAML file. Keys are top-level; unknown keys are ignored (as OpenCV's readers do).
class YamlReader {
 public:
  // Errors (never exceptions) when the file does not exist, is not a regular file, is empty,
  // does not parse, has no top-level map of keys, or names a key twice.
  static Result<YamlReader> open(const std::filesystem::path& file);

  [[nodiscard]] const std::filesystem::path& file() const { return file_; }
  [[nodiscard]] bool has(const std::string& key) const;
  [[nodiscard]] std::vector<std::string> keys() const;
  // Raw access for structures the helpers below do not cover; empty node when absent.
  [[nodiscard]] cv::FileNode node(const std::string& key) const;

  // An error in the common format for this file and key.
  [[nodiscard]] Status error(const std::string& key, const std::string& what, const std::string& got = {}) const;

  // Required keys: an error when absent. Optional keys: std::nullopt when absent, and the same
  // errors as the required ones when present but wrong. Doubles must be finite (YAML .nan /
  // .inf are rejected); ints must be integral (640 or 640.) and fit an int.
  [[nodiscard]] Result<double> readDouble(const std::string& key) const;
  [[nodiscard]] Result<std::optional<double>> readOptionalDouble(const std::string& key) const;
  [[nodiscard]] Result<int> readInt(const std::string& key) const;
  [[nodiscard]] Result<std::optional<int>> readOptionalInt(const std::string& key) const;
  [[nodiscard]] Result<std::string> readString(const std::string& key) const;
  [[nodiscard]] Result<std::optional<std::string>> readOptionalString(const std::string& key) const;

  // An !!opencv-matrix of exactly rows x cols, one channel, any depth; returned as CV_64F with
  // every value finite.
  [[nodiscard]] Result<cv::Mat> readMatrix(const std::string& key, int rows, int cols) const;
  [[nodiscard]] Result<std::optional<cv::Mat>> readOptionalMatrix(const std::string& key, int rows, int cols) const;
  // A vector stored as 1xN or Nx1 (OpenCV writes either), N one of `lengths`; returned as 1xN.
  [[nodiscard]] Result<cv::Mat> readVector(const std::string& key, const std::vector<int>& lengths) const;
  [[nodiscard]] Result<std::optional<cv::Mat>> readOptionalVector(const std::string& key,
                                                                  const std::vector<int>& lengths) const;

  // A 3x3 rotation: orthonormal with det +1 within `tolerance`, then projected onto the
  // nearest rotation. A matrix already orthonormal to 1e-12 is returned unchanged, so
  // full-precision files round-trip bit for bit.
  [[nodiscard]] Result<Eigen::Matrix3d> readRotation(const std::string& key,
                                                     double tolerance = kFileRotationTolerance) const;
  // A 4x4 rigid transform (mm): rotation block as readRotation(), last row 0 0 0 1.
  [[nodiscard]] Result<Isometry3> readRigidTransform(const std::string& key,
                                                     double tolerance = kFileRotationTolerance) const;

 private:
  YamlReader(std::filesystem::path file, std::shared_ptr<cv::FileStorage> storage)
      : file_(std::move(file)), storage_(std::move(storage)) {}
  [[nodiscard]] Result<cv::Mat> readAnyMatrix(const std::string& key) const;

  std::filesystem::path file_;
  std::shared_ptr<cv::FileStorage> storage_;  // shared: cv::FileStorage is not copyable
};

// Checks on values that were read, in the common message format (used by the readers above
// and by loaders that assemble matrices themselves).
Status checkRotation(const std::filesystem::path& file, const std::string& key, const Eigen::Matrix3d& rotation,
                     double tolerance = kFileRotationTolerance);
Status checkRigidTransform(const std::filesystem::path& file, const std::string& key, const Eigen::Matrix4d& matrix,
                           double tolerance = kFileRotationTolerance);

// Writes `target` as YAML through writeFileAtomically (a failure leaves the previous file
// intact): `write` fills the storage; cv::Exception is caught and reported naming `target`.
Status writeYamlFile(const std::filesystem::path& target, const std::function<Status(cv::FileStorage&)>& write);

// Eigen <-> cv::Mat for writing (CV_64F, same shape).
cv::Mat toCvMat(const Eigen::MatrixXd& matrix);

}  // namespace seampilot
