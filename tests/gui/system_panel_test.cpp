// SystemPanel: the bundled sample files load, a bad file is a message that names the file
// and key and keeps the previous values, saving round-trips.
#include "seampilot/gui/system_panel.h"

#include <gtest/gtest.h>

#include <QSignalSpy>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gui_test_support.h"
#include "seampilot/core/rig_io.h"
#include "test_support.h"

namespace seampilot::gui {
namespace {

using seampilot::test::sourceDir;
using seampilot::test::tempDir;

QString q(const std::filesystem::path& path) {
  return QString::fromStdString(path.string());
}

std::filesystem::path samples() {
  return sourceDir() / "resources/samples";
}

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void writeText(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

TEST(SystemPanel, LoadsTheBundledPsvsSample) {
  test::application();
  SystemPanel panel;
  QSignalSpy changed(&panel, &SystemPanel::rigChanged);
  EXPECT_TRUE(panel.problems().contains(QStringLiteral("no camera model loaded")));
  ASSERT_TRUE(panel.loadRig(q(samples() / "psvs/psvs.yml"))) << panel.lastMessage().toStdString();
  ASSERT_TRUE(panel.loadHandEye(q(samples() / "psvs/handeye.yml"))) << panel.lastMessage().toStdString();
  ASSERT_TRUE(panel.loadFlange(q(samples() / "psvs/flange.yml"))) << panel.lastMessage().toStdString();
  EXPECT_EQ(changed.count(), 3);
  EXPECT_EQ(panel.rigKind(), SystemPanel::RigKind::kPsvs);
  ASSERT_TRUE(panel.psvs());
  EXPECT_DOUBLE_EQ(panel.psvs()->a_u, 1000.0);
  EXPECT_DOUBLE_EQ(panel.psvs()->u_l0, 262.0);
  EXPECT_DOUBLE_EQ(panel.psvs()->b, 80.0);
  EXPECT_EQ(panel.psvs()->image_width, 512);
  const auto expected_hand_eye = readHandEye(samples() / "psvs/handeye.yml");
  ASSERT_TRUE(expected_hand_eye);
  ASSERT_TRUE(panel.flangeFromCamera());
  EXPECT_MATRIX_NEAR(panel.flangeFromCamera()->matrix(), expected_hand_eye->matrix(), 0.0);
  const auto expected_flange = readFlangePose(samples() / "psvs/flange.yml");
  ASSERT_TRUE(expected_flange);
  EXPECT_MATRIX_NEAR(panel.worldFromFlange()->matrix(), expected_flange->matrix(), 0.0);
  EXPECT_TRUE(panel.problems().isEmpty()) << panel.problems().join(QStringLiteral("; ")).toStdString();
}

TEST(SystemPanel, LoadsTheBundledStereoRigByFolderOrFile) {
  test::application();
  SystemPanel panel;
  ASSERT_TRUE(panel.loadRig(q(samples() / "stereo"))) << panel.lastMessage().toStdString();
  EXPECT_EQ(panel.rigKind(), SystemPanel::RigKind::kStereo);
  ASSERT_TRUE(panel.stereoRig());
  EXPECT_NEAR(panel.stereoRig()->right_from_left.translation().x(), -79.972585998044579, 1e-12);
  EXPECT_EQ(panel.stereoRig()->left.width, 640);
  EXPECT_FALSE(panel.psvs());
  SystemPanel by_file;
  ASSERT_TRUE(by_file.loadRig(q(samples() / "stereo/extrinsics.yml"))) << by_file.lastMessage().toStdString();
  EXPECT_EQ(by_file.rigKind(), SystemPanel::RigKind::kStereo);
  // Camera model loaded, poses missing: that is listed as a problem.
  EXPECT_TRUE(by_file.problems().join(QLatin1Char('\n')).contains(QStringLiteral("no hand-eye F_T_C")));
}

TEST(SystemPanel, ABadFileNamesFileAndKeyAndKeepsThePreviousValues) {
  test::application();
  SystemPanel panel;
  ASSERT_TRUE(panel.loadRig(q(samples() / "psvs/psvs.yml")));
  ASSERT_TRUE(panel.loadHandEye(q(samples() / "psvs/handeye.yml")));
  const Isometry3 hand_eye = *panel.flangeFromCamera();
  QSignalSpy changed(&panel, &SystemPanel::rigChanged);

  // A negative baseline.
  std::string text = readText(samples() / "psvs/psvs.yml");
  const auto at = text.find("b: 80.");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 6, "b: -3.");
  const auto bad_rig = tempDir() / "bad_psvs.yml";
  writeText(bad_rig, text);
  EXPECT_FALSE(panel.loadRig(q(bad_rig)));
  EXPECT_TRUE(panel.lastOperationFailed());
  EXPECT_TRUE(panel.lastMessage().contains(QStringLiteral("bad_psvs.yml"))) << panel.lastMessage().toStdString();
  EXPECT_TRUE(panel.lastMessage().contains(QStringLiteral("b"))) << panel.lastMessage().toStdString();
  EXPECT_DOUBLE_EQ(panel.psvs()->b, 80.0);
  EXPECT_EQ(panel.rigPath(), q(samples() / "psvs/psvs.yml"));

  // A hand-eye with a missing key.
  std::string eye = readText(samples() / "psvs/handeye.yml");
  const auto key = eye.find("F_T_C:");
  ASSERT_NE(key, std::string::npos);
  eye.replace(key, 6, "F_T_X:");
  const auto bad_eye = tempDir() / "bad_handeye.yml";
  writeText(bad_eye, eye);
  EXPECT_FALSE(panel.loadHandEye(q(bad_eye)));
  EXPECT_TRUE(panel.lastMessage().contains(QStringLiteral("bad_handeye.yml"))) << panel.lastMessage().toStdString();
  EXPECT_TRUE(panel.lastMessage().contains(QStringLiteral("F_T_C"))) << panel.lastMessage().toStdString();
  EXPECT_MATRIX_NEAR(panel.flangeFromCamera()->matrix(), hand_eye.matrix(), 0.0);

  // A file that does not exist.
  EXPECT_FALSE(panel.loadFlange(q(tempDir() / "nowhere.yml")));
  EXPECT_TRUE(panel.lastMessage().contains(QStringLiteral("nowhere.yml")));
  EXPECT_FALSE(panel.worldFromFlange());
  EXPECT_EQ(changed.count(), 0);
}

TEST(SystemPanel, SaveRoundTrips) {
  test::application();
  SystemPanel panel;
  ASSERT_TRUE(panel.loadRig(q(samples() / "psvs/psvs.yml")));
  ASSERT_TRUE(panel.loadHandEye(q(samples() / "psvs/handeye.yml")));
  ASSERT_TRUE(panel.loadFlange(q(samples() / "psvs/flange.yml")));
  ASSERT_TRUE(panel.saveRig(q(tempDir() / "psvs.yml"))) << panel.lastMessage().toStdString();
  ASSERT_TRUE(panel.saveHandEye(q(tempDir() / "handeye.yml"))) << panel.lastMessage().toStdString();
  ASSERT_TRUE(panel.saveFlange(q(tempDir() / "flange.yml"))) << panel.lastMessage().toStdString();
  SystemPanel reloaded;
  ASSERT_TRUE(reloaded.loadRig(q(tempDir() / "psvs.yml")));
  ASSERT_TRUE(reloaded.loadHandEye(q(tempDir() / "handeye.yml")));
  ASSERT_TRUE(reloaded.loadFlange(q(tempDir() / "flange.yml")));
  const PsvsParameters& a = *panel.psvs();
  const PsvsParameters& b = *reloaded.psvs();
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
  for (auto member : {&PsvsParameters::a_u, &PsvsParameters::a_v, &PsvsParameters::u_l0, &PsvsParameters::u_r0,
                      &PsvsParameters::v_0, &PsvsParameters::b, &PsvsParameters::l, &PsvsParameters::m}) {
    EXPECT_DOUBLE_EQ(a.*member, b.*member);
  }
  EXPECT_MATRIX_NEAR(reloaded.flangeFromCamera()->matrix(), panel.flangeFromCamera()->matrix(), 1e-15);
  EXPECT_MATRIX_NEAR(reloaded.worldFromFlange()->matrix(), panel.worldFromFlange()->matrix(), 1e-15);

  // The stereo rig round-trips through a folder.
  SystemPanel stereo;
  ASSERT_TRUE(stereo.loadRig(q(samples() / "stereo")));
  const auto dir = tempDir() / "rig";
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(stereo.saveRig(q(dir))) << stereo.lastMessage().toStdString();
  SystemPanel stereo_back;
  ASSERT_TRUE(stereo_back.loadRig(q(dir)));
  EXPECT_MATRIX_NEAR(stereo_back.stereoRig()->right_from_left.matrix(), stereo.stereoRig()->right_from_left.matrix(),
                     1e-15);
  EXPECT_DOUBLE_EQ(stereo_back.stereoRig()->left.fx, stereo.stereoRig()->left.fx);

  // Nothing to save is an error, not a file.
  SystemPanel empty;
  EXPECT_FALSE(empty.saveHandEye(q(tempDir() / "none.yml")));
  EXPECT_TRUE(empty.lastMessage().contains(QStringLiteral("no hand-eye")));
  EXPECT_FALSE(std::filesystem::exists(tempDir() / "none.yml"));
}

TEST(SystemPanel, InvalidParametersAreListedAsProblems) {
  test::application();
  SystemPanel panel;
  PsvsParameters p;
  p.image_width = p.image_height = 512;
  p.a_u = p.a_v = 1000;
  p.u_l0 = 600;  // outside the image
  p.u_r0 = 250;
  p.v_0 = 256;
  p.b = 80;
  panel.setPsvs(p);
  EXPECT_TRUE(panel.problems().join(QLatin1Char('\n')).contains(QStringLiteral("u_l0 = 600 px lies outside")));
  p.b = 0;
  panel.setPsvs(p);
  EXPECT_TRUE(panel.problems().join(QLatin1Char('\n')).contains(QStringLiteral("PSVS: b")))
      << panel.problems().join(QLatin1Char('\n')).toStdString();
}

}  // namespace
}  // namespace seampilot::gui
