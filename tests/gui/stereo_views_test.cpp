// A two-camera project in the main window (offscreen): the Left / Right / Both box of the
// image view shows the rectified right view, with each seam's matched points after the
// correspondence lying on the synthesized seam's right-view image; picking stays on the left.
// A stereo project saved and reopened gives identical paths (seams are saved as their pixels in
// the rectified left view, the view they are picked on). Writes the user guide's Both-view
// screenshot into SEAMPILOT_SCREENSHOT_DIR when set.
#include <QComboBox>
#include <QDir>
#include <QPushButton>
#include <QTableWidget>
#include <QTest>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "gui_test_support.h"
#include "seampilot/core/project.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/scene_synth.h"
#include "seampilot/gui/capture_selector.h"
#include "seampilot/gui/image_view.h"
#include "seampilot/gui/path_dock.h"
#include "seampilot/gui/qt_utils.h"

namespace seampilot::gui {
namespace {

using test::qPath;
using test::samplesDir;

std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Distance (px) from `point` to the polyline through `line`.
double distanceToPolyline(const cv::Point2d& point, const std::vector<cv::Point2d>& line) {
  double best = 1e18;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const cv::Point2d a = line[i], ab = line[i + 1] - line[i];
    const double length2 = ab.dot(ab);
    const double t = length2 > 0 ? std::clamp((point - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
    best = std::min(best, cv::norm(point - (a + t * ab)));
  }
  return best;
}

class StereoViews : public test::GuiTest {
 protected:
  void SetUp() override {
    test::GuiTest::SetUp();
    const auto stereo = samplesDir() / "stereo";
    rig_ = readStereoRig(stereo).value();
    truth_ = readGroundTruth(stereo / "ground_truth.yml").value();
    Project project;
    project.files.mode = CaptureMode::kStereo;
    project.files.rig = stereo;
    project.files.left = stereo / "left.png";
    project.files.right = stereo / "right.png";
    project.pipeline = Pipeline::load(seampilot::test::sourceDir() / "config/pipelines/dark_line_centre.yml").value();
    project_file_ = seampilot::test::tempDir() / "stereo.seampilot";
    ASSERT_TRUE(writeProject(project_file_, project));
  }

  std::unique_ptr<MainWindow> openStereo() {
    auto window = makeWindow();
    EXPECT_TRUE(window->openProject(qPath(project_file_)));
    EXPECT_TRUE(test::waitIdle(*window));
    EXPECT_TRUE(window->job().pipelineComplete()) << window->lastError().toStdString();
    return window;
  }

  // Ground-truth seam `index` (left camera frame) in the rectified left or right view.
  std::vector<cv::Point2d> truthInView(const MainWindow& window, std::size_t index, bool right) const {
    std::vector<cv::Point2d> pixels;
    const StereoRectifier& rectifier = *window.job().inputs().rectifier;
    for (const Eigen::Vector3d& point : truth_.seams[index].points) {
      if (right) {
        const Eigen::Vector2d p = rig_.right.project(rig_.right_from_left * point);
        pixels.push_back(rectifier.rectifiedFromRight({p.x(), p.y()}));
      } else {
        const Eigen::Vector2d p = rig_.left.project(point);
        pixels.push_back(rectifier.rectifiedFromLeft({p.x(), p.y()}));
      }
    }
    return pixels;
  }

  cv::Point2d middleOf(const MainWindow& window, std::size_t index) const {
    const auto pixels = truthInView(window, index, false);
    return pixels[pixels.size() / 2];
  }

  StereoRig rig_;
  GroundTruth truth_;
  std::filesystem::path project_file_;
};

// A click at a scene position, at 2x zoom centred on it.
void clickScene(ImageView* view, QPointF scene_point) {
  view->actualSize();
  view->zoomBy(2.0);
  view->centerOn(scene_point);
  QTest::mouseClick(view->viewport(), Qt::LeftButton, Qt::NoModifier, view->mapFromScene(scene_point));
}

QPointF centreOf(cv::Point2d pixel) {
  return {pixel.x + 0.5, pixel.y + 0.5};
}

TEST_F(StereoViews, RightViewShowsTheMatchedPointsOnTheRightSeam) {
  auto window = openStereo();
  ImageView* view = window->imageView();
  QComboBox* side = view->sideBox();
  ASSERT_TRUE(side->isVisible());
  EXPECT_EQ(view->side(), ViewSide::kLeft);
  EXPECT_TRUE(view->leftImageShown());
  EXPECT_FALSE(view->otherImageShown());

  // Right: the rectified right view of the current (last) step, alone.
  side->setCurrentIndex(side->findData(static_cast<int>(ViewSide::kRight)));
  EXPECT_EQ(view->side(), ViewSide::kRight);
  EXPECT_TRUE(view->otherImageShown());
  EXPECT_FALSE(view->leftImageShown());
  EXPECT_EQ(view->otherImage(), qImageFromMat(window->job().outputs().other.back()));
  EXPECT_NE(view->otherImage(), view->image());
  // Picking stays on the left: a click here picks nothing.
  const cv::Point2d straight = middleOf(*window, 0), arc = middleOf(*window, 2);
  clickScene(view, view->sceneOfOther(centreOf(straight)));
  EXPECT_EQ(window->job().seams().size(), 0u);

  // Both: side by side; a click on the right half picks nothing, on the left half it picks.
  side->setCurrentIndex(side->findData(static_cast<int>(ViewSide::kBoth)));
  EXPECT_TRUE(view->otherImageShown());
  EXPECT_TRUE(view->leftImageShown());
  EXPECT_GE(view->sceneOfOther({0, 0}).x(), view->image().width());
  clickScene(view, view->sceneOfOther(centreOf(straight)));
  EXPECT_EQ(window->job().seams().size(), 0u);
  clickScene(view, centreOf(straight));
  clickScene(view, centreOf(arc));
  ASSERT_EQ(window->job().seams().size(), 2u) << window->lastError().toStdString();

  window->pathDock()->setOutputFile(qPath(seampilot::test::tempDir() / "stereo_path.txt"));
  ASSERT_TRUE(window->pathAndSave());
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_EQ(window->results().size(), 2u) << window->lastError().toStdString();
  const auto& matched = view->otherSeamPixels();
  ASSERT_EQ(matched.size(), 2u);
  const std::size_t truth_index[2] = {0, 2};
  for (std::size_t seam = 0; seam < 2; ++seam) {
    const auto line = truthInView(*window, truth_index[seam], true);
    ASSERT_GT(matched[seam].size(), 50u) << seam;
    double worst = 0, sum = 0;
    for (const cv::Point& p : matched[seam]) {
      const double d = distanceToPolyline(cv::Point2d(p), line);
      worst = std::max(worst, d);
      sum += d;
    }
    // Integer pixels of a 1 px centre line (rounding alone is up to 0.71 px): on average within
    // half a pixel of the true curve's image, none farther than 1.5 px.
    EXPECT_LT(sum / static_cast<double>(matched[seam].size()), 0.5) << "seam " << seam;
    EXPECT_LT(worst, 1.5) << "seam " << seam;
    double path_worst = 0;
    for (const PathPoint& point : window->results()[seam].points)
      path_worst = std::max(path_worst, distanceToPolyline(point.other_pixel, line));
    EXPECT_LT(path_worst, 1.0) << "seam " << seam;
    std::printf("right view, seam %zu: %zu matched pixels, mean %.3f px, max %.3f px; path points max %.3f px\n", seam,
                matched[seam].size(), sum / static_cast<double>(matched[seam].size()), worst, path_worst);
  }

  // The user guide's picture: both views with the matched points and the path.
  view->fitToWindow();
  QTest::qWait(50);
  const QImage shot = window->grab().toImage();
  ASSERT_FALSE(shot.isNull());
  const auto file = seampilot::test::tempDir() / "stereo_both_views.png";
  ASSERT_TRUE(shot.save(qPath(file)));
  const QByteArray extra = qgetenv("SEAMPILOT_SCREENSHOT_DIR");
  if (!extra.isEmpty()) {
    const QString dir = QString::fromLocal8Bit(extra);
    QDir().mkpath(dir);
    ASSERT_TRUE(shot.save(QDir(dir).filePath(QStringLiteral("stereo_both_views.png"))));
  }
}

TEST_F(StereoViews, SavedAndReopenedStereoProjectGivesIdenticalPaths) {
  auto window = openStereo();
  ASSERT_TRUE(window->pickSeed(QPoint(cvRound(middleOf(*window, 0).x), cvRound(middleOf(*window, 0).y))));
  ASSERT_TRUE(window->pickSeed(QPoint(cvRound(middleOf(*window, 1).x), cvRound(middleOf(*window, 1).y))));
  ASSERT_EQ(window->job().seams().size(), 2u) << window->lastError().toStdString();
  window->pathDock()->setOutputFile(qPath(seampilot::test::tempDir() / "first_path.txt"));
  ASSERT_TRUE(window->pathAndSave());
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_EQ(window->results().size(), 2u) << window->lastError().toStdString();
  const auto file = seampilot::test::tempDir() / "picked.seampilot";
  ASSERT_TRUE(window->saveProject(qPath(file)));
  // Stereo seams are saved as their pixels on the rectified left view (a click there is not an
  // input-image pick, so no pick is stored that addPick() would map again).
  auto saved = readProject(file);
  ASSERT_TRUE(saved) << saved.message();
  ASSERT_EQ(saved->seams.size(), 2u);
  for (const ProjectSeam& seam : saved->seams) {
    EXPECT_FALSE(seam.pick);
    EXPECT_EQ(seam.pixels, window->job().seams().find(seam.id)->pixels);
  }
  EXPECT_EQ(saved->seam_image_size, cv::Size(window->job().inputs().reference_image.size()));

  auto reopened = makeWindow();
  ASSERT_TRUE(reopened->openProject(qPath(file)));
  ASSERT_TRUE(test::waitIdle(*reopened));
  ASSERT_EQ(reopened->results().size(), 2u) << reopened->lastError().toStdString();
  reopened->pathDock()->setOutputFile(qPath(seampilot::test::tempDir() / "second_path.txt"));
  ASSERT_TRUE(reopened->pathAndSave());
  ASSERT_TRUE(test::waitIdle(*reopened));
  ASSERT_EQ(reopened->results().size(), 2u) << reopened->lastError().toStdString();
  for (std::size_t seam = 0; seam < 2; ++seam) {
    const auto& before = window->results()[seam].points;
    const auto& after = reopened->results()[seam].points;
    ASSERT_EQ(after.size(), before.size());
    for (std::size_t i = 0; i < before.size(); ++i) {
      EXPECT_EQ(after[i].position, before[i].position) << seam << " " << i;
      EXPECT_EQ(after[i].reference_pixel, before[i].reference_pixel) << seam << " " << i;
      EXPECT_EQ(after[i].other_pixel, before[i].other_pixel) << seam << " " << i;
    }
  }
  EXPECT_EQ(readText(seampilot::test::tempDir() / "second_path.txt"),
            readText(seampilot::test::tempDir() / "first_path.txt"));
  const auto again = seampilot::test::tempDir() / "again.seampilot";
  ASSERT_TRUE(reopened->saveProject(qPath(again)));
  EXPECT_EQ(readText(again), readText(file));
}

// Two cameras: the captured frames are written beside the project and the project points at
// them, so that saving and reopening reproduces the captured session, not the files opened before.
TEST_F(StereoViews, CapturedFramesAreKeptAndTheSavedProjectReopensThem) {
  auto window = openStereo();
  const auto stereo = samplesDir() / "stereo";
  cv::Mat left = cv::imread((stereo / "left.png").string(), cv::IMREAD_UNCHANGED);
  cv::Mat right = cv::imread((stereo / "right.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(left.empty());
  // Frames unlike the opened files: the scene a little darker.
  left = left * 0.8;
  right = right * 0.8;
  int grabs = 0;
  window->setFrameSource([&]() -> Result<cv::Mat> { return (grabs++ % 2 == 0 ? left : right).clone(); });
  const auto captures = seampilot::test::tempDir() / "captures";
  window->setCaptureFolder(qPath(captures));
  const cv::Mat before = window->job().inputs().reference_image.clone();
  window->captureSelector()->setSource(CaptureSource::kTwoCameras);
  QTest::mouseClick(window->captureSelector()->captureButton(), Qt::LeftButton);
  ASSERT_TRUE(test::waitIdle(*window));
  ASSERT_TRUE(window->job().pipelineComplete()) << window->lastError().toStdString();
  EXPECT_EQ(grabs, 2);
  const cv::Mat captured = window->job().inputs().reference_image.clone();
  EXPECT_GT(cv::norm(captured, before, cv::NORM_INF), 0.0);

  const auto saved = seampilot::test::tempDir() / "captured.seampilot";
  ASSERT_TRUE(window->saveProject(qPath(saved))) << window->lastError().toStdString();
  const Project project = readProject(saved).value();
  EXPECT_EQ(project.files.left.parent_path(), captures);
  EXPECT_EQ(project.files.right.parent_path(), captures);
  EXPECT_EQ(cv::norm(cv::imread(project.files.left.string(), cv::IMREAD_UNCHANGED), left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(cv::imread(project.files.right.string(), cv::IMREAD_UNCHANGED), right, cv::NORM_INF), 0.0);

  auto reopened = makeWindow();
  ASSERT_TRUE(reopened->openProject(qPath(saved)));
  ASSERT_TRUE(test::waitIdle(*reopened));
  EXPECT_EQ(cv::norm(reopened->job().inputs().reference_image, captured, cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace seampilot::gui
