#include "seampilot/core/yaml_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>

#include "test_support.h"

namespace seampilot {
namespace {

using ::testing::HasSubstr;

std::filesystem::path writeText(const std::string& name, const std::string& content) {
  const std::filesystem::path file = test::tempDir() / name;
  std::ofstream out(file, std::ios::binary);
  out << content;
  return file;
}

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

std::vector<std::string> folderEntries(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

Result<YamlReader> openText(const std::string& content) {
  return YamlReader::open(writeText("file.yml", content));
}

std::string matrixYaml(const std::string& key, const Eigen::MatrixXd& m, const char* format = "%.17g") {
  std::string text = key + ": !!opencv-matrix\n   rows: " + std::to_string(m.rows()) +
                     "\n   cols: " + std::to_string(m.cols()) + "\n   dt: d\n   data: [ ";
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) {
      char buffer[40];
      std::snprintf(buffer, sizeof buffer, format, m(r, c));
      text += std::string(r + c == 0 ? "" : ", ") + buffer;
    }
  }
  return text + " ]\n";
}

TEST(YamlIo, ErrorFormatNamesFileKeyAndValue) {
  EXPECT_EQ(yamlKeyError("/a/b.yml", "a_u", "must be > 0", "-1"), "/a/b.yml: key 'a_u': must be > 0 (got -1)");
  EXPECT_EQ(yamlKeyError("/a/b.yml", "M1", "missing"), "/a/b.yml: key 'M1': missing");
}

TEST(YamlIo, OpenMissingFileNamesIt) {
  const std::filesystem::path file = test::tempDir() / "absent.yml";
  const auto yaml = YamlReader::open(file);
  ASSERT_FALSE(yaml);
  EXPECT_THAT(yaml.message(), HasSubstr(file.string()));
  EXPECT_THAT(yaml.message(), HasSubstr("does not exist"));
}

TEST(YamlIo, OpenFolderIsAnError) {
  const auto yaml = YamlReader::open(test::tempDir());
  ASSERT_FALSE(yaml);
  EXPECT_THAT(yaml.message(), HasSubstr("not a regular file"));
}

TEST(YamlIo, OpenEmptyFileIsAnError) {
  const auto yaml = openText("");
  ASSERT_FALSE(yaml);
  EXPECT_THAT(yaml.message(), HasSubstr("file.yml: file is empty"));
}

TEST(YamlIo, GarbledYamlReportsTheLineWithoutThrowing) {
  const auto yaml = openText("%YAML:1.0\n---\na: 5\nb: [1, 2\n");
  ASSERT_FALSE(yaml);
  EXPECT_THAT(yaml.message(), HasSubstr("file.yml: not a readable YAML file: line 4"));
}

TEST(YamlIo, BinaryGarbageIsAnError) {
  const auto yaml = openText(std::string("\x01\x02\xff\xfe garbage\0\n", 14));
  ASSERT_FALSE(yaml);
  EXPECT_THAT(yaml.message(), HasSubstr("file.yml: not a readable YAML file"));
}

TEST(YamlIo, TopLevelListIsAnError) {
  const auto yaml = openText("%YAML:1.0\n- 1\n- 2\n");
  ASSERT_FALSE(yaml);
  EXPECT_THAT(yaml.message(), HasSubstr("file.yml: not a YAML map of keys"));
}

TEST(YamlIo, KeyGivenTwiceIsAnError) {
  const auto yaml = openText("%YAML:1.0\na: 1\nb: 2\na: 3\n");
  ASSERT_FALSE(yaml);
  EXPECT_THAT(yaml.message(), HasSubstr("file.yml: key 'a': appears more than once"));
}

TEST(YamlIo, CommentsAndUnknownKeysAreIgnored) {
  const auto yaml = openText("%YAML:1.0\n---\n# a comment\nother: {x: 1}\na: 2.5\n");
  ASSERT_TRUE(yaml) << yaml.message();
  EXPECT_EQ(yaml->readDouble("a").value(), 2.5);
  EXPECT_TRUE(yaml->has("other"));
  EXPECT_FALSE(yaml->has("b"));
  EXPECT_EQ(yaml->keys(), (std::vector<std::string>{"other", "a"}));
}

TEST(YamlIo, DoublesAcceptIntegersAndRejectNonNumbersAndNonFinite) {
  const auto yaml = openText("%YAML:1.0\ni: 7\nd: -2.5e-3\ns: abc\nn: .Nan\ninf: -.Inf\n");
  ASSERT_TRUE(yaml) << yaml.message();
  EXPECT_EQ(yaml->readDouble("i").value(), 7.0);
  EXPECT_EQ(yaml->readDouble("d").value(), -2.5e-3);
  EXPECT_THAT(yaml->readDouble("s").message(), HasSubstr("file.yml: key 's': must be a number (got \"abc\")"));
  EXPECT_THAT(yaml->readDouble("n").message(), HasSubstr("file.yml: key 'n': must be finite (got nan)"));
  EXPECT_THAT(yaml->readDouble("inf").message(), HasSubstr("file.yml: key 'inf': must be finite (got -inf)"));
  EXPECT_THAT(yaml->readDouble("absent").message(), HasSubstr("file.yml: key 'absent': missing"));
  EXPECT_FALSE(yaml->readOptionalDouble("absent").value().has_value());
  EXPECT_EQ(yaml->readOptionalDouble("d").value(), -2.5e-3);
  EXPECT_THAT(yaml->readOptionalDouble("n").message(), HasSubstr("key 'n': must be finite"));
}

TEST(YamlIo, IntsMustBeIntegralAndInRange) {
  const auto yaml = openText("%YAML:1.0\na: 640\nb: 640.\nc: 640.5\nd: 1e12\ne: text\n");
  ASSERT_TRUE(yaml) << yaml.message();
  EXPECT_EQ(yaml->readInt("a").value(), 640);
  EXPECT_EQ(yaml->readInt("b").value(), 640);
  EXPECT_THAT(yaml->readInt("c").message(), HasSubstr("key 'c': must be an integer (got 640.5)"));
  EXPECT_THAT(yaml->readInt("d").message(), HasSubstr("key 'd': is out of the integer range (got 1e+12)"));
  EXPECT_THAT(yaml->readInt("e").message(), HasSubstr("key 'e': must be an integer (got \"text\")"));
  EXPECT_THAT(yaml->readInt("f").message(), HasSubstr("key 'f': missing"));
  EXPECT_FALSE(yaml->readOptionalInt("f").value().has_value());
}

TEST(YamlIo, Strings) {
  const auto yaml = openText("%YAML:1.0\nname: \"left cam\"\nnumber: 3\n");
  ASSERT_TRUE(yaml) << yaml.message();
  EXPECT_EQ(yaml->readString("name").value(), "left cam");
  EXPECT_THAT(yaml->readString("number").message(), HasSubstr("key 'number': must be a string (got 3)"));
  EXPECT_FALSE(yaml->readOptionalString("absent").value().has_value());
}

TEST(YamlIo, MatrixShapeAndContentChecks) {
  const auto yaml = openText("%YAML:1.0\n" + matrixYaml("m23", Eigen::MatrixXd::Constant(2, 3, 1.5)) +
                             "scalar: 5\n"
                             "short: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1, 2 ]\n"
                             "rgb: !!opencv-matrix\n   rows: 1\n   cols: 1\n   dt: \"3d\"\n   data: [ 1, 2, 3 ]\n"
                             "floats: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: f\n   data: [ 0.5, 2 ]\n"
                             "nan: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: d\n   data: [ 0.5, .Nan ]\n"
                             "words: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: d\n   data: [ 0.5, x ]\n"
                             "norows: {cols: 2, dt: d, data: [1, 2]}\n"
                             "empty: !!opencv-matrix\n   rows: 0\n   cols: 0\n   dt: d\n   data: []\n");
  ASSERT_TRUE(yaml) << yaml.message();
  const auto good = yaml->readMatrix("m23", 2, 3);
  ASSERT_TRUE(good) << good.message();
  EXPECT_EQ(good->type(), CV_64F);
  EXPECT_EQ(good->at<double>(1, 2), 1.5);
  EXPECT_THAT(yaml->readMatrix("m23", 3, 3).message(),
              HasSubstr("file.yml: key 'm23': must be a 3x3 matrix (got 2x3)"));
  EXPECT_THAT(yaml->readMatrix("scalar", 3, 3).message(), HasSubstr("key 'scalar': must be an !!opencv-matrix"));
  EXPECT_THAT(yaml->readMatrix("short", 3, 3).message(),
              HasSubstr("key 'short': data must hold rows x cols = 9 values (got 2 values)"));
  EXPECT_THAT(yaml->readMatrix("rgb", 1, 1).message(),
              HasSubstr("key 'rgb': must have one channel (dt: d) (got dt: 3d)"));
  const auto floats = yaml->readMatrix("floats", 1, 2);
  ASSERT_TRUE(floats) << floats.message();
  EXPECT_EQ(floats->type(), CV_64F);
  EXPECT_EQ(floats->at<double>(0, 0), 0.5);
  EXPECT_THAT(yaml->readMatrix("nan", 1, 2).message(), HasSubstr("key 'nan': value (0, 1) must be finite (got nan)"));
  EXPECT_THAT(yaml->readMatrix("words", 1, 2).message(), HasSubstr("key 'words': data must be numbers (got \"x\")"));
  EXPECT_THAT(yaml->readMatrix("norows", 1, 2).message(), HasSubstr("key 'norows': must be an !!opencv-matrix"));
  EXPECT_THAT(yaml->readMatrix("empty", 1, 2).message(), HasSubstr("key 'empty': must not be empty (got 0x0)"));
  EXPECT_THAT(yaml->readMatrix("absent", 1, 2).message(), HasSubstr("key 'absent': missing"));
  EXPECT_FALSE(yaml->readOptionalMatrix("absent", 1, 2).value().has_value());
  EXPECT_THAT(yaml->readOptionalMatrix("m23", 1, 2).message(), HasSubstr("must be a 1x2 matrix (got 2x3)"));
}

TEST(YamlIo, VectorsAcceptEitherOrientation) {
  const auto yaml = openText("%YAML:1.0\n" + matrixYaml("row", Eigen::RowVectorXd::LinSpaced(5, 1, 5)) +
                             matrixYaml("col", Eigen::VectorXd::LinSpaced(5, 1, 5)) +
                             matrixYaml("block", Eigen::MatrixXd::Ones(2, 3)));
  ASSERT_TRUE(yaml) << yaml.message();
  for (const char* key : {"row", "col"}) {
    const auto vector = yaml->readVector(key, {4, 5});
    ASSERT_TRUE(vector) << vector.message();
    EXPECT_EQ(vector->rows, 1);
    EXPECT_EQ(vector->cols, 5);
    EXPECT_EQ(vector->at<double>(0, 4), 5.0);
  }
  EXPECT_THAT(yaml->readVector("row", {3}).message(),
              HasSubstr("key 'row': must be a 1xN or Nx1 vector with N in {3} (got 1x5)"));
  EXPECT_THAT(yaml->readVector("block", {6}).message(), HasSubstr("key 'block': must be a 1xN or Nx1 vector"));
  EXPECT_FALSE(yaml->readOptionalVector("absent", {3}).value().has_value());
}

TEST(YamlIo, RotationsAreCheckedAndSixDigitOnesProjected) {
  const Eigen::Matrix3d exact = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  ASSERT_TRUE(isRotation(exact, 1e-12));
  Eigen::Matrix3d reflection = exact;
  reflection.col(2) *= -1.0;
  const auto yaml = openText("%YAML:1.0\n" + matrixYaml("exact", exact) + matrixYaml("six", exact, "%.6g") +
                             matrixYaml("scaled", 1.01 * exact) + matrixYaml("reflection", reflection));
  ASSERT_TRUE(yaml) << yaml.message();

  const auto read_exact = yaml->readRotation("exact");
  ASSERT_TRUE(read_exact) << read_exact.message();
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(read_exact->data()[i]), std::bit_cast<std::uint64_t>(exact.data()[i]));
  }
  const auto six = yaml->readRotation("six");
  ASSERT_TRUE(six) << six.message();
  EXPECT_TRUE(isRotation(*six, 1e-12));
  EXPECT_MATRIX_NEAR(*six, exact, 1e-6);  // 6 significant digits: each entry off by <= 5e-7

  EXPECT_THAT(yaml->readRotation("scaled").message(),
              HasSubstr("file.yml: key 'scaled': is not a rotation (orthonormal with det +1 within 0.0001)"));
  EXPECT_THAT(yaml->readRotation("reflection").message(), HasSubstr("key 'reflection': is not a rotation"));
  EXPECT_THAT(yaml->readRotation("reflection").message(), HasSubstr("det = -1"));
}

TEST(YamlIo, RigidTransformNeedsHomogeneousLastRow) {
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  transform.topLeftCorner<3, 3>() = Eigen::AngleAxisd(-1.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  transform.topRightCorner<3, 1>() = Eigen::Vector3d(10.25, -3, 400);
  Eigen::Matrix4d bad_row = transform;
  bad_row(3, 0) = 0.5;
  const auto yaml = openText("%YAML:1.0\n" + matrixYaml("good", transform) + matrixYaml("bad_row", bad_row) +
                             matrixYaml("wrong_shape", transform.topRows<3>()));
  ASSERT_TRUE(yaml) << yaml.message();
  const auto good = yaml->readRigidTransform("good");
  ASSERT_TRUE(good) << good.message();
  EXPECT_EQ(good->matrix(), transform);
  EXPECT_THAT(yaml->readRigidTransform("bad_row").message(),
              HasSubstr("key 'bad_row': last row must be 0 0 0 1 (got 0.5 0 0 1)"));
  EXPECT_THAT(yaml->readRigidTransform("wrong_shape").message(),
              HasSubstr("key 'wrong_shape': must be a 4x4 matrix (got 3x4)"));
}

TEST(YamlIo, WriteYamlFileWritesThroughTheAtomicPath) {
  const std::filesystem::path file = test::tempDir() / "out.yml";
  const Status status = writeYamlFile(file, [](cv::FileStorage& storage) {
    storage << "x" << 0.1 << "m" << toCvMat(Eigen::Matrix2d::Identity());
    return Status::ok();
  });
  ASSERT_TRUE(status) << status.message();
  EXPECT_EQ(folderEntries(test::tempDir()), std::vector<std::string>{"out.yml"});
  const auto yaml = YamlReader::open(file);
  ASSERT_TRUE(yaml) << yaml.message();
  EXPECT_EQ(yaml->readDouble("x").value(), 0.1);
  EXPECT_EQ(readText(file).rfind("%YAML:1.0", 0), 0u);
}

TEST(YamlIo, WriteFailureKeepsPreviousFileAndLeavesNoTemporary) {
  const std::filesystem::path file = writeText("out.yml", "%YAML:1.0\nold: 1\n");
  const std::string before = readText(file);
  // A callback error, then an OpenCV exception (key names must start with a letter or '_').
  const Status refused = writeYamlFile(file, [](cv::FileStorage& storage) {
    storage << "new" << 2;
    return Status::error("refused by the caller");
  });
  EXPECT_EQ(refused.message(), "refused by the caller");
  const Status thrown = writeYamlFile(file, [](cv::FileStorage& storage) {
    storage << "1abc" << 2;
    return Status::ok();
  });
  ASSERT_FALSE(thrown);
  EXPECT_THAT(thrown.message(), HasSubstr(file.string() + ": cannot write: "));
  EXPECT_EQ(readText(file), before);
  EXPECT_EQ(folderEntries(test::tempDir()), std::vector<std::string>{"out.yml"});
}

}  // namespace
}  // namespace seampilot
