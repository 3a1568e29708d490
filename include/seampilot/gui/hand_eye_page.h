// The calibration dialog's hand-eye page (eye in hand F_T_C; docs/calibration.md "Hand-eye" and
// "GUI"): inputs as `seampilot-cli calibrate handeye` takes them (a samples / pose file of
// W_T_F with its images or detections, optional images assigned to the samples in order, the
// camera file, the board). Loading the samples shows the pose-diversity score and its warnings
// before any solve; the solve (detection where needed, the five cv::calibrateHandEye methods,
// the joint refinement) runs on the worker; the methods side by side in a table, the per-pose
// residuals (mm and degrees) as a chart, the verdict; Save writes handeye.yml, report.json,
// report.txt and samples/ (images + samples.yml with the detections: re-solvable later).
// The Collect group takes samples from the robot inside the dialog: the embedding code hands in
// a pose source (W_T_F) and a frame source; each capture detects the board, writes the image
// and samples.yml into the collect folder and rescores the poses at once.
#pragma once

#include <filesystem>
#include <functional>
#include <opencv2/core/mat.hpp>
#include <optional>

#include "seampilot/core/calibration.h"
#include "seampilot/core/hand_eye.h"
#include "seampilot/gui/calibration_page.h"

class QChartView;
class QGroupBox;
class QLabel;
class QLineEdit;
class QListWidget;
class QTableWidget;

namespace seampilot::gui {

CalibrationQuality judgeHandEye(const seampilot::HandEyeResult& result);

class HandEyePage : public CalibrationPage {
  Q_OBJECT

 public:
  explicit HandEyePage(QWidget* parent = nullptr);

  void setSamplesFile(const QString& file);
  // Image files or patterns given to the samples in order (for a pose file with poses only);
  // empty: the images named in the samples file.
  void setImages(const QStringList& images);
  void setCameraFile(const QString& file);
  void setBoard(const QString& spec);  // empty: the samples file's board

  // Reads the samples file and shows the pose-diversity score and warnings (no solve). False
  // with the reader's message (naming the file and key) when it cannot be read.
  bool loadSamples();
  [[nodiscard]] const seampilot::PoseDiversity* diversity() const;
  [[nodiscard]] QString diversityText() const;

  // Collecting from the robot, when "Capture sample" is pressed: the flange pose now, on the
  // GUI thread (nullopt: none, e.g. the robot is not connected), then one camera frame, on a
  // worker thread while the GUI keeps serving events (empty: none). Either source empty: the
  // Collect group is disabled.
  using PoseSource = std::function<std::optional<seampilot::Isometry3>()>;
  using FrameSource = std::function<cv::Mat()>;
  void setSampleSources(PoseSource world_from_flange, FrameSource grab_frame);
  // The folder the captured images and samples.yml are written to (a samples.yml already there
  // is continued).
  void setCollectFolder(const QString& dir);
  // Grabs a frame and the current W_T_F, detects the board (the Board field, else the
  // collection's board), writes the image and samples.yml, makes that file the page's samples
  // file and shows the new diversity score. False with a message, nothing added, when a source
  // gives nothing, the board is not found or a file cannot be written.
  bool captureSample();
  // Drops the last collected sample (and its image file) and rescores.
  bool removeLastSample();
  [[nodiscard]] int collectedCount() const { return static_cast<int>(collected_.samples.size()); }
  [[nodiscard]] QGroupBox* collectGroup() const { return collect_box_; }

  bool save(const QString& dir) override;
  [[nodiscard]] bool hasResult() const override { return result_.has_value(); }
  [[nodiscard]] const seampilot::HandEyeResult* result() const { return result_ ? &*result_ : nullptr; }

 protected:
  Job prepare() override;
  bool accept(PageOutcomePtr outcome) override;

 private:
  void showDiversity(const seampilot::PoseDiversity& diversity, int samples_with_points, int sample_count);
  void showResult();
  void updateChart();
  void updateCollectEnabled();
  void showCollected();
  Status writeCollected();

  std::optional<seampilot::PoseDiversity> diversity_;
  std::optional<seampilot::HandEyeResult> result_;
  seampilot::HandEyeSampleSet solved_samples_;  // absolute image paths, detections filled in

  PoseSource pose_source_;
  FrameSource frame_source_;
  seampilot::HandEyeSampleSet collected_;  // image names relative to collect_dir_
  std::filesystem::path collect_dir_;
  bool grabbing_ = false;  // a frame is being read (captureSample)

  QLineEdit* samples_edit_ = nullptr;
  QLineEdit* images_edit_ = nullptr;
  QLineEdit* camera_edit_ = nullptr;
  QLineEdit* board_edit_ = nullptr;
  QLabel* diversity_label_ = nullptr;
  QTableWidget* methods_ = nullptr;
  QChartView* chart_view_ = nullptr;
  QLabel* summary_ = nullptr;
  QGroupBox* collect_box_ = nullptr;
  QLineEdit* collect_edit_ = nullptr;
  QListWidget* collected_list_ = nullptr;
};

}  // namespace seampilot::gui
