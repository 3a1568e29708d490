// "One camera moved by the robot between two captures" in the main window (offscreen): the
// in-process PUMA simulator on the Jog pad, a stored-image source standing in for the camera
// (each image rendered by the scene synthesizer from the flange pose the robot reports), the
// camera and the hand-eye from the System panel. Capture view 1, jog, capture view 2, pick the
// seam, compute the path: it must lie on the synthesized seam in the world frame. The refusals
// (no hand-eye, no robot, no baseline) are messages that change nothing; the project reopens to
// the same paths.
#include <QComboBox>
#include <QPushButton>
#include <QTableWidget>
#include <deque>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>

#include "core/scene_fixtures.h"
#include "gui_test_support.h"
#include "seampilot/core/project.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "seampilot/gui/capture_selector.h"
#include "seampilot/gui/image_view.h"
#include "seampilot/gui/path_dock.h"
#include "seampilot/gui/pipeline_dock.h"
#include "seampilot/gui/robot_panel.h"
#include "seampilot/gui/system_panel.h"

namespace seampilot::gui {
namespace {

using test::qPath;

constexpr double kJogMm = 50.0;  // the baseline the jog makes

// Stored images handed out in order, as a camera would give frames (called on a worker).
class StoredImages {
 public:
  void push(const std::filesystem::path& file) {
    std::lock_guard<std::mutex> lock(mutex_);
    files_.push_back(file);
  }
  MainWindow::FrameSource source() {
    return [this]() -> Result<cv::Mat> {
      std::lock_guard<std::mutex> lock(mutex_);
      if (files_.empty()) return Status::error("stored images: none left");
      const std::filesystem::path file = files_.front();
      files_.pop_front();
      cv::Mat image = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
      if (image.empty()) return Status::error(file.string() + ": cannot be read");
      return image;
    };
  }

 private:
  std::mutex mutex_;
  std::deque<std::filesystem::path> files_;
};

RobotConnectionSpec simulator() {
  RobotConnectionSpec spec;
  spec.kind = RobotConnectionSpec::Kind::kInProcessSimulator;
  spec.simulated_time = true;  // a ManualClock: jogs take no wall time
  spec.session.missed = {robot::MissedCycleKind::kZeroIncrement, 3};
  return spec;
}

class MovedCameraWindow : public test::GuiTest {
 protected:
  void SetUp() override {
    test::GuiTest::SetUp();
    dir_ = seampilot::test::tempDir();
    camera_rig_ = makeSyntheticStereoRig();
    std::filesystem::create_directories(dir_ / "rig");
    const Status written = writeStereoRig(dir_ / "rig", camera_rig_);
    ASSERT_TRUE(written) << written.message();
    flange_from_camera_ = syntheticFlangeFromCamera();
    ASSERT_TRUE(writeHandEye(dir_ / "handeye.yml", flange_from_camera_));
  }

  std::unique_ptr<MainWindow> window() {
    auto made = makeWindow();
    made->setCaptureFolder(qPath(dir_ / "captures"));
    made->setFrameSource(images_.source());
    made->captureSelector()->setSource(CaptureSource::kMovedCamera);
    return made;
  }

  static void connectRobot(MainWindow& window) {
    window.robotPanel()->connectTo(simulator());
    ASSERT_TRUE(test::waitFor([&] { return window.robotPanel()->isConnected(); }, 20000))
        << window.robotPanel()->statusText().toStdString();
    ASSERT_TRUE(window.robotPanel()->currentPose());
  }

  // The weld preset (three dark-line seams) in the world frame, 400 mm below the camera at the
  // first pose, centred between the two camera positions.
  void makeScene(const Isometry3& world_from_first_camera, const Eigen::Vector3d& baseline_world) {
    Isometry3 world_from_reference = world_from_first_camera;
    world_from_reference.translation() += 0.5 * baseline_world;
    SceneParameters parameters;
    scene_ = makePresetScene(parameters, world_from_reference);
    scene_.frame_description = "world";
    renderer_ = std::make_unique<SceneRenderer>(scene_);
    truth_ = computeGroundTruth(scene_);
  }

  std::filesystem::path render(const Isometry3& world_from_flange, const std::string& name) const {
    const Isometry3 camera_from_world = (world_from_flange * flange_from_camera_).inverse();
    const cv::Mat image = toGrey8(renderer_->render(camera_rig_.left, camera_from_world, RenderOptions()));
    const std::filesystem::path file = dir_ / name;
    EXPECT_TRUE(cv::imwrite(file.string(), image));
    return file;
  }

  // A ground-truth world point in the rectified view 1 (what the window shows on the left).
  cv::Point2d inView1(const MainWindow& window, const Isometry3& world_from_first, const Eigen::Vector3d& world) {
    const Eigen::Vector3d camera = (world_from_first * flange_from_camera_).inverse() * world;
    const Eigen::Vector2d pixel = camera_rig_.left.project(camera);
    return window.job().inputs().rectifier->rectifiedFromLeft({pixel.x(), pixel.y()});
  }

  // The jog axis (0..2) and sign that move the camera along its own +x (view 2 right of view 1).
  static std::pair<int, int> jogAlongCameraX(const Isometry3& world_from_camera) {
    const Eigen::Vector3d x = world_from_camera.linear().col(0);
    int axis = 0;
    x.cwiseAbs().maxCoeff(&axis);
    return {axis, x[axis] > 0 ? 1 : -1};
  }

  std::filesystem::path dir_;
  StereoRig camera_rig_;
  Isometry3 flange_from_camera_;
  Scene scene_;
  std::unique_ptr<SceneRenderer> renderer_;
  GroundTruth truth_;
  StoredImages images_;
};

void clickPixel(ImageView* view, QPointF pixel) {
  view->actualSize();
  view->zoomBy(2.0);
  view->centerOn(pixel);
  QTest::mouseClick(view->viewport(), Qt::LeftButton, Qt::NoModifier, view->viewportPointOf(pixel));
}

TEST_F(MovedCameraWindow, CaptureJogCaptureGivesThePathOfTheSynthesizedSeam) {
  auto win = window();
  ASSERT_TRUE(win->systemPanel()->loadRig(qPath(dir_ / "rig")));
  ASSERT_TRUE(win->systemPanel()->loadHandEye(qPath(dir_ / "handeye.yml")));
  connectRobot(*win);
  // The dark-line pipeline (one centre line per seam), as the pipeline dock's Load hands it over.
  const Pipeline dark_line =
      Pipeline::load(seampilot::test::sourceDir() / "config/pipelines/dark_line_centre.yml").value();
  Q_EMIT win->pipelineDock()->pipelineEdited(dark_line, QStringLiteral("Load dark_line_centre.yml"));
  ASSERT_EQ(win->job().pipeline.steps.size(), 3u) << win->lastError().toStdString();

  const Isometry3 first = *win->robotPanel()->currentPose();
  const Isometry3 first_camera = first * flange_from_camera_;
  const auto [axis, sign] = jogAlongCameraX(first_camera);
  Eigen::Vector3d baseline = Eigen::Vector3d::Zero();
  baseline[axis] = sign * kJogMm;
  makeScene(first_camera, baseline);

  // View 1: the Capture button, at the robot's pose.
  images_.push(render(first, "view1.png"));
  QPushButton* capture = win->captureSelector()->captureButton();
  EXPECT_EQ(capture->text(), QStringLiteral("Capture view 1"));
  QTest::mouseClick(capture, Qt::LeftButton);
  ASSERT_TRUE(test::waitIdle(*win));
  ASSERT_EQ(win->movedViewsCaptured(), 1) << win->lastError().toStdString();
  EXPECT_EQ(capture->text(), QStringLiteral("Capture view 2"));

  // Jog the camera sideways with the pad, then view 2 at the pose read back.
  win->robotPanel()->setJogStep(kJogMm, 1.0);
  QTest::mouseClick(win->robotPanel()->jogButton(axis, sign), Qt::LeftButton);
  ASSERT_TRUE(test::waitFor([&] { return !win->robotPanel()->isBusy(); }, 30000));
  ASSERT_TRUE(win->robotPanel()->lastOutcome().ok) << win->robotPanel()->lastOutcome().message.toStdString();
  const Isometry3 second = *win->robotPanel()->currentPose();
  EXPECT_NEAR((second.translation() - first.translation()).norm(), kJogMm, 0.05);
  images_.push(render(second, "view2.png"));
  QTest::mouseClick(capture, Qt::LeftButton);
  ASSERT_TRUE(test::waitIdle(*win));
  ASSERT_TRUE(win->movedCapture()) << win->lastError().toStdString();
  EXPECT_EQ(win->movedViewsCaptured(), 2);
  EXPECT_EQ(win->movedCapture()->world_from_flange_first.matrix(), first.matrix());
  EXPECT_EQ(win->movedCapture()->world_from_flange_second.matrix(), second.matrix());
  ASSERT_TRUE(win->job().pipelineComplete());
  EXPECT_NEAR(win->job().inputs().rig.stereo->baseline(), kJogMm, 0.05);
  EXPECT_TRUE(win->imageView()->sideBox()->isVisible());

  // Pick the arc (seam 3) by a click on its middle, in the rectified view 1.
  const SeamGroundTruth& arc = truth_.seams[2];
  const cv::Point2d click = inView1(*win, first, arc.points[arc.points.size() / 2]);
  clickPixel(win->imageView(), QPointF(click.x, click.y));
  ASSERT_EQ(win->job().seams().size(), 1u) << win->lastError().toStdString();
  win->pathDock()->setOutputFile(qPath(dir_ / "moved_path.txt"));
  ASSERT_TRUE(win->pathAndSave());
  ASSERT_TRUE(test::waitIdle(*win));
  ASSERT_EQ(win->results().size(), 1u) << win->lastError().toStdString();
  const SeamPath& path = win->results()[0];
  EXPECT_EQ(path.frame, "world");
  std::vector<Eigen::Vector3d> points;
  for (const PathPoint& p : path.points) points.push_back(p.position);
  const seampilot::test::ErrorStats error = seampilot::test::errorAgainst(points, arc);
  // A 0.1 px disparity error is 400^2 / (1000 * 50) * 0.1 = 0.32 mm in depth at this baseline:
  // the sub-pixel matching must do better than that on a noise-free pair.
  EXPECT_EQ(error.count, 100u);
  EXPECT_LT(error.rms, 0.25) << "max " << error.max;
  EXPECT_LT(error.max, 0.5);
  std::printf("moved camera, arc: %zu points, rms %.3f mm, max %.3f mm, baseline %.2f mm\n", error.count, error.rms,
              error.max, win->job().inputs().rig.stereo->baseline());

  // The project holds the mode, both views and both poses: reopened, it gives the same paths.
  const auto file = dir_ / "moved.seampilot";
  ASSERT_TRUE(win->saveProject(qPath(file)));
  auto saved = readProject(file);
  ASSERT_TRUE(saved) << saved.message();
  ASSERT_TRUE(saved->moved_camera);
  EXPECT_EQ(saved->moved_camera->world_from_flange_second.matrix(), second.matrix());
  EXPECT_TRUE(std::filesystem::exists(saved->files.left));
  EXPECT_TRUE(std::filesystem::exists(saved->files.right));
  auto reopened = makeWindow();
  ASSERT_TRUE(reopened->openProject(qPath(file)));
  ASSERT_TRUE(test::waitIdle(*reopened));
  ASSERT_TRUE(reopened->movedCapture()) << reopened->lastError().toStdString();
  EXPECT_EQ(reopened->captureSelector()->source(), CaptureSource::kMovedCamera);
  ASSERT_EQ(reopened->results().size(), 1u);
  ASSERT_TRUE(reopened->pathAndSave());
  ASSERT_TRUE(test::waitIdle(*reopened));
  ASSERT_EQ(reopened->results().size(), 1u) << reopened->lastError().toStdString();
  ASSERT_EQ(reopened->results()[0].points.size(), path.points.size());
  for (std::size_t i = 0; i < path.points.size(); ++i) {
    EXPECT_EQ(reopened->results()[0].points[i].position, path.points[i].position) << i;
  }
}

TEST_F(MovedCameraWindow, RefusalsAreMessagesThatChangeNothing) {
  auto win = window();
  ASSERT_TRUE(win->systemPanel()->loadRig(qPath(dir_ / "rig")));
  // No robot.
  EXPECT_FALSE(win->captureMovedView());
  EXPECT_TRUE(win->lastError().contains(QStringLiteral("connect the robot"))) << win->lastError().toStdString();
  EXPECT_EQ(win->movedViewsCaptured(), 0);
  EXPECT_FALSE(win->isBusy());
  // No hand-eye.
  connectRobot(*win);
  EXPECT_FALSE(win->captureMovedView());
  EXPECT_TRUE(win->lastError().contains(QStringLiteral("no hand-eye F_T_C"))) << win->lastError().toStdString();
  EXPECT_EQ(win->movedViewsCaptured(), 0);
  // No baseline: view 2 at the pose of view 1.
  ASSERT_TRUE(win->systemPanel()->loadHandEye(qPath(dir_ / "handeye.yml")));
  const Isometry3 first = *win->robotPanel()->currentPose();
  makeScene(first * flange_from_camera_, Eigen::Vector3d::Zero());
  images_.push(render(first, "view1.png"));
  ASSERT_TRUE(win->captureMovedView());
  ASSERT_TRUE(test::waitIdle(*win));
  ASSERT_EQ(win->movedViewsCaptured(), 1) << win->lastError().toStdString();
  images_.push(render(first, "view2.png"));
  EXPECT_FALSE(win->captureMovedView());
  EXPECT_TRUE(win->lastError().contains(QStringLiteral("below the minimum baseline of 1 mm")))
      << win->lastError().toStdString();
  EXPECT_FALSE(win->isBusy());
  EXPECT_EQ(win->movedViewsCaptured(), 1);  // view 1 is kept: jog, then capture view 2
  EXPECT_FALSE(win->job().hasInputs());
  EXPECT_FALSE(win->movedCapture());
  EXPECT_FALSE(win->saveProject(qPath(dir_ / "nothing.seampilot")));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "captures"));
}

}  // namespace
}  // namespace seampilot::gui

// The project format of the mode (core/project.h): mode, both views and both poses survive a
// write and a read bit for bit; older files load as before; bad entries are named.
namespace seampilot {
namespace {

std::string readAll(const std::filesystem::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

Project movedProject(const std::filesystem::path& dir) {
  Project project;
  project.files.mode = CaptureMode::kStereo;
  project.files.rig = dir / "camera";
  project.files.left = dir / "view1.png";
  project.files.right = dir / "view2.png";
  project.files.handeye = dir / "handeye.yml";
  MovedCameraCapture capture;
  capture.world_from_flange_first = syntheticWorldFromFlange();
  capture.world_from_flange_second =
      makeIsometry(Eigen::AngleAxisd(0.1234567, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
                   Eigen::Vector3d(1.0 / 3.0, -2.0 / 7.0, 640.123456789)) *
      capture.world_from_flange_first;
  project.moved_camera = capture;
  return project;
}

TEST(MovedCameraProject, ModeViewsAndPosesRoundTripExactly) {
  const auto dir = seampilot::test::tempDir();
  const Project project = movedProject(dir);
  const auto file = dir / "moved.seampilot";
  ASSERT_TRUE(writeProject(file, project));
  const std::string text = readAll(file);
  EXPECT_NE(text.find("capture_mode: moved_camera"), std::string::npos);
  EXPECT_EQ(text.find("flange:"), std::string::npos);
  auto read = readProject(file);
  ASSERT_TRUE(read) << read.message();
  EXPECT_EQ(read->files.mode, CaptureMode::kStereo);
  EXPECT_EQ(read->files.left, project.files.left);
  EXPECT_EQ(read->files.right, project.files.right);
  EXPECT_EQ(read->files.handeye, project.files.handeye);
  EXPECT_TRUE(read->files.flange.empty());
  ASSERT_TRUE(read->moved_camera);
  EXPECT_EQ(read->moved_camera->world_from_flange_first.matrix(),
            project.moved_camera->world_from_flange_first.matrix());
  EXPECT_EQ(read->moved_camera->world_from_flange_second.matrix(),
            project.moved_camera->world_from_flange_second.matrix());
  auto again = projectToYaml(file, *read);
  ASSERT_TRUE(again);
  EXPECT_EQ(*again, text);
}

TEST(MovedCameraProject, OlderProjectsLoadWithoutTheMode) {
  auto sample = readProject(seampilot::test::sourceDir() / "resources/samples/sample.seampilot");
  ASSERT_TRUE(sample) << sample.message();
  EXPECT_FALSE(sample->moved_camera);
  EXPECT_EQ(sample->files.mode, CaptureMode::kPsvs);
  EXPECT_FALSE(sample->files.flange.empty());
}

TEST(MovedCameraProject, BadEntriesAreNamedAndNothingIsWrittenWithoutAHandEye) {
  const auto dir = seampilot::test::tempDir();
  const auto file = dir / "moved.seampilot";
  ASSERT_TRUE(writeProject(file, movedProject(dir)));
  const std::string good = readAll(file);
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& expected) {
    std::string text = good;
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    const auto broken = dir / "broken.seampilot";
    std::ofstream(broken) << text;
    auto read = readProject(broken);
    ASSERT_FALSE(read) << expected;
    EXPECT_NE(read.message().find(expected), std::string::npos) << read.message();
  };
  expect_error("moved_camera:", "moved_kamera:", "key 'moved_camera': missing (the two flange poses)");
  expect_error("world_from_flange_second: [", "world_from_flange_second: [ 1., 2., ",
               "key 'moved_camera.world_from_flange_second': must hold 16 numbers (a 4x4 pose) (got 18)");
  // A digit in front of the first entry: R(0, 0) becomes > 1.
  expect_error("world_from_flange_first: [ ", "world_from_flange_first: [ 5",
               "key 'moved_camera.world_from_flange_first': rotation is not orthonormal");
  expect_error("handeye:", "hand_eye:", "key 'handeye': a moved_camera project needs its hand-eye F_T_C");

  Project no_hand_eye = movedProject(dir);
  no_hand_eye.files.handeye.clear();
  const auto refused = dir / "refused.seampilot";
  const Status status = writeProject(refused, no_hand_eye);
  ASSERT_FALSE(status);
  EXPECT_NE(status.message().find("needs its hand-eye file; nothing written"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(refused));
}

}  // namespace
}  // namespace seampilot
