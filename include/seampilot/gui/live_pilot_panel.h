// The "Live pilot" panel of the main window (seed 001 §4; issue 7 §6): the live view
// (LiveView: the left image with the targets, the gravity and horizon indicators, the
// disparity inset) and its controls:
//   - the source (two cameras, one PSVS camera, two video files, left/right image
//     sequences for replay), the rig folder, start/stop, the measured frame rate, the
//     recorder (on/off, folder);
//   - the processing: BT-DP or StereoSGBM disparity (the five BT parameters, every Nth frame,
//     the depth at the view centre), the accelerometer (serial line, recorded file,
//     simulated), the grasp distance;
//   - the targets table (number, state/colour, distance, 3D position with sigma in robot
//     coordinates: world = flange.yml x handeye.yml of the System panel when both are
//     loaded, the flange frame with only the hand-eye, else the left camera frame);
//   - the remote cockpit (CockpitServer): start/stop, port, interface, token, rate, quality, URL.
//
// A worker thread owned by the panel grabs the pairs, tracks, computes the disparity and
// draws; it hands the annotated frames straight to LiveView (thread-safe, timer-coalesced)
// and a snapshot of the results to the panel, which a GUI timer reads. The GUI thread never
// waits for a camera: clicks are queued to the worker, stop() only joins a thread that
// checks its stop flag between frames. A camera that cannot be opened or is lost is a
// message and a retry every second; a replay source that cannot be opened is a message.
#pragma once

#include <QPointF>
#include <QString>
#include <QWidget>
#include <memory>
#include <optional>
#include <vector>

#include "seampilot/core/bt_stereo.h"
#include "seampilot/core/disparity.h"
#include "seampilot/core/stereo_tracker.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;
class QSplitter;
class QTableWidget;
class QTimer;

namespace seampilot::gui {

class CockpitServer;
class LiveView;
class SystemPanel;

// What the panel's widgets hold (the tests and the widgets fill the same struct).
struct LivePilotOptions {
  enum class Source { kTwoCameras, kPsvsCamera, kVideoFiles, kImageSequences };
  enum class Gravity { kNone, kSerial, kFile, kSimulated };

  Source source = Source::kTwoCameras;
  // Camera index or device path (/dev/video0), video file, image folder or pattern
  // (left_%06d.png) as parseSourceSpec() reads them. `right` is unused for a PSVS camera.
  QString left = QStringLiteral("0");
  QString right = QStringLiteral("1");
  // intrinsics.yml + extrinsics.yml (two views) or psvs.yml (PSVS); empty: the System panel's rig.
  QString rig_dir;
  double replay_fps = 15.0;  // pace of a file or sequence replay; 0 = as fast as it decodes
  bool record = false;
  QString record_dir;  // <dir>/left, <dir>/right (PairRecorder)

  bool disparity = true;
  DisparityMethod method = DisparityMethod::kBirchfieldTomasi;
  BtStereoParameters bt;    // the five BT parameters are editable; the extensions keep their defaults
  int disparity_every = 2;  // compute on every Nth frame (the disparity costs more than the tracker)

  Gravity gravity = Gravity::kNone;
  QString gravity_location;  // serial port or recorded file
  int gravity_baud = 9600;

  double grasp_distance_mm = 1000.0;  // nearer targets are blue (applied at start)
  // Where a new target's stereo match is searched first: the rig's offset at this distance,
  // +-10 px (TrackerOptions::nominal_distance_mm; applied at start).
  double expected_distance_mm = 1000.0;
};

class LivePilotPanel : public QWidget {
  Q_OBJECT

 public:
  // `system` (may be null) supplies the default rig and the hand-eye / flange poses.
  explicit LivePilotPanel(SystemPanel* system = nullptr, QWidget* parent = nullptr);
  ~LivePilotPanel() override;  // stops the worker and the cockpit

  [[nodiscard]] LivePilotOptions options() const;  // from the widgets
  void setOptions(const LivePilotOptions& options);

  // Starts the worker. False (message shown) when the options or the rig are unusable;
  // camera problems come later, as messages, while the worker retries.
  bool start();
  void stop();  // joins the worker; the last frame stays in the view
  [[nodiscard]] bool isRunning() const;
  // A click in image pixels of the left view: adds or releases a target (queued to the worker).
  void clickImage(QPointF image_pixel);

  // What the panel shows (GUI thread; refreshed from the worker every 50 ms).
  [[nodiscard]] const QString& message() const { return message_; }
  [[nodiscard]] const std::vector<Target>& targets() const { return targets_; }
  [[nodiscard]] const QString& robotFrame() const { return robot_frame_; }
  [[nodiscard]] long long framesProcessed() const { return frames_; }
  [[nodiscard]] bool endOfReplay() const { return end_of_replay_; }
  [[nodiscard]] double frameRate() const { return frame_rate_; }
  [[nodiscard]] long long disparityFrames() const { return disparity_frames_; }
  [[nodiscard]] std::optional<double> centreDepthMm() const { return centre_depth_mm_; }
  [[nodiscard]] long long framesRecorded() const { return recorded_; }

  // The remote cockpit, with the panel's port / interface / token / rate / quality.
  bool startCockpit();
  void stopCockpit();
  [[nodiscard]] QString cockpitUrl() const;  // empty when not listening
  [[nodiscard]] CockpitServer* cockpit() const { return cockpit_; }

  [[nodiscard]] LiveView* view() const { return view_; }
  [[nodiscard]] QTableWidget* targetTable() const { return table_; }

 Q_SIGNALS:
  void messageChanged(const QString& message);

 protected:
  void resizeEvent(QResizeEvent* event) override;

 private:
  class Worker;
  void buildUi();
  void refresh();  // GUI timer: the worker's snapshot into the widgets and the cockpit
  void refreshTargetTable();
  void updateSourceFields();
  void pushDisparitySettings();
  void pushRecorderSettings();
  void setMessage(const QString& message);
  void setRunningUi(bool running);
  void refreshRigDefault();

  SystemPanel* system_ = nullptr;
  std::unique_ptr<Worker> worker_;
  CockpitServer* cockpit_ = nullptr;
  QTimer* refresh_timer_ = nullptr;

  QString message_;
  std::vector<Target> targets_;
  QString robot_frame_;
  long long frames_ = 0;
  long long snapshot_serial_ = -1;
  long long published_serial_ = -1;
  long long disparity_frames_ = 0;
  long long recorded_ = 0;
  bool end_of_replay_ = false;
  double frame_rate_ = 0.0;
  std::optional<double> centre_depth_mm_;
  qint64 last_publish_ms_ = 0;
  bool rig_dir_edited_ = false;

  QSplitter* splitter_ = nullptr;
  LiveView* view_ = nullptr;
  QComboBox* source_kind_ = nullptr;
  QLineEdit* left_ = nullptr;
  QLineEdit* right_ = nullptr;
  QLabel* right_label_ = nullptr;
  QLineEdit* rig_dir_ = nullptr;
  QDoubleSpinBox* replay_fps_ = nullptr;
  QCheckBox* record_ = nullptr;
  QLineEdit* record_dir_ = nullptr;
  QPushButton* start_ = nullptr;
  QPushButton* stop_ = nullptr;
  QLabel* status_label_ = nullptr;
  QLabel* rate_label_ = nullptr;

  QCheckBox* disparity_ = nullptr;
  QComboBox* method_ = nullptr;
  QSpinBox* max_disparity_ = nullptr;
  QSpinBox* occlusion_penalty_ = nullptr;
  QSpinBox* match_reward_ = nullptr;
  QSpinBox* reliability_threshold_ = nullptr;
  QSpinBox* reliability_buffer_ = nullptr;
  QSpinBox* disparity_every_ = nullptr;
  QLabel* centre_label_ = nullptr;
  QComboBox* gravity_ = nullptr;
  QLineEdit* gravity_location_ = nullptr;
  QSpinBox* gravity_baud_ = nullptr;
  QDoubleSpinBox* grasp_ = nullptr;
  QDoubleSpinBox* expected_distance_ = nullptr;

  QLabel* frame_label_ = nullptr;
  QTableWidget* table_ = nullptr;

  QPushButton* cockpit_start_ = nullptr;
  QPushButton* cockpit_stop_ = nullptr;
  QSpinBox* cockpit_port_ = nullptr;
  QComboBox* cockpit_interface_ = nullptr;
  QLineEdit* cockpit_token_ = nullptr;
  QDoubleSpinBox* cockpit_fps_ = nullptr;
  QSpinBox* cockpit_quality_ = nullptr;
  QLabel* cockpit_url_ = nullptr;
};

}  // namespace seampilot::gui
