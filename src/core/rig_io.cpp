#include "seampilot/core/rig_io.h"

#include <array>
#include <cmath>
#include <opencv2/core/eigen.hpp>
#include <string>
#include <utility>
#include <vector>

#include "seampilot/core/yaml_io.h"

namespace seampilot {
namespace {

constexpr const char* kIntrinsicsName = "intrinsics.yml";
constexpr const char* kExtrinsicsName = "extrinsics.yml";
constexpr const char* kNothingWritten = "; nothing written";
// Agreement required between F_T_C and the convenience keys written next to it.
constexpr double kHandEyeAgreementRad = 1e-6;
constexpr double kHandEyeAgreementMm = 1e-6;

// validate() messages read "NAME = VALUE: rule"; turn them into "FILE: key 'NAME': rule (got VALUE)".
std::string keyErrorFromValidate(const std::filesystem::path& file, const std::string& message) {
  const size_t equals = message.find(" = ");
  const size_t colon = equals == std::string::npos ? std::string::npos : message.find(": ", equals + 3);
  if (colon == std::string::npos) return file.string() + ": " + message;
  return yamlKeyError(file, message.substr(0, equals), message.substr(colon + 2),
                      message.substr(equals + 3, colon - equals - 3));
}

// ---- PSVS ----

constexpr std::array<const char*, 8> kPsvsDoubleKeys = {"a_u", "a_v", "u_l0", "u_r0", "v_0", "b", "l", "m"};

std::array<double*, 8> psvsDoubles(PsvsParameters& rig) {
  return {&rig.a_u, &rig.a_v, &rig.u_l0, &rig.u_r0, &rig.v_0, &rig.b, &rig.l, &rig.m};
}

// ---- Stereo ----

bool hasNoImageSize(const StereoRig& rig) {
  return rig.left.width == 0 && rig.left.height == 0 && rig.right.width == 0 && rig.right.height == 0;
}

// StereoRig::validate() insists on image sizes; a rig read from stereo_calib's files has none
// yet, so everything else is validated with a placeholder size.
Status validateExceptMissingSize(const StereoRig& rig) {
  if (!hasNoImageSize(rig)) return rig.validate();
  StereoRig sized = rig;
  sized.left.width = sized.left.height = sized.right.width = sized.right.height = 1;
  return sized.validate();
}

Result<PinholeCamera> readCamera(const YamlReader& yaml, const std::string& matrix_key,
                                 const std::string& distortion_key, cv::Size image_size) {
  auto matrix = yaml.readMatrix(matrix_key, 3, 3);
  if (!matrix) return matrix.status();
  const cv::Mat& k = *matrix;
  if (k.at<double>(0, 0) <= 0)
    return yaml.error(matrix_key, "fx = K(0,0) must be > 0", formatNumber(k.at<double>(0, 0)));
  if (k.at<double>(1, 1) <= 0)
    return yaml.error(matrix_key, "fy = K(1,1) must be > 0", formatNumber(k.at<double>(1, 1)));
  // The same tolerances as PinholeCamera::fromOpenCv, which would otherwise throw.
  if (!(std::abs(k.at<double>(1, 0)) < 1e-12 && std::abs(k.at<double>(2, 0)) < 1e-12 &&
        std::abs(k.at<double>(2, 1)) < 1e-12 && std::abs(k.at<double>(2, 2) - 1.0) < 1e-9)) {
    return yaml.error(matrix_key, "must be upper triangular with K(2,2) = 1",
                      "K(1,0) K(2,0) K(2,1) K(2,2) = " + formatNumber(k.at<double>(1, 0)) + " " +
                          formatNumber(k.at<double>(2, 0)) + " " + formatNumber(k.at<double>(2, 1)) + " " +
                          formatNumber(k.at<double>(2, 2)));
  }
  // OpenCV's distortion vector lengths: 4, 5, 8 (rational), 12 (thin prism), 14 (tilted).
  auto distortion = yaml.readVector(distortion_key, {4, 5, 8, 12, 14});
  if (!distortion) return distortion.status();
  for (int i = 8; i < distortion->cols; ++i) {
    if (distortion->at<double>(0, i) != 0.0) {
      return yaml.error(distortion_key,
                        "thin-prism and tilt coefficients (index 8 and up) are not modelled and must be 0",
                        formatNumber(distortion->at<double>(0, i)) + " at index " + std::to_string(i));
    }
  }
  return PinholeCamera::fromOpenCv(k, *distortion, image_size);
}

Result<cv::Size> readImageSize(const YamlReader& yaml) {
  auto width = yaml.readOptionalInt("image_width");
  if (!width) return width.status();
  auto height = yaml.readOptionalInt("image_height");
  if (!height) return height.status();
  if (!width->has_value() && !height->has_value()) return cv::Size(0, 0);
  if (!width->has_value()) return yaml.error("image_width", "missing (image_width and image_height come together)");
  if (!height->has_value()) return yaml.error("image_height", "missing (image_width and image_height come together)");
  if (**width <= 0) return yaml.error("image_width", "must be > 0", std::to_string(**width));
  if (**height <= 0) return yaml.error("image_height", "must be > 0", std::to_string(**height));
  return cv::Size(**width, **height);
}

constexpr std::array<const char*, 5> kRectificationKeys = {"R1", "R2", "P1", "P2", "Q"};
const std::array<cv::Size, 5> kRectificationShapes = {cv::Size(3, 3), cv::Size(3, 3), cv::Size(4, 3), cv::Size(4, 3),
                                                      cv::Size(4, 4)};  // (cols, rows)

std::array<cv::Mat*, 5> rectificationMatrices(StereoRectification& rectification) {
  return {&rectification.R1, &rectification.R2, &rectification.P1, &rectification.P2, &rectification.Q};
}

// R1 R2 P1 P2 Q come as a set (stereoRectify's outputs); none of them is fine too.
Result<std::optional<StereoRectification>> readRectification(const YamlReader& yaml) {
  std::string present;
  for (const char* key : kRectificationKeys) {
    if (yaml.has(key)) present += std::string(present.empty() ? "" : " ") + key;
  }
  if (present.empty()) return std::optional<StereoRectification>();
  StereoRectification rectification;
  const auto matrices = rectificationMatrices(rectification);
  for (size_t i = 0; i < kRectificationKeys.size(); ++i) {
    const char* key = kRectificationKeys[i];
    if (!yaml.has(key)) {
      return yaml.error(key, "missing (R1 R2 P1 P2 Q come together)", "only " + present);
    }
    auto matrix = yaml.readMatrix(key, kRectificationShapes[i].height, kRectificationShapes[i].width);
    if (!matrix) return matrix.status();
    *matrices[i] = std::move(matrix).value();
  }
  for (const auto& [key, matrix] : {std::pair{"R1", &rectification.R1}, std::pair{"R2", &rectification.R2}}) {
    Eigen::Matrix3d rotation;
    cv::cv2eigen(*matrix, rotation);
    if (Status status = checkRotation(yaml.file(), key, rotation); !status) return status;
  }
  return std::optional<StereoRectification>(std::move(rectification));
}

Status checkRectificationForWriting(const std::filesystem::path& file, const StereoRectification& rectification) {
  StereoRectification copy = rectification;
  const auto matrices = rectificationMatrices(copy);
  for (size_t i = 0; i < kRectificationKeys.size(); ++i) {
    const cv::Mat& matrix = *matrices[i];
    if (matrix.size() != kRectificationShapes[i] || matrix.channels() != 1) {
      return Status::error(yamlKeyError(file, kRectificationKeys[i],
                                        "must be a " + std::to_string(kRectificationShapes[i].height) + "x" +
                                            std::to_string(kRectificationShapes[i].width) + " one-channel matrix",
                                        std::to_string(matrix.rows) + "x" + std::to_string(matrix.cols)) +
                           kNothingWritten);
    }
    cv::Mat as_double;
    matrix.convertTo(as_double, CV_64F);
    if (!cv::checkRange(as_double)) {
      return Status::error(yamlKeyError(file, kRectificationKeys[i], "values must be finite") + kNothingWritten);
    }
  }
  return Status::ok();
}

// ---- Rigid transforms ----

Status checkTransformForWriting(const std::filesystem::path& file, const std::string& key, const Isometry3& transform) {
  // Stricter than the reader's tolerance: what SeamPilot writes is a rotation to 1e-6.
  if (Status status = checkRigidTransform(file, key, transform.matrix(), 1e-6); !status) {
    return Status::error(status.message() + kNothingWritten);
  }
  return Status::ok();
}

Result<Isometry3> readTransformFile(const std::filesystem::path& file, const std::string& key) {
  auto yaml = YamlReader::open(file);
  if (!yaml) return yaml.status();
  return yaml->readRigidTransform(key);
}

}  // namespace

// ---- PSVS ----

Status writePsvsRig(const std::filesystem::path& file, const PsvsParameters& rig) {
  if (Status status = rig.validate(); !status) {
    return Status::error(keyErrorFromValidate(file, status.message()) + kNothingWritten);
  }
  PsvsParameters copy = rig;
  const auto values = psvsDoubles(copy);
  return writeYamlFile(file, [&](cv::FileStorage& storage) {
    storage.writeComment("SeamPilot PSVS parameters (seed 000 eqs. 7-9): a_u a_v u_l0 u_r0 v_0 in px, b l m in mm");
    storage << "image_width" << rig.image_width << "image_height" << rig.image_height;
    for (size_t i = 0; i < kPsvsDoubleKeys.size(); ++i) storage << kPsvsDoubleKeys[i] << *values[i];
    return Status::ok();
  });
}

Result<PsvsParameters> readPsvsRig(const std::filesystem::path& file) {
  auto yaml = YamlReader::open(file);
  if (!yaml) return yaml.status();
  PsvsParameters rig;
  auto width = yaml->readInt("image_width");
  if (!width) return width.status();
  auto height = yaml->readInt("image_height");
  if (!height) return height.status();
  rig.image_width = *width;
  rig.image_height = *height;
  const auto values = psvsDoubles(rig);
  for (size_t i = 0; i < kPsvsDoubleKeys.size(); ++i) {
    auto value = yaml->readDouble(kPsvsDoubleKeys[i]);
    if (!value) return value.status();
    *values[i] = *value;
  }
  if (Status status = rig.validate(); !status) return Status::error(keyErrorFromValidate(file, status.message()));
  return rig;
}

// ---- Stereo ----

Status writeStereoRig(const std::filesystem::path& dir, const StereoRig& rig) {
  const std::filesystem::path intrinsics = dir / kIntrinsicsName;
  const std::filesystem::path extrinsics = dir / kExtrinsicsName;
  if (Status status = validateExceptMissingSize(rig); !status) {
    return Status::error(dir.string() + ": " + status.message() + kNothingWritten);
  }
  if (rig.rectification) {
    if (Status status = checkRectificationForWriting(extrinsics, *rig.rectification); !status) return status;
  }
  const bool write_size = !hasNoImageSize(rig);
  // extrinsics.yml is replaced from inside the intrinsics write, so an extrinsics failure
  // also discards the new intrinsics and both old files stay.
  return writeYamlFile(intrinsics, [&](cv::FileStorage& storage) {
    storage.writeComment("SeamPilot stereo rig, OpenCV stereo_calib layout: M1 D1 left, M2 D2 right (px)");
    storage << "M1" << rig.left.cameraMatrixCv() << "D1" << rig.left.distortionCv();
    storage << "M2" << rig.right.cameraMatrixCv() << "D2" << rig.right.distortionCv();
    if (write_size) storage << "image_width" << rig.left.width << "image_height" << rig.left.height;
    return writeYamlFile(extrinsics, [&](cv::FileStorage& extrinsic_storage) {
      extrinsic_storage.writeComment("SeamPilot stereo rig: x_right = R x_left + T, T in mm");
      extrinsic_storage << "R" << toCvMat(rig.right_from_left.linear()) << "T"
                        << toCvMat(rig.right_from_left.translation());
      if (rig.rectification) {
        StereoRectification rectification = *rig.rectification;
        const auto matrices = rectificationMatrices(rectification);
        for (size_t i = 0; i < kRectificationKeys.size(); ++i) {
          cv::Mat as_double;
          matrices[i]->convertTo(as_double, CV_64F);
          extrinsic_storage << kRectificationKeys[i] << as_double;
        }
      }
      return Status::ok();
    });
  });
}

Result<StereoRig> readStereoRig(const std::filesystem::path& dir) {
  std::error_code error;
  if (!std::filesystem::is_directory(dir, error)) {
    return Status::error(dir.string() +
                         ": stereo rig folder does not exist (it holds intrinsics.yml and extrinsics.yml)");
  }
  auto intrinsics = YamlReader::open(dir / kIntrinsicsName);
  if (!intrinsics) return intrinsics.status();
  auto extrinsics = YamlReader::open(dir / kExtrinsicsName);
  if (!extrinsics) return extrinsics.status();

  StereoRig rig;
  auto image_size = readImageSize(*intrinsics);
  if (!image_size) return image_size.status();
  auto left = readCamera(*intrinsics, "M1", "D1", *image_size);
  if (!left) return left.status();
  auto right = readCamera(*intrinsics, "M2", "D2", *image_size);
  if (!right) return right.status();
  rig.left = *left;
  rig.right = *right;

  auto rotation = extrinsics->readRotation("R");
  if (!rotation) return rotation.status();
  auto translation = extrinsics->readVector("T", {3});
  if (!translation) return translation.status();
  rig.right_from_left = Isometry3::Identity();
  rig.right_from_left.linear() = *rotation;
  rig.right_from_left.translation() =
      Eigen::Vector3d(translation->at<double>(0), translation->at<double>(1), translation->at<double>(2));
  if (rig.baseline() < 1e-6) {
    return extrinsics->error("T", "baseline |T| must be > 0 mm", formatNumber(rig.baseline()));
  }
  auto rectification = readRectification(*extrinsics);
  if (!rectification) return rectification.status();
  rig.rectification = std::move(rectification).value();

  // A safety net: the checks above name the key; this catches what they do not cover.
  if (Status status = validateExceptMissingSize(rig); !status) {
    return Status::error(dir.string() + ": " + status.message());
  }
  return rig;
}

// ---- Hand-eye and flange ----

Status writeHandEye(const std::filesystem::path& file, const Isometry3& flange_from_camera) {
  if (Status status = checkTransformForWriting(file, "F_T_C", flange_from_camera); !status) return status;
  Eigen::Quaterniond rotation(flange_from_camera.linear());
  rotation.normalize();
  if (rotation.w() < 0) rotation.coeffs() *= -1.0;  // one of q, -q: w >= 0
  const Eigen::RowVector4d quaternion_wxyz(rotation.w(), rotation.x(), rotation.y(), rotation.z());
  const Eigen::RowVector3d translation_mm = flange_from_camera.translation().transpose();
  return writeYamlFile(file, [&](cv::FileStorage& storage) {
    storage.writeComment("SeamPilot hand-eye: x_flange = F_T_C x_camera, mm; F_T_C is authoritative");
    storage << "F_T_C" << toCvMat(flange_from_camera.matrix());
    storage << "quaternion_wxyz" << toCvMat(quaternion_wxyz) << "translation_mm" << toCvMat(translation_mm);
    return Status::ok();
  });
}

Result<Isometry3> readHandEye(const std::filesystem::path& file) {
  auto yaml = YamlReader::open(file);
  if (!yaml) return yaml.status();
  auto flange_from_camera = yaml->readRigidTransform("F_T_C");
  if (!flange_from_camera) return flange_from_camera.status();

  auto quaternion = yaml->readOptionalVector("quaternion_wxyz", {4});
  if (!quaternion) return quaternion.status();
  if (quaternion->has_value()) {
    const cv::Mat& q = **quaternion;
    Eigen::Quaterniond rotation(q.at<double>(0), q.at<double>(1), q.at<double>(2), q.at<double>(3));
    if (!(rotation.norm() > 1e-9)) return yaml->error("quaternion_wxyz", "must not be zero");
    rotation.normalize();
    const double disagreement = rotationDistance(rotation.toRotationMatrix(), flange_from_camera->linear());
    if (disagreement > kHandEyeAgreementRad) {
      return yaml->error("quaternion_wxyz",
                         "disagrees with F_T_C's rotation by more than 1e-6 rad (F_T_C is authoritative: fix or "
                         "remove quaternion_wxyz)",
                         formatNumber(disagreement) + " rad");
    }
  }
  auto translation = yaml->readOptionalVector("translation_mm", {3});
  if (!translation) return translation.status();
  if (translation->has_value()) {
    const cv::Mat& t = **translation;
    const double disagreement =
        (Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2)) - flange_from_camera->translation()).norm();
    if (disagreement > kHandEyeAgreementMm) {
      return yaml->error("translation_mm",
                         "disagrees with F_T_C's translation by more than 1e-6 mm (F_T_C is authoritative: fix or "
                         "remove translation_mm)",
                         formatNumber(disagreement) + " mm");
    }
  }
  return flange_from_camera;
}

Status writeFlangePose(const std::filesystem::path& file, const Isometry3& world_from_flange) {
  if (Status status = checkTransformForWriting(file, "W_T_F", world_from_flange); !status) return status;
  return writeYamlFile(file, [&](cv::FileStorage& storage) {
    storage.writeComment("SeamPilot flange pose: x_world = W_T_F x_flange, mm");
    storage << "W_T_F" << toCvMat(world_from_flange.matrix());
    return Status::ok();
  });
}

Result<Isometry3> readFlangePose(const std::filesystem::path& file) {
  return readTransformFile(file, "W_T_F");
}

}  // namespace seampilot
