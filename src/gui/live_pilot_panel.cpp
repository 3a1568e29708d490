#include "seampilot/gui/live_pilot_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDateTime>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QHostAddress>
#include <QLabel>
#include <QLineEdit>
#include <QNetworkInterface>
#include <QPushButton>
#include <QRandomGenerator>
#include <QResizeEvent>
#include <QSpinBox>
#include <QSplitter>
#include <QTabWidget>
#include <QTableWidget>
#include <QTimer>
#include <QToolButton>
#include <QVBoxLayout>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "cockpit_server.h"
#include "live_view.h"
#include "seampilot/core/capture.h"
#include "seampilot/core/gravity.h"
#include "seampilot/core/psvs.h"
#include "seampilot/core/rectification.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/transform.h"
#include "seampilot/gui/system_panel.h"
#include "seampilot/robot/transport.h"

namespace seampilot::gui {

namespace {

using namespace std::chrono_literals;

QString qs(const std::string& text) {
  return QString::fromStdString(text);
}

// The horizon needs a camera: the PSVS real camera from psvs.yml, else a nominal one
// (focal length = image width, centred) so the dial still shows.
PinholeCamera nominalCamera(const cv::Size& size) {
  PinholeCamera camera;
  camera.width = size.width;
  camera.height = size.height;
  camera.fx = camera.fy = size.width;
  camera.cx = 0.5 * (size.width - 1);
  camera.cy = 0.5 * (size.height - 1);
  return camera;
}

cv::Mat toBgr(const cv::Mat& image) {
  cv::Mat bgr;
  if (image.channels() == 1) {
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  } else {
    bgr = image.clone();
  }
  return bgr;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// The capture + processing thread. Everything but the queues and the snapshot is touched
// by the worker thread only.
class LivePilotPanel::Worker {
 public:
  struct Setup {
    LivePilotOptions options;
    std::optional<StereoRig> rig;              // two views
    std::optional<PinholeCamera> psvs_camera;  // PSVS: the real camera (psvs.yml), else nominal
    Isometry3 robot_from_camera = Isometry3::Identity();
    std::unique_ptr<FrameSource> left, right;  // right null: PSVS
    bool live = false;
    std::unique_ptr<AccelerometerSource> accelerometer;  // file or simulated
    std::string serial_port;                             // serial accelerometer
    int serial_baud = 9600;
  };

  struct Snapshot {
    long long serial = 0;
    QString message;
    std::vector<Target> targets;
    cv::Mat annotated;  // newest annotated left view (a fresh Mat per frame: shared, never written again)
    long long frames = 0;
    long long frame_index = -1;
    double frame_rate = 0.0;
    bool end_of_replay = false;
    long long disparity_frames = 0;
    std::optional<double> centre_depth_mm;
    long long recorded = 0;
  };

  struct DisparitySettings {
    bool enabled = true;
    DisparityMethod method = DisparityMethod::kBirchfieldTomasi;
    BtStereoParameters bt;
    int every = 2;
  };

  Worker(Setup setup, LiveView* view) : setup_(std::move(setup)), view_(view) {
    const RetryPolicy retry{1, 200ms};
    if (setup_.right) {
      capture_ = std::make_unique<StereoCapture>(std::move(setup_.left), std::move(setup_.right), retry);
    } else {
      capture_ = std::make_unique<StereoCapture>(std::move(setup_.left), retry);
    }
    capture_->setSleeper([this](std::chrono::milliseconds delay) { sleepUnlessStopped(delay); });
    const LivePilotOptions& o = setup_.options;
    disparity_ = {o.disparity, o.method, o.bt, std::max(1, o.disparity_every)};
    recording_ = o.record;
    record_dir_ = o.record_dir.toStdString();
  }
  ~Worker() { stop(); }
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  void start() {
    thread_ = std::thread([this] { run(); });
  }
  void stop() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
  }
  void click(const cv::Point2d& pixel) {
    {
      std::lock_guard lock(mutex_);
      clicks_.push_back(pixel);
    }
    wake_.notify_all();
  }
  void setDisparity(const DisparitySettings& settings) {
    std::lock_guard lock(mutex_);
    disparity_ = settings;
    disparity_changed_ = true;
  }
  void setRecording(bool on, const std::string& folder) {
    std::lock_guard lock(mutex_);
    recording_ = on;
    record_dir_ = folder;
    recording_changed_ = true;
  }
  [[nodiscard]] Snapshot snapshot() const {
    std::lock_guard lock(snapshot_mutex_);
    return snapshot_;
  }

 private:
  bool stopping() {
    std::lock_guard lock(mutex_);
    return stop_;
  }
  void sleepUnlessStopped(std::chrono::steady_clock::duration delay) {
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, delay, [this] { return stop_; });
  }
  void waitForClickOrStop(std::chrono::milliseconds delay) {
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, delay, [this] { return stop_ || !clicks_.empty(); });
  }
  template <typename Fn>
  void updateSnapshot(Fn&& fn) {
    std::lock_guard lock(snapshot_mutex_);
    fn(snapshot_);
    ++snapshot_.serial;
  }
  void post(const std::string& message) {
    updateSnapshot([&](Snapshot& s) { s.message = qs(message); });
  }

  void run() {
    post("opening " + capture_->describe());
    openSerialAccelerometer();
    bool open = false;
    bool held = false;  // end of the replay, or nothing to grab: keep the last frame, still take clicks
    auto next_due = std::chrono::steady_clock::now();
    while (!stopping()) {
      if (held) {
        waitForClickOrStop(100ms);
        if (applyClicks() && !last_left_.empty()) draw(last_left_);
        applyDisparityChange();
        continue;
      }
      if (!open) {
        const Status status = capture_->open();
        if (status) {
          open = true;
          post("running: " + capture_->describe());
          next_due = std::chrono::steady_clock::now();
          continue;
        }
        if (setup_.live) {
          post(status.message() + " - retrying every second");
          sleepUnlessStopped(1s);
        } else {
          post(status.message() + " - nothing to replay");
          held = true;
        }
        continue;
      }
      Result<StereoFrame> frame = capture_->grab();
      if (!frame) {
        if (capture_->endOfStream()) {
          held = true;
          updateSnapshot([&](Snapshot& s) {
            s.end_of_replay = true;
            s.message =
                qs(detail::concat("end of replay after ", frames_, " frames (the last one stays; clicks still work)"));
          });
        } else if (setup_.live) {
          post(frame.message() + " - camera lost, retrying every second");
          open = false;
          sleepUnlessStopped(1s);
        } else {
          post(frame.message() + " - replay stopped");
          held = true;
        }
        continue;
      }
      process(*frame);
      if (!setup_.live && setup_.options.replay_fps > 0) {
        next_due += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(1.0 / setup_.options.replay_fps));
        const auto now = std::chrono::steady_clock::now();
        if (next_due < now) next_due = now;  // behind: no catching up in a burst
        sleepUnlessStopped(next_due - now);
      }
    }
  }

  void openSerialAccelerometer() {
    if (setup_.serial_port.empty()) return;
    robot::SerialSettings settings;
    settings.baud = setup_.serial_baud;
    Result<std::unique_ptr<robot::Transport>> port = robot::openSerialPort(setup_.serial_port, settings);
    if (!port) {
      post("accelerometer: " + port.message());
      return;
    }
    serial_ = std::move(port).value();
  }

  void readGravity(double time_s) {
    if (setup_.accelerometer) {
      // Samples up to the frame's time (at most a second's worth per frame).
      for (int n = 0; n < 1000; ++n) {
        Result<AccelerometerSample> sample = setup_.accelerometer->next();
        if (!sample) {
          if (!setup_.accelerometer->endOfStream()) post("accelerometer: " + sample.message());
          setup_.accelerometer.reset();
          break;
        }
        attitude_ = filter_.update(*sample);
        if (sample->time_s >= time_s) break;
      }
    }
    if (serial_) {
      std::vector<std::uint8_t> buffer(512);
      for (int n = 0; n < 16; ++n) {
        Result<std::size_t> read = serial_->read(buffer, robot::Duration(0));
        if (!read) {
          post("accelerometer: " + read.message());
          serial_.reset();
          return;
        }
        if (*read == 0) break;
        std::vector<AccelerometerSample> samples;
        parser_.feed(std::string(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(*read)), samples);
        for (AccelerometerSample& sample : samples) {
          sample.time_s = time_s;
          attitude_ = filter_.update(sample);
        }
      }
    }
  }

  bool ensureTracker(const StereoFrame& frame) {
    if (tracker_ || tracker_failed_) return bool(tracker_);
    StereoRig rig = *setup_.rig;
    if (rig.left.width == 0 && rig.left.height == 0) {
      for (PinholeCamera* camera : {&rig.left, &rig.right}) {
        camera->width = frame.left.cols;
        camera->height = frame.left.rows;
      }
    }
    TrackerOptions options;
    options.grasp_distance_mm = setup_.options.grasp_distance_mm;
    options.nominal_distance_mm = setup_.options.expected_distance_mm;
    Result<StereoTracker> created = StereoTracker::create(rig, options);
    if (!created) {
      tracker_failed_ = true;
      post("rig: " + created.message());
      return false;
    }
    tracker_ = std::move(created).value();
    tracker_->setRobotFromCamera(setup_.robot_from_camera);
    rig_ = rig;
    try {
      rectifier_.emplace(rig);
    } catch (const std::exception& error) {
      post(std::string("disparity off: the rig cannot be rectified: ") + error.what());
    }
    return true;
  }

  // Applies the queued clicks to the current pair; true when any was applied.
  bool applyClicks() {
    std::deque<cv::Point2d> clicks;
    {
      std::lock_guard lock(mutex_);
      clicks.swap(clicks_);
    }
    if (clicks.empty()) return false;
    if (!tracker_) {
      post("no frame yet: the click was ignored");
      return false;
    }
    for (const cv::Point2d& pixel : clicks) {
      const StereoTracker::ClickResult result = tracker_->click(pixel);
      switch (result.kind) {
        case StereoTracker::ClickResult::Kind::kAdded:
          post(detail::concat("target ", result.id, " added at (", std::lround(pixel.x), ", ", std::lround(pixel.y),
                              ")"));
          break;
        case StereoTracker::ClickResult::Kind::kReleased:
          post(detail::concat("target ", result.id, " released"));
          break;
        case StereoTracker::ClickResult::Kind::kCancelled:
          post(detail::concat("click at (", std::lround(pixel.x), ", ", std::lround(pixel.y),
                              ") cancelled: ", result.reason));
          break;
      }
    }
    return true;
  }

  void applyDisparityChange() {
    std::lock_guard lock(mutex_);
    if (!disparity_changed_) return;
    disparity_changed_ = false;
    matcher_.reset();
    if (!disparity_.enabled) view_->setDisparity(cv::Mat());
  }

  void applyRecorderChange() {
    bool on = false;
    std::string folder;
    {
      std::lock_guard lock(mutex_);
      if (!recording_changed_ && (recorder_ || !recording_)) return;
      recording_changed_ = false;
      on = recording_;
      folder = record_dir_;
    }
    recorder_.reset();
    if (!on) return;
    if (folder.empty()) {
      post("recorder: choose a folder");
      std::lock_guard lock(mutex_);
      recording_ = false;
      return;
    }
    recorder_.emplace(folder);
  }

  void computeDisparity(const StereoFrame& frame) {
    DisparitySettings settings;
    {
      std::lock_guard lock(mutex_);
      settings = disparity_;
      if (disparity_changed_) matcher_.reset();
      disparity_changed_ = false;
    }
    if (!settings.enabled || !rectifier_ || frames_ % settings.every != 0) return;
    try {
      if (!matcher_) {
        matcher_ = settings.method == DisparityMethod::kSgbm ? makeSgbmMatcher(settings.bt.max_disparity)
                                                             : makeBtMatcher(settings.bt);
      }
    } catch (const std::exception& error) {
      post(std::string("disparity: ") + error.what());
      std::lock_guard lock(mutex_);
      disparity_.enabled = false;
      return;
    }
    Result<RectifiedPair> pair = rectifier_->rectify(frame.left, frame.right);
    if (!pair) {
      post("disparity: " + pair.message());
      return;
    }
    const cv::Mat disparity = matcher_->compute(pair->left, pair->right);
    view_->setDisparity(colourizeDisparity(disparity, matcher_->maxDisparity()));
    // Depth at the centre of the rectified view: Z = f B / d.
    const cv::Point centre(disparity.cols / 2, disparity.rows / 2);
    const std::optional<double> median = medianDisparity(disparity, cv::Rect(centre.x - 10, centre.y - 10, 21, 21));
    std::optional<double> depth;
    const StereoRectification& r = rectifier_->rectification();
    if (median && *median > 0) {
      const double f = r.P1.at<double>(0, 0);
      const double baseline = -r.P2.at<double>(0, 3) / r.P2.at<double>(0, 0);
      depth = f * std::abs(baseline) / *median;
    }
    updateSnapshot([&](Snapshot& s) {
      ++s.disparity_frames;
      s.centre_depth_mm = depth;
    });
  }

  void draw(const cv::Mat& left) {
    cv::Mat annotated = toBgr(left);
    if (tracker_) tracker_->drawOverlay(annotated);
    if (attitude_) {
      PinholeCamera camera = rig_ ? rig_->left : setup_.psvs_camera.value_or(nominalCamera(annotated.size()));
      if (camera.width == 0) camera = nominalCamera(annotated.size());
      drawGravityIndicators(annotated, camera, *attitude_);
    }
    view_->setFrame(annotated);
    updateSnapshot([&](Snapshot& s) {
      s.annotated = annotated;
      if (tracker_) s.targets = tracker_->targets();
    });
  }

  void process(const StereoFrame& frame) {
    ++frames_;
    readGravity(frame.time_s);
    applyRecorderChange();
    if (recorder_) {
      if (const Status status = recorder_->write(frame); !status) {
        post("recorder stopped: " + status.message());
        recorder_.reset();
        std::lock_guard lock(mutex_);
        recording_ = false;
      }
    }
    if (!capture_->isPsvs() && ensureTracker(frame)) {
      if (const Status status = tracker_->processFrame(frame.left, frame.right); !status) {
        post(detail::concat("frame ", frame.index, ": ", status.message()));
      } else {
        applyClicks();
        computeDisparity(frame);
      }
    }
    last_left_ = frame.left;
    draw(frame.left);
    updateSnapshot([&](Snapshot& s) {
      s.frames = frames_;
      s.frame_index = frame.index;
      s.frame_rate = capture_->measuredFrameRate();
      s.recorded = recorder_ ? recorder_->written() : s.recorded;
    });
  }

  Setup setup_;
  LiveView* view_;
  std::unique_ptr<StereoCapture> capture_;
  std::thread thread_;

  std::mutex mutex_;  // guards the requests below
  std::condition_variable wake_;
  bool stop_ = false;
  std::deque<cv::Point2d> clicks_;
  DisparitySettings disparity_;
  bool disparity_changed_ = false;
  bool recording_ = false;
  bool recording_changed_ = false;
  std::string record_dir_;

  mutable std::mutex snapshot_mutex_;
  Snapshot snapshot_;

  // Worker thread only.
  std::optional<StereoTracker> tracker_;
  bool tracker_failed_ = false;
  std::optional<StereoRig> rig_;
  std::optional<StereoRectifier> rectifier_;
  std::unique_ptr<DisparityMatcher> matcher_;
  std::optional<PairRecorder> recorder_;
  std::unique_ptr<robot::Transport> serial_;
  AccelerometerLineParser parser_;
  AttitudeFilter filter_{0.1};
  std::optional<Attitude> attitude_;
  cv::Mat last_left_;
  long long frames_ = 0;
};

// ---------------------------------------------------------------------------------------

LivePilotPanel::LivePilotPanel(SystemPanel* system, QWidget* parent) : QWidget(parent), system_(system) {
  cockpit_ = new CockpitServer(this);
  buildUi();
  refresh_timer_ = new QTimer(this);
  refresh_timer_->setInterval(50);
  connect(refresh_timer_, &QTimer::timeout, this, &LivePilotPanel::refresh);
  refresh_timer_->start();
  if (system_) connect(system_, &SystemPanel::rigChanged, this, &LivePilotPanel::refreshRigDefault);
  refreshRigDefault();
  setRunningUi(false);
  setMessage(tr("Choose a source and press Start"));
}

LivePilotPanel::~LivePilotPanel() {
  if (worker_) worker_->stop();
  cockpit_->stop();
}

void LivePilotPanel::buildUi() {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(2, 2, 2, 2);
  splitter_ = new QSplitter(Qt::Horizontal, this);
  layout->addWidget(splitter_);

  // The view with the status line under it.
  auto* view_box = new QWidget(splitter_);
  auto* view_layout = new QVBoxLayout(view_box);
  view_layout->setContentsMargins(0, 0, 0, 0);
  view_ = new LiveView(view_box);
  view_->setObjectName(QStringLiteral("liveView"));
  view_->setToolTip(tr("Click a textured point to track it; click a target again to release it"));
  view_->setMinimumSize(320, 240);
  view_layout->addWidget(view_, 1);
  auto* status_row = new QHBoxLayout;
  status_label_ = new QLabel(view_box);
  status_label_->setWordWrap(true);
  status_label_->setObjectName(QStringLiteral("livePilotStatus"));
  rate_label_ = new QLabel(view_box);
  rate_label_->setToolTip(tr("Pairs per second grabbed, and the frames processed"));
  status_row->addWidget(status_label_, 1);
  status_row->addWidget(rate_label_);
  view_layout->addLayout(status_row);
  splitter_->addWidget(view_box);
  connect(view_, &LiveView::imageClicked, this, &LivePilotPanel::clickImage);

  auto* side = new QSplitter(Qt::Vertical, splitter_);
  auto* tabs = new QTabWidget(side);
  side->addWidget(tabs);

  // Source.
  auto* source_page = new QWidget(tabs);
  auto* source_form = new QFormLayout(source_page);
  source_kind_ = new QComboBox(source_page);
  source_kind_->addItem(tr("Two cameras"), int(LivePilotOptions::Source::kTwoCameras));
  source_kind_->addItem(tr("One PSVS camera"), int(LivePilotOptions::Source::kPsvsCamera));
  source_kind_->addItem(tr("Video files"), int(LivePilotOptions::Source::kVideoFiles));
  source_kind_->addItem(tr("Image sequences (replay)"), int(LivePilotOptions::Source::kImageSequences));
  source_kind_->setToolTip(tr("Where the pairs come from"));
  source_form->addRow(tr("Source"), source_kind_);
  auto pathRow = [this, source_page](QLineEdit*& edit, const QString& tip) {
    auto* row = new QWidget(source_page);
    auto* row_layout = new QHBoxLayout(row);
    row_layout->setContentsMargins(0, 0, 0, 0);
    edit = new QLineEdit(row);
    edit->setToolTip(tip);
    auto* browse = new QToolButton(row);
    browse->setText(QStringLiteral("…"));
    browse->setToolTip(tr("Choose a file or folder"));
    QLineEdit* target = edit;
    connect(browse, &QToolButton::clicked, this, [this, target] {
      const auto kind = LivePilotOptions::Source(source_kind_->currentData().toInt());
      const QString chosen = kind == LivePilotOptions::Source::kVideoFiles
                                 ? QFileDialog::getOpenFileName(this, tr("Video file"), target->text())
                                 : QFileDialog::getExistingDirectory(this, tr("Folder"), target->text());
      if (!chosen.isEmpty()) target->setText(chosen);
    });
    row_layout->addWidget(edit, 1);
    row_layout->addWidget(browse);
    return row;
  };
  source_form->addRow(tr("Left"), pathRow(left_, tr("Camera index or device path; video file; image folder or "
                                                    "pattern (left_%06d.png)")));
  QWidget* right_row = pathRow(right_, tr("The right view, as Left"));
  right_label_ = new QLabel(tr("Right"), source_page);
  source_form->addRow(right_label_, right_row);
  QWidget* rig_row = pathRow(rig_dir_, tr("Folder with intrinsics.yml + extrinsics.yml (two views) or psvs.yml "
                                          "(PSVS); empty: the System panel's rig"));
  rig_dir_->setPlaceholderText(tr("the System panel's rig"));
  connect(rig_dir_, &QLineEdit::textEdited, this, [this] { rig_dir_edited_ = true; });
  source_form->addRow(tr("Rig folder"), rig_row);
  replay_fps_ = new QDoubleSpinBox(source_page);
  replay_fps_->setRange(0, 120);
  replay_fps_->setDecimals(1);
  replay_fps_->setSuffix(tr(" fps"));
  replay_fps_->setSpecialValueText(tr("as fast as possible"));
  replay_fps_->setToolTip(tr("Pace of a file or sequence replay (cameras run at their own rate)"));
  source_form->addRow(tr("Replay rate"), replay_fps_);
  record_ = new QCheckBox(tr("Record pairs"), source_page);
  record_->setToolTip(tr("Write the live pairs to <folder>/left and <folder>/right for later replay"));
  source_form->addRow(record_);
  source_form->addRow(tr("Record folder"), pathRow(record_dir_, tr("Where the recorder writes")));
  auto* buttons = new QHBoxLayout;
  start_ = new QPushButton(tr("Start"), source_page);
  start_->setObjectName(QStringLiteral("livePilotStart"));
  start_->setToolTip(tr("Open the source and start tracking"));
  stop_ = new QPushButton(tr("Stop"), source_page);
  stop_->setObjectName(QStringLiteral("livePilotStop"));
  stop_->setToolTip(tr("Stop the capture (the last frame stays)"));
  buttons->addWidget(start_);
  buttons->addWidget(stop_);
  source_form->addRow(buttons);
  tabs->addTab(source_page, tr("Source"));
  connect(start_, &QPushButton::clicked, this, [this] { start(); });
  connect(stop_, &QPushButton::clicked, this, &LivePilotPanel::stop);
  connect(source_kind_, &QComboBox::currentIndexChanged, this, &LivePilotPanel::updateSourceFields);
  connect(record_, &QCheckBox::toggled, this, &LivePilotPanel::pushRecorderSettings);
  connect(record_dir_, &QLineEdit::editingFinished, this, &LivePilotPanel::pushRecorderSettings);

  // Processing.
  auto* processing_page = new QWidget(tabs);
  auto* processing_form = new QFormLayout(processing_page);
  disparity_ = new QCheckBox(tr("Disparity image"), processing_page);
  disparity_->setToolTip(tr("The colour-mapped disparity inset (rectified pair)"));
  processing_form->addRow(disparity_);
  method_ = new QComboBox(processing_page);
  method_->addItem(tr("Birchfield-Tomasi DP"), int(DisparityMethod::kBirchfieldTomasi));
  method_->addItem(tr("OpenCV StereoSGBM"), int(DisparityMethod::kSgbm));
  processing_form->addRow(tr("Method"), method_);
  auto spin = [processing_page](int low, int high, const QString& tip) {
    auto* box = new QSpinBox(processing_page);
    box->setRange(low, high);
    box->setToolTip(tip);
    return box;
  };
  max_disparity_ = spin(1, 255, tr("Largest disparity searched (px)"));
  occlusion_penalty_ = spin(0, 255, tr("BT: cost of an occlusion (grey levels)"));
  match_reward_ = spin(0, 255, tr("BT: reward per matched pixel (grey levels)"));
  reliability_threshold_ = spin(1, 255, tr("BT: a vertical run of this many equal disparities is reliable"));
  reliability_buffer_ = spin(0, 100, tr("BT: reliability buffer factor (percent)"));
  disparity_every_ = spin(1, 100, tr("Compute the disparity on every Nth frame"));
  processing_form->addRow(tr("Max disparity"), max_disparity_);
  processing_form->addRow(tr("Occlusion penalty"), occlusion_penalty_);
  processing_form->addRow(tr("Match reward"), match_reward_);
  processing_form->addRow(tr("Reliability threshold"), reliability_threshold_);
  processing_form->addRow(tr("Reliability buffer %"), reliability_buffer_);
  processing_form->addRow(tr("Every Nth frame"), disparity_every_);
  centre_label_ = new QLabel(tr("Centre: —"), processing_page);
  centre_label_->setToolTip(tr("Depth at the centre of the rectified view: Z = f B / d (median of 21 x 21 px)"));
  processing_form->addRow(centre_label_);
  for (QSpinBox* box : {max_disparity_, occlusion_penalty_, match_reward_, reliability_threshold_, reliability_buffer_,
                        disparity_every_}) {
    connect(box, &QSpinBox::valueChanged, this, &LivePilotPanel::pushDisparitySettings);
  }
  connect(disparity_, &QCheckBox::toggled, this, &LivePilotPanel::pushDisparitySettings);
  connect(method_, &QComboBox::currentIndexChanged, this, &LivePilotPanel::pushDisparitySettings);
  gravity_ = new QComboBox(processing_page);
  gravity_->addItem(tr("None"), int(LivePilotOptions::Gravity::kNone));
  gravity_->addItem(tr("Serial line (ax ay az)"), int(LivePilotOptions::Gravity::kSerial));
  gravity_->addItem(tr("Recorded file"), int(LivePilotOptions::Gravity::kFile));
  gravity_->addItem(tr("Simulated (gentle sway)"), int(LivePilotOptions::Gravity::kSimulated));
  gravity_->setToolTip(tr("The accelerometer for the gravity dial and the horizon (applied at start)"));
  processing_form->addRow(tr("Accelerometer"), gravity_);
  gravity_location_ = new QLineEdit(processing_page);
  gravity_location_->setToolTip(tr("Serial port (/dev/ttyUSB0) or recorded file of \"[t] ax ay az\" lines in g"));
  processing_form->addRow(tr("Port / file"), gravity_location_);
  gravity_baud_ = spin(300, 4000000, tr("Serial baud rate"));
  processing_form->addRow(tr("Baud"), gravity_baud_);
  grasp_ = new QDoubleSpinBox(processing_page);
  grasp_->setRange(10, 100000);
  grasp_->setDecimals(0);
  grasp_->setSuffix(tr(" mm"));
  grasp_->setToolTip(tr("Targets nearer than this are blue (applied at start)"));
  processing_form->addRow(tr("Grasp distance"), grasp_);
  expected_distance_ = new QDoubleSpinBox(processing_page);
  expected_distance_->setRange(50, 100000);
  expected_distance_->setDecimals(0);
  expected_distance_->setSuffix(tr(" mm"));
  expected_distance_->setToolTip(
      tr("About how far the targets are: a new target's right match is searched at the rig's offset for this "
         "distance, +-10 px (applied at start)"));
  processing_form->addRow(tr("Expected distance"), expected_distance_);
  tabs->addTab(processing_page, tr("Processing"));

  // Cockpit.
  auto* cockpit_page = new QWidget(tabs);
  auto* cockpit_form = new QFormLayout(cockpit_page);
  cockpit_interface_ = new QComboBox(cockpit_page);
  cockpit_interface_->setEditable(true);
  cockpit_interface_->addItem(QStringLiteral("127.0.0.1"));
  cockpit_interface_->addItem(QStringLiteral("0.0.0.0"));
  for (const QHostAddress& address : QNetworkInterface::allAddresses()) {
    if (!address.isLoopback() && address.protocol() == QAbstractSocket::IPv4Protocol) {
      cockpit_interface_->addItem(address.toString());
    }
  }
  cockpit_interface_->setToolTip(tr("Listen on localhost only, or on another interface (then a token is required)"));
  cockpit_form->addRow(tr("Interface"), cockpit_interface_);
  cockpit_port_ = new QSpinBox(cockpit_page);
  cockpit_port_->setRange(0, 65535);
  cockpit_port_->setValue(8090);
  cockpit_port_->setSpecialValueText(tr("any free port"));
  cockpit_form->addRow(tr("Port"), cockpit_port_);
  auto* token_row = new QWidget(cockpit_page);
  auto* token_layout = new QHBoxLayout(token_row);
  token_layout->setContentsMargins(0, 0, 0, 0);
  cockpit_token_ = new QLineEdit(token_row);
  cockpit_token_->setToolTip(tr("Access token (?token=... or Authorization: Bearer); required off localhost"));
  auto* generate = new QToolButton(token_row);
  generate->setText(tr("New"));
  generate->setToolTip(tr("Make a random token"));
  connect(generate, &QToolButton::clicked, this, [this] {
    QByteArray bytes(16, Qt::Uninitialized);
    for (char& c : bytes) c = char(QRandomGenerator::system()->bounded(256));
    cockpit_token_->setText(QString::fromLatin1(bytes.toHex()));
  });
  token_layout->addWidget(cockpit_token_, 1);
  token_layout->addWidget(generate);
  cockpit_form->addRow(tr("Token"), token_row);
  cockpit_fps_ = new QDoubleSpinBox(cockpit_page);
  cockpit_fps_->setRange(0.5, 60);
  cockpit_fps_->setValue(10);
  cockpit_fps_->setSuffix(tr(" fps"));
  cockpit_form->addRow(tr("Stream rate"), cockpit_fps_);
  cockpit_quality_ = new QSpinBox(cockpit_page);
  cockpit_quality_->setRange(1, 100);
  cockpit_quality_->setValue(80);
  cockpit_quality_->setToolTip(tr("JPEG quality"));
  cockpit_form->addRow(tr("JPEG quality"), cockpit_quality_);
  auto* cockpit_buttons = new QHBoxLayout;
  cockpit_start_ = new QPushButton(tr("Start server"), cockpit_page);
  cockpit_stop_ = new QPushButton(tr("Stop server"), cockpit_page);
  cockpit_buttons->addWidget(cockpit_start_);
  cockpit_buttons->addWidget(cockpit_stop_);
  cockpit_form->addRow(cockpit_buttons);
  cockpit_url_ = new QLabel(tr("not serving"), cockpit_page);
  cockpit_url_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  cockpit_url_->setWordWrap(true);
  cockpit_form->addRow(tr("URL"), cockpit_url_);
  tabs->addTab(cockpit_page, tr("Cockpit"));
  connect(cockpit_start_, &QPushButton::clicked, this, [this] { startCockpit(); });
  connect(cockpit_stop_, &QPushButton::clicked, this, &LivePilotPanel::stopCockpit);
  cockpit_stop_->setEnabled(false);

  // Targets.
  auto* targets_box = new QGroupBox(tr("Targets"), side);
  auto* targets_layout = new QVBoxLayout(targets_box);
  frame_label_ = new QLabel(targets_box);
  frame_label_->setWordWrap(true);
  targets_layout->addWidget(frame_label_);
  table_ = new QTableWidget(0, 7, targets_box);
  table_->setObjectName(QStringLiteral("livePilotTargets"));
  table_->setHorizontalHeaderLabels(
      {tr("#"), tr("State"), tr("Distance mm"), tr("x mm"), tr("y mm"), tr("z mm"), tr("σ mm")});
  table_->verticalHeader()->setVisible(false);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->setToolTip(
      tr("The targets: distance from the left camera, position in the frame named above, 1-sigma "
         "along the viewing ray"));
  targets_layout->addWidget(table_);
  side->addWidget(targets_box);
  splitter_->addWidget(side);
  splitter_->setStretchFactor(0, 3);
  splitter_->setStretchFactor(1, 1);

  setOptions(LivePilotOptions{});
}

void LivePilotPanel::resizeEvent(QResizeEvent* event) {
  // Side by side when wide, stacked in a narrow dock.
  splitter_->setOrientation(event->size().width() >= event->size().height() ? Qt::Horizontal : Qt::Vertical);
  QWidget::resizeEvent(event);
}

LivePilotOptions LivePilotPanel::options() const {
  LivePilotOptions o;
  o.source = LivePilotOptions::Source(source_kind_->currentData().toInt());
  o.left = left_->text().trimmed();
  o.right = right_->text().trimmed();
  o.rig_dir = rig_dir_->text().trimmed();
  o.replay_fps = replay_fps_->value();
  o.record = record_->isChecked();
  o.record_dir = record_dir_->text().trimmed();
  o.disparity = disparity_->isChecked();
  o.method = DisparityMethod(method_->currentData().toInt());
  o.bt.max_disparity = max_disparity_->value();
  o.bt.occlusion_penalty = occlusion_penalty_->value();
  o.bt.match_reward = match_reward_->value();
  o.bt.reliability_threshold = reliability_threshold_->value();
  o.bt.reliability_buffer_factor = reliability_buffer_->value();
  o.disparity_every = disparity_every_->value();
  o.gravity = LivePilotOptions::Gravity(gravity_->currentData().toInt());
  o.gravity_location = gravity_location_->text().trimmed();
  o.gravity_baud = gravity_baud_->value();
  o.grasp_distance_mm = grasp_->value();
  o.expected_distance_mm = expected_distance_->value();
  return o;
}

void LivePilotPanel::setOptions(const LivePilotOptions& o) {
  source_kind_->setCurrentIndex(source_kind_->findData(int(o.source)));
  left_->setText(o.left);
  right_->setText(o.right);
  rig_dir_->setText(o.rig_dir);
  rig_dir_edited_ = !o.rig_dir.isEmpty();
  replay_fps_->setValue(o.replay_fps);
  record_dir_->setText(o.record_dir);
  record_->setChecked(o.record);
  disparity_->setChecked(o.disparity);
  method_->setCurrentIndex(method_->findData(int(o.method)));
  max_disparity_->setValue(o.bt.max_disparity);
  occlusion_penalty_->setValue(o.bt.occlusion_penalty);
  match_reward_->setValue(o.bt.match_reward);
  reliability_threshold_->setValue(o.bt.reliability_threshold);
  reliability_buffer_->setValue(o.bt.reliability_buffer_factor);
  disparity_every_->setValue(o.disparity_every);
  gravity_->setCurrentIndex(gravity_->findData(int(o.gravity)));
  gravity_location_->setText(o.gravity_location);
  gravity_baud_->setValue(o.gravity_baud);
  grasp_->setValue(o.grasp_distance_mm);
  expected_distance_->setValue(o.expected_distance_mm);
  updateSourceFields();
}

void LivePilotPanel::updateSourceFields() {
  const auto kind = LivePilotOptions::Source(source_kind_->currentData().toInt());
  const bool two = kind != LivePilotOptions::Source::kPsvsCamera;
  right_->setEnabled(two);
  right_label_->setEnabled(two);
  replay_fps_->setEnabled(kind == LivePilotOptions::Source::kVideoFiles ||
                          kind == LivePilotOptions::Source::kImageSequences);
  switch (kind) {
    case LivePilotOptions::Source::kTwoCameras:
      left_->setPlaceholderText(tr("0 or /dev/video0"));
      right_->setPlaceholderText(tr("1 or /dev/video1"));
      break;
    case LivePilotOptions::Source::kPsvsCamera:
      left_->setPlaceholderText(tr("0 or /dev/video0"));
      break;
    case LivePilotOptions::Source::kVideoFiles:
      left_->setPlaceholderText(tr("left.avi"));
      right_->setPlaceholderText(tr("right.avi"));
      break;
    case LivePilotOptions::Source::kImageSequences:
      left_->setPlaceholderText(tr("folder, or left_%06d.png"));
      right_->setPlaceholderText(tr("folder, or right_%06d.png"));
      break;
  }
}

void LivePilotPanel::refreshRigDefault() {
  if (rig_dir_edited_ || !system_) return;
  rig_dir_->setText(system_->rigKind() != SystemPanel::RigKind::kNone ? system_->rigPath() : QString());
}

bool LivePilotPanel::isRunning() const {
  return worker_ != nullptr;
}

bool LivePilotPanel::start() {
  if (worker_) stop();
  const LivePilotOptions o = options();
  Worker::Setup setup;
  setup.options = o;
  const bool psvs = o.source == LivePilotOptions::Source::kPsvsCamera;

  // The rig: the folder named, else the System panel's.
  if (!o.rig_dir.isEmpty()) {
    std::filesystem::path path = o.rig_dir.toStdString();
    if (psvs) {
      if (std::filesystem::is_directory(path)) path /= "psvs.yml";
      Result<PsvsParameters> parameters = readPsvsRig(path);
      if (!parameters) {
        setMessage(qs(parameters.message()));
        return false;
      }
      PinholeCamera camera;
      camera.width = parameters->image_width;
      camera.height = parameters->image_height;
      camera.fx = parameters->a_u;
      camera.fy = parameters->a_v;
      camera.cx = 0.5 * (parameters->u_l0 + parameters->u_r0);
      camera.cy = parameters->v_0;
      setup.psvs_camera = camera;
    } else {
      if (std::filesystem::is_regular_file(path)) path = path.parent_path();
      Result<StereoRig> rig = readStereoRig(path);
      if (!rig) {
        setMessage(qs(rig.message()));
        return false;
      }
      setup.rig = *rig;
    }
  } else if (!psvs) {
    if (!system_ || !system_->stereoRig()) {
      setMessage(
          tr("Choose a rig folder (intrinsics.yml + extrinsics.yml) or load a two-camera rig in the System "
             "panel"));
      return false;
    }
    setup.rig = *system_->stereoRig();
  } else if (system_ && system_->psvs()) {
    const PsvsParameters& p = *system_->psvs();
    PinholeCamera camera;
    camera.width = p.image_width;
    camera.height = p.image_height;
    camera.fx = p.a_u;
    camera.fy = p.a_v;
    camera.cx = 0.5 * (p.u_l0 + p.u_r0);
    camera.cy = p.v_0;
    setup.psvs_camera = camera;
  }

  // The sources.
  auto source = [this](const QString& text, const QString& which) -> std::unique_ptr<FrameSource> {
    if (text.isEmpty()) {
      setMessage(tr("%1 source: empty").arg(which));
      return nullptr;
    }
    Result<SourceSpec> spec = parseSourceSpec(text.toStdString());
    if (!spec) {
      setMessage(tr("%1 source: %2").arg(which, qs(spec.message())));
      return nullptr;
    }
    return makeFrameSource(*spec);
  };
  setup.left = source(o.left, tr("Left"));
  if (!setup.left) return false;
  if (!psvs) {
    setup.right = source(o.right, tr("Right"));
    if (!setup.right) return false;
  }
  setup.live = setup.left->isLive();

  // The accelerometer.
  switch (o.gravity) {
    case LivePilotOptions::Gravity::kNone:
      break;
    case LivePilotOptions::Gravity::kSerial:
      if (o.gravity_location.isEmpty()) {
        setMessage(tr("Accelerometer: name the serial port"));
        return false;
      }
      setup.serial_port = o.gravity_location.toStdString();
      setup.serial_baud = o.gravity_baud;
      break;
    case LivePilotOptions::Gravity::kFile: {
      Result<std::unique_ptr<AccelerometerSource>> file = openRecordedAccelerometer(o.gravity_location.toStdString());
      if (!file) {
        setMessage(tr("Accelerometer: %1").arg(qs(file.message())));
        return false;
      }
      setup.accelerometer = std::move(file).value();
      break;
    }
    case LivePilotOptions::Gravity::kSimulated:
      // A camera swaying 6 deg in roll and 3 deg in pitch, as on a shaking arm.
      setup.accelerometer = makeSimulatedAccelerometer(
          [](double t) {
            return std::pair{degToRad(6.0) * std::sin(0.7 * t), degToRad(3.0) * std::sin(0.45 * t + 1.0)};
          },
          100.0, 0.003);
      break;
  }

  // Robot coordinates.
  if (psvs) {
    robot_frame_ = tr("PSVS: the view is shown and recorded; the tracker and the disparity need two separate views");
  } else if (system_ && system_->flangeFromCamera() && system_->worldFromFlange()) {
    setup.robot_from_camera = *system_->worldFromFlange() * *system_->flangeFromCamera();
    robot_frame_ = tr("Positions in robot (world) coordinates: System panel flange pose × hand-eye");
  } else if (system_ && system_->flangeFromCamera()) {
    setup.robot_from_camera = *system_->flangeFromCamera();
    robot_frame_ = tr("Positions in the flange frame: System panel hand-eye (no flange pose loaded)");
  } else {
    robot_frame_ = tr("Positions in the left camera frame (no hand-eye in the System panel)");
  }
  frame_label_->setText(robot_frame_);

  targets_.clear();
  frames_ = 0;
  end_of_replay_ = false;
  frame_rate_ = 0;
  disparity_frames_ = 0;
  centre_depth_mm_.reset();
  recorded_ = 0;
  snapshot_serial_ = -1;
  published_serial_ = -1;
  refreshTargetTable();
  if (!o.disparity) view_->setDisparity(cv::Mat());
  worker_ = std::make_unique<Worker>(std::move(setup), view_);
  worker_->start();
  setRunningUi(true);
  setMessage(tr("Starting…"));
  return true;
}

void LivePilotPanel::stop() {
  if (!worker_) return;
  worker_->stop();
  refresh();  // the last messages and targets
  worker_.reset();
  setRunningUi(false);
  setMessage(message_ + tr(" (stopped)"));
}

void LivePilotPanel::clickImage(QPointF image_pixel) {
  if (!worker_) {
    setMessage(tr("Start the live view first, then click a target"));
    return;
  }
  worker_->click(cv::Point2d(image_pixel.x(), image_pixel.y()));
}

void LivePilotPanel::setRunningUi(bool running) {
  start_->setEnabled(!running);
  stop_->setEnabled(running);
  for (QWidget* widget :
       std::initializer_list<QWidget*>{source_kind_, left_, right_, rig_dir_, replay_fps_, gravity_, gravity_location_,
                                       gravity_baud_, grasp_, expected_distance_}) {
    widget->setEnabled(!running);
  }
  if (!running) updateSourceFields();
}

void LivePilotPanel::pushDisparitySettings() {
  if (!worker_) return;
  const LivePilotOptions o = options();
  worker_->setDisparity({o.disparity, o.method, o.bt, std::max(1, o.disparity_every)});
}

void LivePilotPanel::pushRecorderSettings() {
  if (worker_) worker_->setRecording(record_->isChecked(), record_dir_->text().trimmed().toStdString());
}

void LivePilotPanel::setMessage(const QString& message) {
  if (message == message_) return;
  message_ = message;
  status_label_->setText(message);
  Q_EMIT messageChanged(message);
}

void LivePilotPanel::refresh() {
  if (!worker_) return;
  const Worker::Snapshot s = worker_->snapshot();
  if (s.serial == snapshot_serial_) return;
  snapshot_serial_ = s.serial;
  setMessage(s.message);
  targets_ = s.targets;
  frames_ = s.frames;
  end_of_replay_ = s.end_of_replay;
  frame_rate_ = s.frame_rate;
  disparity_frames_ = s.disparity_frames;
  centre_depth_mm_ = s.centre_depth_mm;
  recorded_ = s.recorded;
  rate_label_->setText(tr("%1 fps · frame %2%3")
                           .arg(frame_rate_, 0, 'f', 1)
                           .arg(s.frame_index)
                           .arg(recorded_ > 0 ? tr(" · %1 recorded").arg(recorded_) : QString()));
  centre_label_->setText(centre_depth_mm_ ? tr("Centre: Z = %1 mm").arg(*centre_depth_mm_, 0, 'f', 0)
                                          : tr("Centre: unknown"));
  refreshTargetTable();
  if (cockpit_->isListening() && !s.annotated.empty()) {
    // The server streams at its own rate; publishing more often would only encode frames nobody sees.
    const qint64 now = QDateTime::currentMSecsSinceEpoch();
    if (now - last_publish_ms_ >= qint64(1000.0 / cockpit_fps_->value()) || published_serial_ < 0) {
      cockpit_->publishFrame(s.annotated);
      cockpit_->publishTargets(targets_);
      last_publish_ms_ = now;
      published_serial_ = s.serial;
    }
  }
}

void LivePilotPanel::refreshTargetTable() {
  table_->setRowCount(int(targets_.size()));
  for (int row = 0; row < int(targets_.size()); ++row) {
    const Target& t = targets_[std::size_t(row)];
    const bool measured = t.distance_mm.has_value() && t.state != TargetState::kReleased;
    auto set = [&](int column, const QString& text) {
      QTableWidgetItem* item = table_->item(row, column);
      if (!item) {
        item = new QTableWidgetItem;
        table_->setItem(row, column, item);
      }
      item->setText(text);
      return item;
    };
    set(0, QString::number(t.id));
    QTableWidgetItem* state =
        set(1, qs(toString(t.state)) + QStringLiteral(" (") + qs(toString(t.colour)) + QStringLiteral(")"));
    const cv::Scalar bgr = toBgr(t.colour);
    state->setBackground(t.state == TargetState::kReleased ? QColor(Qt::lightGray)
                                                           : QColor(int(bgr[2]), int(bgr[1]), int(bgr[0])));
    state->setForeground(t.colour == TargetColour::kBlue || t.colour == TargetColour::kRed ? Qt::white : Qt::black);
    state->setToolTip(qs(t.note));
    set(2, measured ? QString::number(*t.distance_mm, 'f', 1) : QStringLiteral("—"));
    for (int k = 0; k < 3; ++k) set(3 + k, measured ? QString::number(t.robot_point[k], 'f', 1) : QStringLiteral("—"));
    set(6, measured ? QString::number(t.sigma_mm, 'f', 1) : QStringLiteral("—"));
  }
}

bool LivePilotPanel::startCockpit() {
  CockpitServerOptions o;
  const QString text = cockpit_interface_->currentText().trimmed();
  if (text.compare(QStringLiteral("localhost"), Qt::CaseInsensitive) == 0) {
    o.address = QHostAddress(QHostAddress::LocalHost);
  } else if (!o.address.setAddress(text)) {
    setMessage(tr("Cockpit: \"%1\" is not an IP address").arg(text));
    return false;
  }
  o.port = quint16(cockpit_port_->value());
  o.token = cockpit_token_->text().trimmed();
  o.frame_rate = cockpit_fps_->value();
  o.jpeg_quality = cockpit_quality_->value();
  if (const Status status = cockpit_->start(o); !status) {
    setMessage(qs(status.message()));
    cockpit_url_->setText(tr("not serving"));
    return false;
  }
  if (worker_) {
    const Worker::Snapshot s = worker_->snapshot();
    cockpit_->publishFrame(s.annotated);
    cockpit_->publishTargets(s.targets);
  } else if (!targets_.empty()) {
    cockpit_->publishTargets(targets_);
  }
  cockpit_start_->setEnabled(false);
  cockpit_stop_->setEnabled(true);
  cockpit_url_->setText(cockpitUrl());
  setMessage(tr("Cockpit serving at %1").arg(cockpitUrl()));
  return true;
}

void LivePilotPanel::stopCockpit() {
  cockpit_->stop();
  cockpit_start_->setEnabled(true);
  cockpit_stop_->setEnabled(false);
  cockpit_url_->setText(tr("not serving"));
}

QString LivePilotPanel::cockpitUrl() const {
  if (!cockpit_->isListening()) return {};
  QHostAddress address(cockpit_interface_->currentText().trimmed());
  QString host = cockpit_interface_->currentText().trimmed();
  if (address == QHostAddress(QHostAddress::AnyIPv4) || address == QHostAddress(QHostAddress::Any)) {
    host = QStringLiteral("localhost");
    for (const QHostAddress& candidate : QNetworkInterface::allAddresses()) {
      if (!candidate.isLoopback() && candidate.protocol() == QAbstractSocket::IPv4Protocol) {
        host = candidate.toString();
        break;
      }
    }
  } else if (address.protocol() == QAbstractSocket::IPv6Protocol) {
    host = QStringLiteral("[%1]").arg(address.toString());
  }
  QString url = QStringLiteral("http://%1:%2/").arg(host).arg(cockpit_->port());
  if (!cockpit_token_->text().trimmed().isEmpty()) url += QStringLiteral("?token=") + cockpit_token_->text().trimmed();
  return url;
}

}  // namespace seampilot::gui
