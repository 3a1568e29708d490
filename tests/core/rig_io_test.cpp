#include "seampilot/core/rig_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <numbers>
#include <opencv2/core/eigen.hpp>
#include <sstream>
#include <tuple>
#include <utility>
#include <vector>

#include "seampilot/core/yaml_io.h"
#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

fs::path fixtureDir() {
  return test::sourceDir() / "tests" / "data" / "rig";
}

void writeText(const fs::path& file, const std::string& content) {
  std::ofstream out(file, std::ios::binary);
  out << content;
}

std::string readText(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

std::vector<std::string> folderEntries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// One YAML key holding an !!opencv-matrix, numbers printed with `format` (non-finite ones as
// YAML's .Nan / .Inf).
std::string matrixYaml(const std::string& key, const Eigen::MatrixXd& m, const char* format = "%.17g") {
  std::string text = key + ": !!opencv-matrix\n   rows: " + std::to_string(m.rows()) +
                     "\n   cols: " + std::to_string(m.cols()) + "\n   dt: d\n   data: [ ";
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) {
      char buffer[40];
      const double value = m(r, c);
      if (std::isnan(value)) {
        std::snprintf(buffer, sizeof buffer, ".Nan");
      } else if (std::isinf(value)) {
        std::snprintf(buffer, sizeof buffer, value > 0 ? ".Inf" : "-.Inf");
      } else {
        std::snprintf(buffer, sizeof buffer, format, value);
      }
      text += std::string(r + c == 0 ? "" : ", ") + buffer;
    }
  }
  return text + " ]\n";
}

// Bit for bit, except that -0 and 0 are the same number (FileStorage writes both as "0.";
// stereoRectify produces -0 entries).
::testing::AssertionResult sameBits(double actual, double expected) {
  if (std::bit_cast<std::uint64_t>(actual) == std::bit_cast<std::uint64_t>(expected) ||
      (actual == 0.0 && expected == 0.0)) {
    return ::testing::AssertionSuccess();
  }
  char buffer[120];
  std::snprintf(buffer, sizeof buffer, "%.17g vs %.17g", actual, expected);
  return ::testing::AssertionFailure() << buffer;
}

void expectSameBits(const Eigen::MatrixXd& actual, const Eigen::MatrixXd& expected) {
  ASSERT_EQ(actual.rows(), expected.rows());
  ASSERT_EQ(actual.cols(), expected.cols());
  for (int r = 0; r < actual.rows(); ++r) {
    for (int c = 0; c < actual.cols(); ++c)
      EXPECT_TRUE(sameBits(actual(r, c), expected(r, c))) << "at " << r << "," << c;
  }
}

void expectSameBits(const cv::Mat& actual, const cv::Mat& expected) {
  Eigen::MatrixXd a, e;
  cv::cv2eigen(actual, a);
  cv::cv2eigen(expected, e);
  expectSameBits(a, e);
}

void expectSameCamera(const PinholeCamera& actual, const PinholeCamera& expected) {
  EXPECT_EQ(actual.width, expected.width);
  EXPECT_EQ(actual.height, expected.height);
  EXPECT_TRUE(sameBits(actual.fx, expected.fx));
  EXPECT_TRUE(sameBits(actual.fy, expected.fy));
  EXPECT_TRUE(sameBits(actual.cx, expected.cx));
  EXPECT_TRUE(sameBits(actual.cy, expected.cy));
  EXPECT_TRUE(sameBits(actual.skew, expected.skew));
  for (size_t i = 0; i < expected.distortion.size(); ++i) {
    EXPECT_TRUE(sameBits(actual.distortion[i], expected.distortion[i])) << "distortion[" << i << "]";
  }
}

void expectKeyError(const Status& status, const fs::path& file, const std::string& key, const std::string& what) {
  ASSERT_FALSE(status) << "expected an error about key '" << key << "'";
  EXPECT_THAT(status.message(), HasSubstr(file.string() + ": key '" + key + "': "));
  EXPECT_THAT(status.message(), HasSubstr(what));
}

Eigen::Matrix3d randomRotation() {
  const Eigen::Quaterniond q(test::gaussian(1), test::gaussian(1), test::gaussian(1), test::gaussian(1));
  return q.normalized().toRotationMatrix();
}

Isometry3 randomIsometry() {
  Isometry3 transform = Isometry3::Identity();
  transform.linear() = randomRotation();
  transform.translation() =
      Eigen::Vector3d(test::uniform(-500, 500), test::uniform(-500, 500), test::uniform(-500, 500));
  return transform;
}

// Makes `dir` read-only while alive. Root writes into read-only folders anyway, so as root
// this also switches the effective user to nobody (and back at the end).
class ReadOnlyFolder {
 public:
  explicit ReadOnlyFolder(fs::path dir) : dir_(std::move(dir)) {
    fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                              fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
    if (::geteuid() == 0) switched_user_ = ::seteuid(65534) == 0;
  }
  ~ReadOnlyFolder() {
    if (switched_user_ && ::seteuid(0) != 0) std::abort();  // cannot continue as the wrong user
    fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                              fs::perms::others_read | fs::perms::others_exec);
  }
  ReadOnlyFolder(const ReadOnlyFolder&) = delete;
  ReadOnlyFolder& operator=(const ReadOnlyFolder&) = delete;
  [[nodiscard]] bool effective() const { return ::geteuid() != 0; }

 private:
  fs::path dir_;
  bool switched_user_ = false;
};

// ---------------------------------------------------------------- PSVS

PsvsParameters randomPsvsRig() {
  PsvsParameters rig;
  rig.image_width = static_cast<int>(test::uniform(320, 4096));
  rig.image_height = static_cast<int>(test::uniform(240, 3072));
  rig.a_u = test::uniform(400, 4000);
  rig.a_v = rig.a_u * test::uniform(0.98, 1.02);
  rig.u_l0 = test::uniform(0, rig.image_width / 2.0);
  rig.u_r0 = test::uniform(rig.image_width / 2.0, rig.image_width);
  rig.v_0 = test::uniform(0, rig.image_height);
  rig.b = test::uniform(20, 200);
  rig.l = test::uniform(-3, 3);
  rig.m = test::uniform(-3, 3);
  return rig;
}

const std::vector<std::pair<std::string, std::string>> kPsvsLines = {
    {"image_width", "640"}, {"image_height", "480"}, {"a_u", "820.5"}, {"a_v", "818.25"}, {"u_l0", "305.4"},
    {"u_r0", "334.6"},      {"v_0", "241.8"},        {"b", "60."},     {"l", "0.8"},      {"m", "1.2"}};

// psvs.yml with `key` replaced by `value` (or left out when `value` is empty).
fs::path writePsvsText(const std::string& key = {}, const std::string& value = {}) {
  std::string text = "%YAML:1.0\n---\n";
  for (const auto& [name, default_value] : kPsvsLines) {
    if (name != key) {
      text += name + ": " + default_value + "\n";
    } else if (!value.empty()) {
      text += name + ": " + value + "\n";
    }
  }
  const fs::path file = test::tempDir() / "psvs.yml";
  writeText(file, text);
  return file;
}

TEST(PsvsRigIo, RoundTripKeepsEveryBit) {
  const fs::path file = test::tempDir() / "psvs.yml";
  for (int trial = 0; trial < 25; ++trial) {
    const PsvsParameters rig = randomPsvsRig();
    ASSERT_TRUE(writePsvsRig(file, rig));
    const auto read = readPsvsRig(file);
    ASSERT_TRUE(read) << read.message();
    EXPECT_EQ(read->image_width, rig.image_width);
    EXPECT_EQ(read->image_height, rig.image_height);
    EXPECT_TRUE(sameBits(read->a_u, rig.a_u));
    EXPECT_TRUE(sameBits(read->a_v, rig.a_v));
    EXPECT_TRUE(sameBits(read->u_l0, rig.u_l0));
    EXPECT_TRUE(sameBits(read->u_r0, rig.u_r0));
    EXPECT_TRUE(sameBits(read->v_0, rig.v_0));
    EXPECT_TRUE(sameBits(read->b, rig.b));
    EXPECT_TRUE(sameBits(read->l, rig.l));
    EXPECT_TRUE(sameBits(read->m, rig.m));
  }
  EXPECT_EQ(folderEntries(test::tempDir()), std::vector<std::string>{"psvs.yml"});
}

TEST(PsvsRigIo, ReadsTheExampleFixture) {
  const auto rig = readPsvsRig(fixtureDir() / "psvs.yml");
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_EQ(rig->image_width, 640);
  EXPECT_EQ(rig->image_height, 480);
  EXPECT_EQ(rig->a_u, 820.5);
  EXPECT_EQ(rig->a_v, 818.25);
  EXPECT_EQ(rig->u_l0, 305.4);
  EXPECT_EQ(rig->u_r0, 334.6);
  EXPECT_EQ(rig->v_0, 241.8);
  EXPECT_EQ(rig->b, 60.0);
  EXPECT_EQ(rig->l, 0.8);
  EXPECT_EQ(rig->m, 1.2);
}

TEST(PsvsRigIo, EachMissingKeyIsNamed) {
  for (const auto& [key, value] : kPsvsLines) {
    const fs::path file = writePsvsText(key);
    expectKeyError(readPsvsRig(file).status(), file, key, "missing");
  }
}

TEST(PsvsRigIo, ImpossibleValuesAreNamed) {
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"a_u", "0", "must be finite and > 0 (got 0)"},
      {"a_v", "-818", "must be finite and > 0 (got -818)"},
      {"b", "0.", "must be finite and > 0 (got 0)"},
      {"b", "-60", "must be finite and > 0 (got -60)"},
      {"image_width", "0", "must be > 0 (got 0)"},
      {"image_height", "-480", "must be > 0 (got -480)"},
      {"m", "-70", "b + m must be > 0"}};
  for (const auto& [key, value, what] : cases) {
    const fs::path file = writePsvsText(key, value);
    expectKeyError(readPsvsRig(file).status(), file, key, what);
  }
}

TEST(PsvsRigIo, NonFiniteAndNonNumericValuesAreNamed) {
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"a_u", ".Nan", "must be finite (got nan)"},
      {"u_l0", ".Inf", "must be finite (got inf)"},
      {"l", "-.Inf", "must be finite (got -inf)"},
      {"v_0", "centre", "must be a number (got \"centre\")"},
      {"image_width", "640.5", "must be an integer (got 640.5)"}};
  for (const auto& [key, value, what] : cases) {
    const fs::path file = writePsvsText(key, value);
    expectKeyError(readPsvsRig(file).status(), file, key, what);
  }
}

TEST(PsvsRigIo, MissingEmptyAndGarbledFilesAreNamed) {
  const fs::path missing = test::tempDir() / "none.yml";
  EXPECT_THAT(readPsvsRig(missing).message(), HasSubstr(missing.string() + ": file does not exist"));
  const fs::path empty = test::tempDir() / "empty.yml";
  writeText(empty, "");
  EXPECT_THAT(readPsvsRig(empty).message(), HasSubstr(empty.string() + ": file is empty"));
  const fs::path garbled = test::tempDir() / "garbled.yml";
  writeText(garbled, "%YAML:1.0\n---\na_u: [820.5\nb: 60\n");
  EXPECT_THAT(readPsvsRig(garbled).message(), HasSubstr(garbled.string() + ": not a readable YAML file: line"));
}

TEST(PsvsRigIo, WriteRefusesInvalidParametersAndWritesNothing) {
  PsvsParameters rig = randomPsvsRig();
  rig.b = -1;
  const fs::path file = test::tempDir() / "psvs.yml";
  const Status status = writePsvsRig(file, rig);
  expectKeyError(status, file, "b", "must be finite and > 0 (got -1)");
  EXPECT_THAT(status.message(), HasSubstr("nothing written"));
  EXPECT_TRUE(folderEntries(test::tempDir()).empty());
}

TEST(PsvsRigIo, FailedWriteKeepsThePreviousFileAndLeavesNoTemporary) {
  const fs::path file = test::tempDir() / "psvs.yml";
  ASSERT_TRUE(writePsvsRig(file, randomPsvsRig()));
  const std::string before = readText(file);
  {
    ReadOnlyFolder read_only(test::tempDir());
    if (!read_only.effective()) GTEST_SKIP() << "cannot drop root privileges here";
    const Status status = writePsvsRig(file, randomPsvsRig());
    ASSERT_FALSE(status);
    EXPECT_THAT(status.message(), HasSubstr(file.string()));
  }
  EXPECT_EQ(readText(file), before);
  EXPECT_EQ(folderEntries(test::tempDir()), std::vector<std::string>{"psvs.yml"});
}

// ---------------------------------------------------------------- Stereo

PinholeCamera randomCamera(bool rational) {
  PinholeCamera camera;
  camera.width = 1280;
  camera.height = 960;
  camera.fx = test::uniform(600, 2500);
  camera.fy = camera.fx * test::uniform(0.99, 1.01);
  camera.cx = test::uniform(600, 680);
  camera.cy = test::uniform(440, 520);
  camera.skew = test::uniform(-0.5, 0.5);
  camera.distortion = {test::uniform(-0.3, 0.1),
                       test::uniform(-0.1, 0.1),
                       test::uniform(-1e-3, 1e-3),
                       test::uniform(-1e-3, 1e-3),
                       test::uniform(-0.05, 0.05),
                       0,
                       0,
                       0};
  if (rational) {
    camera.distortion[5] = test::uniform(-0.2, 0.2);
    camera.distortion[6] = test::uniform(-0.1, 0.1);
    camera.distortion[7] = test::uniform(-0.05, 0.05);
  }
  return camera;
}

StereoRig randomStereoRig(bool rational, bool rectified) {
  StereoRig rig;
  rig.left = randomCamera(rational);
  rig.right = randomCamera(rational);
  rig.right_from_left.linear() =
      Eigen::AngleAxisd(test::uniform(-0.05, 0.05), Eigen::Vector3d::UnitY()) *
      Eigen::AngleAxisd(test::uniform(-0.02, 0.02), Eigen::Vector3d::UnitX()).toRotationMatrix();
  rig.right_from_left.translation() =
      Eigen::Vector3d(test::uniform(-150, -60), test::uniform(-2, 2), test::uniform(-2, 2));
  if (rectified) rig.rectification = rig.computeRectification();
  return rig;
}

void expectSameRig(const StereoRig& actual, const StereoRig& expected) {
  expectSameCamera(actual.left, expected.left);
  expectSameCamera(actual.right, expected.right);
  expectSameBits(actual.right_from_left.matrix(), expected.right_from_left.matrix());
  ASSERT_EQ(actual.rectification.has_value(), expected.rectification.has_value());
  if (expected.rectification) {
    expectSameBits(actual.rectification->R1, expected.rectification->R1);
    expectSameBits(actual.rectification->R2, expected.rectification->R2);
    expectSameBits(actual.rectification->P1, expected.rectification->P1);
    expectSameBits(actual.rectification->P2, expected.rectification->P2);
    expectSameBits(actual.rectification->Q, expected.rectification->Q);
  }
}

TEST(StereoRigIo, RoundTripKeepsEveryBit) {
  const fs::path dir = test::tempDir();
  for (bool rational : {false, true}) {
    for (bool rectified : {false, true}) {
      for (int trial = 0; trial < 5; ++trial) {
        const StereoRig rig = randomStereoRig(rational, rectified);
        ASSERT_TRUE(isRotation(rig.right_from_left.linear(), 1e-12));
        const Status written = writeStereoRig(dir, rig);
        ASSERT_TRUE(written) << written.message();
        const auto read = readStereoRig(dir);
        ASSERT_TRUE(read) << read.message();
        expectSameRig(*read, rig);
      }
    }
  }
  EXPECT_EQ(folderEntries(dir), (std::vector<std::string>{"extrinsics.yml", "intrinsics.yml"}));
}

TEST(StereoRigIo, RoundTripWithoutImageSize) {
  StereoRig rig = randomStereoRig(false, false);
  rig.left.width = rig.left.height = rig.right.width = rig.right.height = 0;
  ASSERT_TRUE(writeStereoRig(test::tempDir(), rig));
  EXPECT_THAT(readText(test::tempDir() / "intrinsics.yml"), ::testing::Not(HasSubstr("image_width")));
  const auto read = readStereoRig(test::tempDir());
  ASSERT_TRUE(read) << read.message();
  expectSameRig(*read, rig);
}

// What OpenCV's samples/cpp/stereo_calib.cpp writes (tests/data/rig/README.md): no image
// size, D1/D2 with 14 coefficients (CALIB_RATIONAL_MODEL), the rectification set.
TEST(StereoRigIo, ReadsStereoCalibSampleOutput) {
  const auto rig = readStereoRig(fixtureDir() / "stereo_calib");
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_EQ(rig->left.width, 0);
  EXPECT_EQ(rig->left.height, 0);
  EXPECT_EQ(rig->left.fx, 5.3162087848556723e+02);
  EXPECT_EQ(rig->left.fy, 5.2759487970460123e+02);
  EXPECT_EQ(rig->left.cx, 3.3671323314826913e+02);
  EXPECT_EQ(rig->left.cy, 2.3430890393428490e+02);
  EXPECT_EQ(rig->left.skew, 0.0);
  EXPECT_EQ(rig->left.distortion[0], -2.6628177159460525e-01);
  EXPECT_EQ(rig->left.distortion[1], -9.1742675114377670e-02);
  EXPECT_EQ(rig->left.distortion[7], -3.6932229296604091e-01);  // k6
  EXPECT_EQ(rig->right.cx, 3.2839542403761646e+02);
  EXPECT_EQ(rig->right.distortion[7], 7.3830766168716130e-02);
  EXPECT_EQ(rig->right_from_left(0, 0), 9.9997279621221358e-01);  // orthonormal to 1e-12: kept as written
  EXPECT_EQ(rig->right_from_left(2, 1), 3.6798697894881828e-03);
  EXPECT_EQ(rig->right_from_left.translation().x(), -3.3509532650825324e+00);
  ASSERT_TRUE(rig->rectification.has_value());
  EXPECT_EQ(rig->rectification->P2.at<double>(0, 3), -1.3981937296204505e+03);
  EXPECT_EQ(rig->rectification->Q.at<double>(3, 2), 2.9832128678875264e-01);
  // Consistency of the sample's own numbers: P2(0,3) = -f' * baseline, Q(3,2) = 1 / baseline.
  const double f = rig->rectification->P2.at<double>(0, 0);
  EXPECT_NEAR(-rig->rectification->P2.at<double>(0, 3) / f, rig->baseline(), 1e-9);
  EXPECT_NEAR(1.0 / rig->rectification->Q.at<double>(3, 2), rig->baseline(), 1e-9);

  // The caller fills the size from the images; then the rig validates.
  StereoRig sized = *rig;
  sized.left.width = sized.right.width = 640;
  sized.left.height = sized.right.height = 480;
  EXPECT_TRUE(sized.validate()) << sized.validate().message();
}

TEST(StereoRigIo, OpenCvReadsWhatWeWrite) {
  const StereoRig rig = randomStereoRig(true, true);
  ASSERT_TRUE(writeStereoRig(test::tempDir(), rig));
  cv::FileStorage intrinsics((test::tempDir() / "intrinsics.yml").string(), cv::FileStorage::READ);
  cv::FileStorage extrinsics((test::tempDir() / "extrinsics.yml").string(), cv::FileStorage::READ);
  cv::Mat m1, d2, r, t, q;
  intrinsics["M1"] >> m1;
  intrinsics["D2"] >> d2;
  extrinsics["R"] >> r;
  extrinsics["T"] >> t;
  extrinsics["Q"] >> q;
  expectSameBits(m1, rig.left.cameraMatrixCv());
  expectSameBits(d2, rig.right.distortionCv());
  EXPECT_EQ(t.rows, 3);  // 3x1, as stereo_calib writes it
  EXPECT_EQ(t.cols, 1);
  expectSameBits(r, toCvMat(rig.right_from_left.linear()));
  expectSameBits(t, toCvMat(rig.right_from_left.translation()));
  expectSameBits(q, rig.rectification->Q);
  EXPECT_EQ(static_cast<int>(intrinsics["image_width"]), 1280);
}

// Hand-made stereo files: entries (key, text) for intrinsics.yml and extrinsics.yml.
struct StereoText {
  std::vector<std::pair<std::string, std::string>> intrinsics;
  std::vector<std::pair<std::string, std::string>> extrinsics;

  static StereoText valid() {
    StereoText text;
    Eigen::Matrix3d k;
    k << 800, 0, 320, 0, 801, 240, 0, 0, 1;
    Eigen::Matrix<double, 1, 5> d;
    d << -0.2, 0.05, 1e-3, -2e-4, 0.01;
    text.intrinsics = {{"M1", matrixYaml("M1", k)},           {"D1", matrixYaml("D1", d)},
                       {"M2", matrixYaml("M2", k)},           {"D2", matrixYaml("D2", d)},
                       {"image_width", "image_width: 640\n"}, {"image_height", "image_height: 480\n"}};
    text.extrinsics = {{"R", matrixYaml("R", Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()).toRotationMatrix())},
                       {"T", matrixYaml("T", Eigen::Vector3d(-120, 0.5, 1))}};
    return text;
  }
  // Replaces `key` (in whichever file has it) by `yaml`, or appends it to intrinsics/extrinsics.
  StereoText& set(const std::string& key, const std::string& yaml, bool extrinsic = false) {
    for (auto* entries : {&intrinsics, &extrinsics}) {
      for (auto& [name, value] : *entries) {
        if (name == key) {
          value = yaml;
          return *this;
        }
      }
    }
    (extrinsic ? extrinsics : intrinsics).emplace_back(key, yaml);
    return *this;
  }
  StereoText& erase(const std::string& key) { return set(key, ""); }

  fs::path write() const {
    const fs::path dir = test::tempDir();
    for (const auto& [name, entries] :
         {std::pair{"intrinsics.yml", &intrinsics}, std::pair{"extrinsics.yml", &extrinsics}}) {
      std::string text = "%YAML:1.0\n---\n";
      for (const auto& [key, value] : *entries) text += value;
      writeText(dir / name, text);
    }
    return dir;
  }
};

Status readStereoText(const StereoText& text) {
  return readStereoRig(text.write()).status();
}
fs::path intrinsicsFile() {
  return test::tempDir() / "intrinsics.yml";
}
fs::path extrinsicsFile() {
  return test::tempDir() / "extrinsics.yml";
}

TEST(StereoRigIo, HandMadeFilesRead) {
  const auto rig = readStereoRig(StereoText::valid().write());
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_EQ(rig->left.width, 640);
  EXPECT_EQ(rig->right.height, 480);
  EXPECT_EQ(rig->left.distortion[4], 0.01);
  EXPECT_EQ(rig->right_from_left.translation().x(), -120.0);
  EXPECT_FALSE(rig->rectification.has_value());
}

TEST(StereoRigIo, AcceptsEveryDistortionLengthInEitherOrientation) {
  for (int length : {4, 5, 8, 12, 14}) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(length);
    d.head(4) << -0.1, 0.01, 1e-4, 2e-4;
    if (length >= 8) d(7) = 0.02;
    StereoText text = StereoText::valid();
    text.set("D1", matrixYaml("D1", d)).set("D2", matrixYaml("D2", d.transpose()));
    const auto rig = readStereoRig(text.write());
    ASSERT_TRUE(rig) << length << ": " << rig.message();
    EXPECT_EQ(rig->left.distortion[3], 2e-4);
    EXPECT_EQ(rig->right.distortion[7], length >= 8 ? 0.02 : 0.0);
  }
}

TEST(StereoRigIo, MissingFolderAndFilesAreNamed) {
  const fs::path absent = test::tempDir() / "no_such_rig";
  EXPECT_THAT(readStereoRig(absent).message(), HasSubstr(absent.string() + ": stereo rig folder does not exist"));
  StereoText::valid().write();
  fs::remove(extrinsicsFile());
  EXPECT_THAT(readStereoRig(test::tempDir()).message(), HasSubstr(extrinsicsFile().string() + ": file does not exist"));
  fs::remove(intrinsicsFile());
  EXPECT_THAT(readStereoRig(test::tempDir()).message(), HasSubstr(intrinsicsFile().string() + ": file does not exist"));
}

TEST(StereoRigIo, GarbledFileIsNamed) {
  StereoText text = StereoText::valid();
  text.set("T", "T: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ 1, 2\n");
  EXPECT_THAT(readStereoText(text).message(), HasSubstr(extrinsicsFile().string() + ": not a readable YAML file"));
}

TEST(StereoRigIo, MissingKeysAreNamed) {
  for (const char* key : {"M1", "D1", "M2", "D2"}) {
    expectKeyError(readStereoText(StereoText::valid().erase(key)), intrinsicsFile(), key, "missing");
  }
  for (const char* key : {"R", "T"}) {
    expectKeyError(readStereoText(StereoText::valid().erase(key)), extrinsicsFile(), key, "missing");
  }
}

TEST(StereoRigIo, WrongShapesAreNamed) {
  expectKeyError(readStereoText(StereoText::valid().set("M1", matrixYaml("M1", Eigen::MatrixXd::Ones(2, 3)))),
                 intrinsicsFile(), "M1", "must be a 3x3 matrix (got 2x3)");
  expectKeyError(readStereoText(StereoText::valid().set("D2", matrixYaml("D2", Eigen::RowVectorXd::Zero(6)))),
                 intrinsicsFile(), "D2", "N in {4, 5, 8, 12, 14} (got 1x6)");
  expectKeyError(readStereoText(StereoText::valid().set("R", matrixYaml("R", Eigen::Matrix2d::Identity()))),
                 extrinsicsFile(), "R", "must be a 3x3 matrix (got 2x2)");
  expectKeyError(readStereoText(StereoText::valid().set("T", matrixYaml("T", Eigen::Vector2d(-120, 0)))),
                 extrinsicsFile(), "T", "N in {3} (got 2x1)");
}

TEST(StereoRigIo, ImpossibleCameraMatricesAreNamed) {
  Eigen::Matrix3d k;
  k << 0, 0, 320, 0, 801, 240, 0, 0, 1;
  expectKeyError(readStereoText(StereoText::valid().set("M1", matrixYaml("M1", k))), intrinsicsFile(), "M1",
                 "fx = K(0,0) must be > 0 (got 0)");
  k << 800, 0, 320, 0, -801, 240, 0, 0, 1;
  expectKeyError(readStereoText(StereoText::valid().set("M2", matrixYaml("M2", k))), intrinsicsFile(), "M2",
                 "fy = K(1,1) must be > 0 (got -801)");
  k << 800, 0, 320, 0, 801, 240, 0, 0, 2;
  expectKeyError(readStereoText(StereoText::valid().set("M1", matrixYaml("M1", k))), intrinsicsFile(), "M1",
                 "must be upper triangular with K(2,2) = 1");
  k << 800, 0, 320, 0, 801, std::nan(""), 0, 0, 1;
  expectKeyError(readStereoText(StereoText::valid().set("M2", matrixYaml("M2", k))), intrinsicsFile(), "M2",
                 "value (1, 2) must be finite (got nan)");
}

TEST(StereoRigIo, UnsupportedDistortionTermsAreNamed) {
  Eigen::RowVectorXd d = Eigen::RowVectorXd::Zero(12);
  d(9) = 0.01;
  expectKeyError(readStereoText(StereoText::valid().set("D1", matrixYaml("D1", d))), intrinsicsFile(), "D1",
                 "must be 0 (got 0.01 at index 9)");
  d(9) = std::numeric_limits<double>::infinity();
  expectKeyError(readStereoText(StereoText::valid().set("D1", matrixYaml("D1", d))), intrinsicsFile(), "D1",
                 "must be finite (got inf)");
}

TEST(StereoRigIo, BadRotationsAreNamedAndSixDigitOnesProjected) {
  const Eigen::Matrix3d exact = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, -0.1).normalized()).toRotationMatrix();
  expectKeyError(readStereoText(StereoText::valid().set("R", matrixYaml("R", 1.001 * exact))), extrinsicsFile(), "R",
                 "is not a rotation");
  Eigen::Matrix3d reflection = exact;
  reflection.row(1) *= -1;
  expectKeyError(readStereoText(StereoText::valid().set("R", matrixYaml("R", reflection))), extrinsicsFile(), "R",
                 "det = -1");

  const auto rig = readStereoRig(StereoText::valid().set("R", matrixYaml("R", exact, "%.6g")).write());
  ASSERT_TRUE(rig) << rig.message();
  EXPECT_TRUE(isRotation(rig->right_from_left.linear(), 1e-12));
  EXPECT_MATRIX_NEAR(rig->right_from_left.linear(), exact, 1e-6);
}

TEST(StereoRigIo, ZeroBaselineIsNamed) {
  expectKeyError(readStereoText(StereoText::valid().set("T", matrixYaml("T", Eigen::Vector3d::Zero()))),
                 extrinsicsFile(), "T", "baseline |T| must be > 0 mm (got 0)");
}

TEST(StereoRigIo, ImageSizeKeysComeTogetherAndArePositive) {
  expectKeyError(readStereoText(StereoText::valid().erase("image_height")), intrinsicsFile(), "image_height",
                 "missing (image_width and image_height come together)");
  expectKeyError(readStereoText(StereoText::valid().erase("image_width")), intrinsicsFile(), "image_width",
                 "missing (image_width and image_height come together)");
  expectKeyError(readStereoText(StereoText::valid().set("image_width", "image_width: 0\n")), intrinsicsFile(),
                 "image_width", "must be > 0 (got 0)");
  const auto no_size = readStereoRig(StereoText::valid().erase("image_width").erase("image_height").write());
  ASSERT_TRUE(no_size) << no_size.message();
  EXPECT_EQ(no_size->left.width, 0);
  EXPECT_EQ(no_size->right.height, 0);
}

TEST(StereoRigIo, RectificationComesAsACompleteSet) {
  const StereoRig rig = randomStereoRig(false, true);
  auto with = [&](std::initializer_list<const char*> keys) {
    StereoText text = StereoText::valid();
    const auto& r = *rig.rectification;
    for (const char* key : keys) {
      const std::string name = key;
      const cv::Mat& m = name == "R1" ? r.R1 : name == "R2" ? r.R2 : name == "P1" ? r.P1 : name == "P2" ? r.P2 : r.Q;
      Eigen::MatrixXd e;
      cv::cv2eigen(m, e);
      text.set(name, matrixYaml(name, e), true);
    }
    return text;
  };
  const auto full = readStereoRig(with({"R1", "R2", "P1", "P2", "Q"}).write());
  ASSERT_TRUE(full) << full.message();
  ASSERT_TRUE(full->rectification.has_value());
  expectSameBits(full->rectification->P2, rig.rectification->P2);

  expectKeyError(readStereoText(with({"R1", "R2"})), extrinsicsFile(), "P1",
                 "missing (R1 R2 P1 P2 Q come together) (got only R1 R2)");
  expectKeyError(
      readStereoText(with({"R1", "R2", "P1", "P2", "Q"}).set("P1", matrixYaml("P1", Eigen::Matrix3d::Identity()))),
      extrinsicsFile(), "P1", "must be a 3x4 matrix (got 3x3)");
  expectKeyError(
      readStereoText(with({"R1", "R2", "P1", "P2", "Q"}).set("R2", matrixYaml("R2", 2 * Eigen::Matrix3d::Identity()))),
      extrinsicsFile(), "R2", "is not a rotation");
}

TEST(StereoRigIo, WriteRefusesInvalidRigsAndWritesNothing) {
  StereoRig rig = randomStereoRig(false, false);
  rig.right_from_left.translation().setZero();
  const Status zero_baseline = writeStereoRig(test::tempDir(), rig);
  ASSERT_FALSE(zero_baseline);
  EXPECT_THAT(zero_baseline.message(), HasSubstr(test::tempDir().string() + ": T: baseline 0 mm must be > 0"));
  EXPECT_THAT(zero_baseline.message(), HasSubstr("nothing written"));

  rig = randomStereoRig(false, true);
  rig.rectification->P1 = cv::Mat::eye(3, 3, CV_64F);
  expectKeyError(writeStereoRig(test::tempDir(), rig), extrinsicsFile(), "P1",
                 "must be a 3x4 one-channel matrix (got 3x3)");

  rig = randomStereoRig(false, false);
  rig.right.width = 0;  // only one camera without size: not the "size unknown" case
  EXPECT_THAT(writeStereoRig(test::tempDir(), rig).message(), HasSubstr("right camera (M2/D2): image_width = 0"));
  EXPECT_TRUE(folderEntries(test::tempDir()).empty());
}

TEST(StereoRigIo, FailedWriteKeepsThePreviousFilesAndLeavesNoTemporary) {
  ASSERT_TRUE(writeStereoRig(test::tempDir(), randomStereoRig(false, true)));
  const std::string intrinsics_before = readText(intrinsicsFile());
  const std::string extrinsics_before = readText(extrinsicsFile());
  {
    ReadOnlyFolder read_only(test::tempDir());
    if (!read_only.effective()) GTEST_SKIP() << "cannot drop root privileges here";
    const Status status = writeStereoRig(test::tempDir(), randomStereoRig(true, false));
    ASSERT_FALSE(status);
    EXPECT_THAT(status.message(), HasSubstr(test::tempDir().string()));
  }
  EXPECT_EQ(readText(intrinsicsFile()), intrinsics_before);
  EXPECT_EQ(readText(extrinsicsFile()), extrinsics_before);
  EXPECT_EQ(folderEntries(test::tempDir()), (std::vector<std::string>{"extrinsics.yml", "intrinsics.yml"}));
}

TEST(StereoRigIo, FailedExtrinsicsWriteKeepsTheOldIntrinsics) {
  ASSERT_TRUE(writeStereoRig(test::tempDir(), randomStereoRig(false, false)));
  const std::string intrinsics_before = readText(intrinsicsFile());
  // A folder in extrinsics.yml's place: its rename fails after intrinsics.yml's temporary is written.
  fs::remove(extrinsicsFile());
  fs::create_directory(extrinsicsFile());
  fs::create_directory(extrinsicsFile() / "keep");  // a non-empty folder cannot be replaced
  const Status status = writeStereoRig(test::tempDir(), randomStereoRig(true, true));
  ASSERT_FALSE(status);
  EXPECT_THAT(status.message(), HasSubstr(extrinsicsFile().string()));
  EXPECT_EQ(readText(intrinsicsFile()), intrinsics_before);
  EXPECT_EQ(folderEntries(test::tempDir()), (std::vector<std::string>{"extrinsics.yml", "intrinsics.yml"}));
}

// ---------------------------------------------------------------- Hand-eye and flange

TEST(HandEyeIo, RoundTripKeepsEveryBit) {
  const fs::path file = test::tempDir() / "handeye.yml";
  for (int trial = 0; trial < 25; ++trial) {
    const Isometry3 flange_from_camera = randomIsometry();
    ASSERT_TRUE(writeHandEye(file, flange_from_camera));
    const auto read = readHandEye(file);
    ASSERT_TRUE(read) << read.message();
    expectSameBits(read->matrix(), flange_from_camera.matrix());
  }
  EXPECT_EQ(folderEntries(test::tempDir()), std::vector<std::string>{"handeye.yml"});
}

TEST(HandEyeIo, WritesConvenienceKeysForOtherTools) {
  const fs::path file = test::tempDir() / "handeye.yml";
  const Isometry3 flange_from_camera = randomIsometry();
  ASSERT_TRUE(writeHandEye(file, flange_from_camera));
  cv::FileStorage storage(file.string(), cv::FileStorage::READ);
  cv::Mat quaternion, translation;
  storage["quaternion_wxyz"] >> quaternion;
  storage["translation_mm"] >> translation;
  ASSERT_EQ(quaternion.total(), 4u);
  ASSERT_EQ(translation.total(), 3u);
  const Eigen::Quaterniond q(quaternion.at<double>(0), quaternion.at<double>(1), quaternion.at<double>(2),
                             quaternion.at<double>(3));
  EXPECT_GE(q.w(), 0.0);
  EXPECT_NEAR(q.norm(), 1.0, 1e-15);
  EXPECT_MATRIX_NEAR(q.toRotationMatrix(), flange_from_camera.linear(), 1e-15);
  expectSameBits(toCvMat(flange_from_camera.translation().transpose()), translation);
}

TEST(HandEyeIo, ReadsTheFixture) {
  const auto flange_from_camera = readHandEye(fixtureDir() / "handeye.yml");
  ASSERT_TRUE(flange_from_camera) << flange_from_camera.message();
  Eigen::Matrix4d expected;
  expected << 0, -1, 0, 12.5, 1, 0, 0, -3.25, 0, 0, 1, 118, 0, 0, 0, 1;
  EXPECT_EQ(flange_from_camera->matrix(), expected);
}

std::string handEyeText(const Eigen::Matrix4d& transform, const Eigen::Quaterniond* quaternion,
                        const Eigen::Vector3d* translation) {
  std::string text = "%YAML:1.0\n---\n" + matrixYaml("F_T_C", transform);
  if (quaternion) {
    text += matrixYaml("quaternion_wxyz",
                       Eigen::RowVector4d(quaternion->w(), quaternion->x(), quaternion->y(), quaternion->z()));
  }
  if (translation) text += matrixYaml("translation_mm", translation->transpose());
  return text;
}

TEST(HandEyeIo, ConvenienceKeysAreOptionalButMustAgree) {
  const fs::path file = test::tempDir() / "handeye.yml";
  const Isometry3 transform = randomIsometry();
  const Eigen::Quaterniond rotation(transform.linear());
  const Eigen::Vector3d translation = transform.translation();

  writeText(file, handEyeText(transform.matrix(), nullptr, nullptr));
  ASSERT_TRUE(readHandEye(file)) << readHandEye(file).message();

  const Eigen::Quaterniond negated(-rotation.w(), -rotation.x(), -rotation.y(), -rotation.z());  // same rotation
  writeText(file, handEyeText(transform.matrix(), &negated, &translation));
  ASSERT_TRUE(readHandEye(file)) << readHandEye(file).message();

  const Eigen::Quaterniond turned = rotation * Eigen::Quaterniond(Eigen::AngleAxisd(1e-5, Eigen::Vector3d::UnitX()));
  writeText(file, handEyeText(transform.matrix(), &turned, &translation));
  expectKeyError(readHandEye(file).status(), file, "quaternion_wxyz", "disagrees with F_T_C's rotation");
  EXPECT_THAT(readHandEye(file).message(), HasSubstr("(got 1e-05 rad)"));

  const Eigen::Vector3d moved = translation + Eigen::Vector3d(0, 1e-5, 0);
  writeText(file, handEyeText(transform.matrix(), &rotation, &moved));
  expectKeyError(readHandEye(file).status(), file, "translation_mm", "disagrees with F_T_C's translation");

  const Eigen::Quaterniond zero(0, 0, 0, 0);
  writeText(file, handEyeText(transform.matrix(), &zero, nullptr));
  expectKeyError(readHandEye(file).status(), file, "quaternion_wxyz", "must not be zero");
}

TEST(HandEyeIo, BadTransformsAreNamed) {
  const fs::path file = test::tempDir() / "handeye.yml";
  Eigen::Matrix4d transform = randomIsometry().matrix();
  transform(3, 2) = 1.0;
  writeText(file, handEyeText(transform, nullptr, nullptr));
  expectKeyError(readHandEye(file).status(), file, "F_T_C", "last row must be 0 0 0 1 (got 0 0 1 1)");

  transform = randomIsometry().matrix();
  transform.topLeftCorner<3, 3>() *= 1.01;
  writeText(file, handEyeText(transform, nullptr, nullptr));
  expectKeyError(readHandEye(file).status(), file, "F_T_C", "is not a rotation");

  writeText(file, "%YAML:1.0\n" + matrixYaml("F_T_C", Eigen::MatrixXd::Identity(3, 4)));
  expectKeyError(readHandEye(file).status(), file, "F_T_C", "must be a 4x4 matrix (got 3x4)");

  transform = Eigen::Matrix4d::Identity();
  transform(1, 3) = std::numeric_limits<double>::quiet_NaN();
  writeText(file, handEyeText(transform, nullptr, nullptr));
  expectKeyError(readHandEye(file).status(), file, "F_T_C", "value (1, 3) must be finite");

  writeText(file, "%YAML:1.0\n" + matrixYaml("W_T_F", Eigen::Matrix4d::Identity()));
  expectKeyError(readHandEye(file).status(), file, "F_T_C", "missing");
}

TEST(HandEyeIo, WriteRefusesNonRigidTransformsAndWritesNothing) {
  const fs::path file = test::tempDir() / "handeye.yml";
  Isometry3 sheared = Isometry3::Identity();
  sheared.linear()(0, 1) = 0.1;
  const Status status = writeHandEye(file, sheared);
  expectKeyError(status, file, "F_T_C", "is not a rotation");
  EXPECT_THAT(status.message(), HasSubstr("nothing written"));
  EXPECT_TRUE(folderEntries(test::tempDir()).empty());
}

TEST(HandEyeIo, FailedWriteKeepsThePreviousFileAndLeavesNoTemporary) {
  const fs::path file = test::tempDir() / "handeye.yml";
  ASSERT_TRUE(writeHandEye(file, randomIsometry()));
  const std::string before = readText(file);
  {
    ReadOnlyFolder read_only(test::tempDir());
    if (!read_only.effective()) GTEST_SKIP() << "cannot drop root privileges here";
    EXPECT_THAT(writeHandEye(file, randomIsometry()).message(), HasSubstr(file.string()));
  }
  EXPECT_EQ(readText(file), before);
  EXPECT_EQ(folderEntries(test::tempDir()), std::vector<std::string>{"handeye.yml"});
}

TEST(FlangePoseIo, RoundTripKeepsEveryBit) {
  const fs::path file = test::tempDir() / "flange.yml";
  for (int trial = 0; trial < 25; ++trial) {
    const Isometry3 world_from_flange = randomIsometry();
    ASSERT_TRUE(writeFlangePose(file, world_from_flange));
    const auto read = readFlangePose(file);
    ASSERT_TRUE(read) << read.message();
    expectSameBits(read->matrix(), world_from_flange.matrix());
  }
}

TEST(FlangePoseIo, SixDigitFixtureIsProjectedOntoARotation) {
  const auto world_from_flange = readFlangePose(fixtureDir() / "flange.yml");
  ASSERT_TRUE(world_from_flange) << world_from_flange.message();
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(std::numbers::pi / 6, Eigen::Vector3d::UnitZ()))
                                       .toRotationMatrix();
  EXPECT_TRUE(isRotation(world_from_flange->linear(), 1e-12));
  EXPECT_MATRIX_NEAR(world_from_flange->linear(), expected, 1e-6);
  EXPECT_EQ(world_from_flange->translation(), Eigen::Vector3d(450.0, -120.5, 300.25));
}

TEST(FlangePoseIo, BadFilesAreNamed) {
  const fs::path file = test::tempDir() / "flange.yml";
  writeText(file, "%YAML:1.0\n" + matrixYaml("F_T_C", Eigen::Matrix4d::Identity()));
  expectKeyError(readFlangePose(file).status(), file, "W_T_F", "missing");
  writeText(file, "%YAML:1.0\n" + matrixYaml("W_T_F", Eigen::Matrix3d::Identity()));
  expectKeyError(readFlangePose(file).status(), file, "W_T_F", "must be a 4x4 matrix (got 3x3)");
  Eigen::Matrix4d reflection = Eigen::Matrix4d::Identity();
  reflection(2, 2) = -1;
  writeText(file, "%YAML:1.0\n" + matrixYaml("W_T_F", reflection));
  expectKeyError(readFlangePose(file).status(), file, "W_T_F", "det = -1");
  writeText(file, "%YAML:1.0\nW_T_F: [1, 0, 0, 0]\n");
  expectKeyError(readFlangePose(file).status(), file, "W_T_F", "must be an !!opencv-matrix");
  const fs::path missing = test::tempDir() / "none.yml";
  EXPECT_THAT(readFlangePose(missing).message(), HasSubstr(missing.string() + ": file does not exist"));
}

TEST(FlangePoseIo, WriteRefusesNonFiniteAndKeepsOldFileOnFailure) {
  const fs::path file = test::tempDir() / "flange.yml";
  Isometry3 broken = Isometry3::Identity();
  broken.translation().x() = std::numeric_limits<double>::infinity();
  expectKeyError(writeFlangePose(file, broken), file, "W_T_F", "values must be finite");
  EXPECT_TRUE(folderEntries(test::tempDir()).empty());

  ASSERT_TRUE(writeFlangePose(file, randomIsometry()));
  const std::string before = readText(file);
  {
    ReadOnlyFolder read_only(test::tempDir());
    if (!read_only.effective()) GTEST_SKIP() << "cannot drop root privileges here";
    EXPECT_THAT(writeFlangePose(file, randomIsometry()).message(), HasSubstr(file.string()));
  }
  EXPECT_EQ(readText(file), before);
  EXPECT_EQ(folderEntries(test::tempDir()), std::vector<std::string>{"flange.yml"});
}

}  // namespace
}  // namespace seampilot
