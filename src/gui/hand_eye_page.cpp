#include "seampilot/gui/hand_eye_page.h"

#include <Eigen/Geometry>
#include <QBarCategoryAxis>
#include <QBarSeries>
#include <QBarSet>
#include <QChart>
#include <QChartView>
#include <QEventLoop>
#include <QFileDialog>
#include <QFileInfo>
#include <QFont>
#include <QGridLayout>
#include <QGroupBox>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QLineSeries>
#include <QListWidget>
#include <QPointer>
#include <QPushButton>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>
#include <QValueAxis>
#include <QtConcurrent>
#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "seampilot/core/atomic_file.h"
#include "seampilot/core/image_file.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/transform.h"

namespace seampilot::gui {
namespace {

namespace fs = std::filesystem;
using Level = CalibrationQuality::Level;

// Thresholds of the verdict (docs/calibration.md, "GUI").
constexpr double kGoodRmsPx = 0.5;
constexpr double kBadRmsPx = 1.0;
constexpr double kGoodRotationSigmaDeg = 0.05;  // the accuracy target
constexpr double kBadRotationSigmaDeg = 0.2;
constexpr double kGoodTranslationSigmaMm = 0.5;
constexpr double kBadTranslationSigmaMm = 2.0;
constexpr double kGoodDiversity = 0.7;
constexpr double kBadDiversity = 0.3;
constexpr double kOutlierPoseFactor = 3.0;  // a pose's residual against the median pose
constexpr double kOutlierFloorDeg = 0.1;
constexpr double kOutlierFloorMm = 1.0;

struct HandEyeOutcome : PageOutcome {
  HandEyeSampleSet samples;
  std::optional<HandEyeResult> result;
};

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2), values.end());
  return values[values.size() / 2];
}

QString number(double value, int digits) {
  return QString::number(value, 'f', digits);
}

QTableWidgetItem* cell(const QString& text, bool bold = false) {
  auto* item = new QTableWidgetItem(text);
  item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
  if (bold) {
    QFont font = item->font();
    font.setBold(true);
    item->setFont(font);
  }
  return item;
}

// Rotation angle between two F_T_C estimates (deg) and the distance of their translations (mm).
std::pair<double, double> difference(const Isometry3& a, const Isometry3& b) {
  return {radToDeg(rotationDistance(a.rotation(), b.rotation())), (a.translation() - b.translation()).norm()};
}

}  // namespace

CalibrationQuality judgeHandEye(const HandEyeResult& result) {
  CalibrationQuality quality;
  const HandEyeEstimate& refined = result.refined;
  if (!refined.ok) {
    worsen(quality, Level::kBad,
           QObject::tr("the joint refinement failed: %1").arg(QString::fromStdString(refined.failure)));
  }
  const double rms = refined.reprojection_rms_px;
  if (rms > kBadRmsPx) {
    worsen(quality, Level::kBad,
           QObject::tr("reprojection error %1 px is above %2 px: poses and images do not agree (wrong pose file "
                       "order, a stale camera calibration, the robot's pose read at another time than the image)")
               .arg(rms, 0, 'f', 3)
               .arg(kBadRmsPx));
  } else if (rms > kGoodRmsPx) {
    worsen(quality, Level::kMarginal,
           QObject::tr("reprojection error %1 px is above %2 px").arg(rms, 0, 'f', 3).arg(kGoodRmsPx));
  }
  const auto sigma_reason = [](const QString& what, double value, const QString& unit, double limit) {
    return QObject::tr(
               "%1 uncertain by %2 %3 (1 sigma, want <= %4 %3): more poses with larger rotations about "
               "different axes")
        .arg(what)
        .arg(value, 0, 'f', 3)
        .arg(unit)
        .arg(limit);
  };
  if (result.rotation_sigma_deg > kBadRotationSigmaDeg) {
    worsen(quality, Level::kBad,
           sigma_reason(QObject::tr("rotation"), result.rotation_sigma_deg, QObject::tr("deg"), kGoodRotationSigmaDeg));
  } else if (result.rotation_sigma_deg > kGoodRotationSigmaDeg) {
    worsen(quality, Level::kMarginal,
           sigma_reason(QObject::tr("rotation"), result.rotation_sigma_deg, QObject::tr("deg"), kGoodRotationSigmaDeg));
  }
  if (result.translation_sigma_mm > kBadTranslationSigmaMm) {
    worsen(quality, Level::kBad,
           sigma_reason(QObject::tr("translation"), result.translation_sigma_mm, QObject::tr("mm"),
                        kGoodTranslationSigmaMm));
  } else if (result.translation_sigma_mm > kGoodTranslationSigmaMm) {
    worsen(quality, Level::kMarginal,
           sigma_reason(QObject::tr("translation"), result.translation_sigma_mm, QObject::tr("mm"),
                        kGoodTranslationSigmaMm));
  }
  const PoseDiversity& d = result.diversity;
  if (d.score < kBadDiversity) {
    worsen(quality, Level::kBad,
           QObject::tr("pose diversity %1 is below %2: the poses do not pin F_T_C down")
               .arg(d.score, 0, 'f', 2)
               .arg(kBadDiversity));
  } else if (d.score < kGoodDiversity) {
    worsen(quality, Level::kMarginal,
           QObject::tr("pose diversity %1 is below %2").arg(d.score, 0, 'f', 2).arg(kGoodDiversity));
  }
  for (const auto& warning : d.warnings) worsen(quality, Level::kMarginal, QString::fromStdString(warning));
  if (refined.ok && !result.refined_at_least_as_good) {
    worsen(quality, Level::kMarginal,
           QObject::tr("the refinement ended worse than %1: check the samples")
               .arg(QString::fromStdString(result.best_method)));
  }
  if (!result.skipped.empty()) {
    QStringList names;
    for (const auto& name : result.skipped) names << QString::fromStdString(name);
    worsen(quality, Level::kMarginal,
           QObject::tr("board not found, sample left out: %1").arg(names.join(QStringLiteral(", "))));
  }
  std::vector<double> rotations, translations;
  for (const auto& pose : result.per_pose) {
    rotations.push_back(pose.rotation_deg);
    translations.push_back(pose.translation_mm);
  }
  const double typical_rotation = median(rotations);
  const double typical_translation = median(translations);
  for (const auto& pose : result.per_pose) {
    const bool rotation_out =
        pose.rotation_deg > kOutlierPoseFactor * typical_rotation && pose.rotation_deg > kOutlierFloorDeg;
    const bool translation_out =
        pose.translation_mm > kOutlierPoseFactor * typical_translation && pose.translation_mm > kOutlierFloorMm;
    if (rotation_out || translation_out) {
      worsen(quality, Level::kMarginal,
             QObject::tr("sample %1: %2 deg, %3 mm, over %4 x the median pose: remove it from the samples and "
                         "re-solve")
                 .arg(QString::fromStdString(pose.image))
                 .arg(pose.rotation_deg, 0, 'f', 3)
                 .arg(pose.translation_mm, 0, 'f', 2)
                 .arg(kOutlierPoseFactor));
    }
  }
  return quality;
}

HandEyePage::HandEyePage(QWidget* parent) : CalibrationPage(parent) {
  setRunText(tr("Detect and solve"));
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);

  auto* inputs = new QGroupBox(tr("Samples, camera and board"), this);
  auto* form = new QGridLayout(inputs);
  samples_edit_ = addFileRow(form, 0, tr("Samples / poses"),
                             tr("samples.yml as seampilot-cli calibrate handeye --poses takes it: board, sample_count, "
                                "sample_i_image, sample_i_world_from_flange (4x4 mm), optional sample_i_image_points "
                                "and sample_i_point_ids (a partial ChArUco view). A saved "
                                "samples/samples.yml re-solves without the robot."),
                             tr("Samples (*.yml *.yaml *.xml);;All files (*)"));
  images_edit_ = new QLineEdit(inputs);
  images_edit_->setPlaceholderText(tr("optional: images for the samples in order (files or patterns, ';')"));
  images_edit_->setToolTip(
      tr("Given: the i-th image belongs to the i-th sample (a pose file with poses only). Empty: the images "
         "named in the samples file, relative to it."));
  form->addWidget(new QLabel(tr("Target images"), inputs), 1, 0);
  form->addWidget(images_edit_, 1, 1, 1, 2);
  camera_edit_ =
      addFileRow(form, 2, tr("Camera"), tr("camera file: OpenCV sample YAML (camera.yml) or ROS camera_info"),
                 tr("Camera (*.yml *.yaml);;All files (*)"));
  board_edit_ = new QLineEdit(inputs);
  board_edit_->setPlaceholderText(tr("empty: the samples file's board (e.g. chessboard:9x6:25)"));
  form->addWidget(new QLabel(tr("Board"), inputs), 3, 0);
  form->addWidget(board_edit_, 3, 1, 1, 2);
  auto* load = new QPushButton(tr("Load samples"), inputs);
  load->setObjectName(QStringLiteral("loadSamples"));
  load->setToolTip(tr("Read the samples and score the robot poses (no solve)"));
  connect(load, &QPushButton::clicked, this, [this] { loadSamples(); });
  connect(samples_edit_, &QLineEdit::editingFinished, this, [this] {
    if (!samples_edit_->text().trimmed().isEmpty()) loadSamples();
  });
  diversity_label_ = new QLabel(tr("Load the samples to see how well the robot poses constrain F_T_C"), inputs);
  diversity_label_->setObjectName(QStringLiteral("poseDiversity"));
  diversity_label_->setWordWrap(true);
  diversity_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  form->addWidget(load, 4, 0);
  form->addWidget(diversity_label_, 4, 1, 1, 2);
  form->addWidget(runRow(), 5, 0, 1, 3);
  form->setColumnStretch(1, 1);
  layout->addWidget(inputs);

  // Collect: samples taken from the robot here, scored as they come in.
  collect_box_ = new QGroupBox(tr("Collect from the robot"), this);
  collect_box_->setObjectName(QStringLiteral("collectSamples"));
  auto* collect = new QGridLayout(collect_box_);
  collect_edit_ = new QLineEdit(collect_box_);
  collect_edit_->setPlaceholderText(tr("folder the captured images and samples.yml are written to"));
  collect_edit_->setToolTip(tr("A samples.yml already in the folder is continued"));
  auto* collect_browse = new QPushButton(tr("Choose…"), collect_box_);
  connect(collect_browse, &QPushButton::clicked, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Folder for the collected samples"));
    if (!dir.isEmpty()) collect_edit_->setText(dir);
  });
  auto* capture = new QPushButton(tr("Capture sample"), collect_box_);
  capture->setObjectName(QStringLiteral("captureSample"));
  capture->setToolTip(tr("Grab a frame and the robot's flange pose now, detect the board, add the sample"));
  connect(capture, &QPushButton::clicked, this, [this] { captureSample(); });
  auto* remove = new QPushButton(tr("Remove last"), collect_box_);
  remove->setObjectName(QStringLiteral("removeLastSample"));
  connect(remove, &QPushButton::clicked, this, [this] { removeLastSample(); });
  collected_list_ = new QListWidget(collect_box_);
  collected_list_->setObjectName(QStringLiteral("collectedSamples"));
  collected_list_->setMaximumHeight(110);
  collect->addWidget(new QLabel(tr("Samples folder"), collect_box_), 0, 0);
  collect->addWidget(collect_edit_, 0, 1);
  collect->addWidget(collect_browse, 0, 2);
  collect->addWidget(capture, 1, 0);
  collect->addWidget(remove, 1, 2);
  collect->addWidget(collected_list_, 1, 1, 2, 1);
  collect->setColumnStretch(1, 1);
  layout->addWidget(collect_box_);
  updateCollectEnabled();

  auto* splitter = new QSplitter(Qt::Horizontal, this);
  auto* methods_box = new QGroupBox(tr("The five OpenCV methods and the joint refinement"), splitter);
  auto* methods_layout = new QVBoxLayout(methods_box);
  methods_ = new QTableWidget(0, 7, methods_box);
  methods_->setObjectName(QStringLiteral("handEyeMethods"));
  methods_->setHorizontalHeaderLabels({tr("method"), tr("status"), tr("reprojection px"), tr("rotation res. deg"),
                                       tr("translation res. mm"), tr("to refined deg"), tr("to refined mm")});
  methods_->verticalHeader()->hide();
  methods_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  methods_->setToolTip(
      tr("Residuals: RMS over the poses of each image's board pose against the one the solution predicts. "
         "'to refined': how far each method's F_T_C is from the refined one."));
  summary_ = new QLabel(methods_box);
  summary_->setWordWrap(true);
  summary_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  QFont bold = summary_->font();
  bold.setBold(true);
  summary_->setFont(bold);
  methods_layout->addWidget(methods_, 1);
  methods_layout->addWidget(summary_);
  chart_view_ = makeResultChart(tr("Residual per pose (refined)"), QStringLiteral("handEyeResidualChart"), splitter);
  splitter->addWidget(methods_box);
  splitter->addWidget(chart_view_);
  splitter->setSizes({700, 500});
  layout->addWidget(splitter, 1);
  layout->addWidget(resultBox());
  layout->addWidget(messageLabel());
}

void HandEyePage::setSamplesFile(const QString& file) {
  samples_edit_->setText(file);
}

void HandEyePage::setImages(const QStringList& images) {
  images_edit_->setText(images.join(QStringLiteral("; ")));
}

void HandEyePage::setCameraFile(const QString& file) {
  camera_edit_->setText(file);
}

void HandEyePage::setBoard(const QString& spec) {
  board_edit_->setText(spec);
}

const PoseDiversity* HandEyePage::diversity() const {
  return diversity_ ? &*diversity_ : nullptr;
}

QString HandEyePage::diversityText() const {
  return diversity_label_->text();
}

void HandEyePage::setSampleSources(PoseSource world_from_flange, FrameSource grab_frame) {
  pose_source_ = std::move(world_from_flange);
  frame_source_ = std::move(grab_frame);
  updateCollectEnabled();
}

void HandEyePage::setCollectFolder(const QString& dir) {
  collect_edit_->setText(dir);
}

void HandEyePage::updateCollectEnabled() {
  const bool connected = pose_source_ && frame_source_;
  collect_box_->setEnabled(connected);
  collect_box_->setToolTip(connected ? tr("Move the robot to a new pose (tilted about a different axis), then "
                                          "Capture sample; the pose diversity updates at once")
                                     : tr("Connect the robot (Jog pad) and configure a camera in the capture "
                                          "selector to collect samples here; or load a samples / pose file above"));
}

Status HandEyePage::writeCollected() {
  const fs::path file = collect_dir_ / "samples.yml";
  if (collected_.samples.empty()) {
    std::error_code error;
    fs::remove(file, error);
    return Status::ok();
  }
  return writeHandEyeSamples(file, collected_);
}

void HandEyePage::showCollected() {
  collected_list_->clear();
  std::vector<Isometry3> poses;
  int with_points = 0;
  for (std::size_t i = 0; i < collected_.samples.size(); ++i) {
    const HandEyeSample& sample = collected_.samples[i];
    poses.push_back(sample.world_from_flange);
    if (!sample.image_points.empty()) ++with_points;
    const Eigen::Vector3d t = sample.world_from_flange.translation();
    const Eigen::AngleAxisd r(sample.world_from_flange.rotation());
    collected_list_->addItem(tr("%1: %2  W_T_F (%3, %4, %5) mm, %6 deg about (%7, %8, %9)")
                                 .arg(i + 1)
                                 .arg(QString::fromStdString(sample.image))
                                 .arg(t.x(), 0, 'f', 1)
                                 .arg(t.y(), 0, 'f', 1)
                                 .arg(t.z(), 0, 'f', 1)
                                 .arg(radToDeg(r.angle()), 0, 'f', 1)
                                 .arg(r.axis().x(), 0, 'f', 2)
                                 .arg(r.axis().y(), 0, 'f', 2)
                                 .arg(r.axis().z(), 0, 'f', 2));
  }
  collected_list_->scrollToBottom();
  if (collected_.samples.empty()) {
    diversity_.reset();
    diversity_label_->setText(tr("(no samples)"));
    return;
  }
  diversity_ = assessPoseDiversity(poses);
  showDiversity(*diversity_, with_points, static_cast<int>(collected_.samples.size()));
  // The collection is the page's samples file: the solve and Save use it as a loaded one.
  samples_edit_->setText(QString::fromStdString((collect_dir_ / "samples.yml").string()));
  images_edit_->clear();
}

bool HandEyePage::captureSample() {
  if (!pose_source_ || !frame_source_) {
    report(tr("connect the robot and a camera to collect samples"), true);
    return false;
  }
  if (isBusy()) {
    report(tr("wait for the solve to end"), true);
    return false;
  }
  const QString folder = collect_edit_->text().trimmed();
  if (folder.isEmpty()) {
    report(tr("choose the folder the collected samples are written to"), true);
    return false;
  }
  const fs::path dir = fs::absolute(fs::path(folder.toStdString()));
  if (dir != collect_dir_) {
    // Another folder: a new collection, continuing the samples.yml found there.
    collected_ = {};
    collect_dir_ = dir;
    if (fs::exists(dir / "samples.yml")) {
      auto set = readHandEyeSamples(dir / "samples.yml");
      if (!set) {
        collect_dir_.clear();
        report(QString::fromStdString(set.message()), true);
        return false;
      }
      collected_ = std::move(*set);
    }
  }
  const std::string spec =
      board_edit_->text().trimmed().isEmpty() ? collected_.board : board_edit_->text().trimmed().toStdString();
  if (spec.empty()) {
    report(tr("type the board in the Board field (e.g. chessboard:9x6:25) before capturing"), true);
    return false;
  }
  auto board = parseBoardSpec(spec);
  if (!board) {
    report(tr("board: %1").arg(QString::fromStdString(board.message())), true);
    return false;
  }
  if (!collected_.samples.empty() && !collected_.board.empty() && collected_.board != board->toString()) {
    report(tr("%1 holds samples of board %2, not %3: choose another folder")
               .arg(QString::fromStdString((dir / "samples.yml").string()), QString::fromStdString(collected_.board),
                    QString::fromStdString(board->toString())),
           true);
    return false;
  }
  // The pose first, then the frame: the robot stands still while both are read.
  const std::optional<Isometry3> world_from_flange = pose_source_();
  if (!world_from_flange) {
    report(tr("no robot pose: connect the robot and wait for its pose (Jog pad)"), true);
    return false;
  }
  // A camera may take a while (opening it, a frame period): it is read on a worker thread
  // while this thread keeps serving events; a second capture meanwhile is refused.
  if (grabbing_) {
    report(tr("a capture is already running"), true);
    return false;
  }
  cv::Mat frame;
  {
    grabbing_ = true;
    const QPointer<HandEyePage> alive(this);
    QFutureWatcher<cv::Mat> watcher;
    QEventLoop loop;
    connect(&watcher, &QFutureWatcher<cv::Mat>::finished, &loop, &QEventLoop::quit);
    watcher.setFuture(QtConcurrent::run([source = frame_source_] { return source(); }));
    if (!watcher.isFinished()) loop.exec();
    if (!alive) return false;  // the dialog was closed meanwhile
    grabbing_ = false;
    frame = watcher.result();
  }
  if (frame.empty()) {
    report(tr("the camera gave no frame"), true);
    return false;
  }
  if (frame.depth() != CV_8U || (frame.channels() != 1 && frame.channels() != 3 && frame.channels() != 4)) {
    report(tr("the camera frame is not 8-bit grey, BGR or BGRA"), true);
    return false;
  }
  cv::Mat grey = frame;
  if (frame.channels() == 3) cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
  if (frame.channels() == 4) cv::cvtColor(frame, grey, cv::COLOR_BGRA2GRAY);
  auto detection = detectBoard(grey, *board);
  if (!detection) {
    report(QString::fromStdString(detection.message()), true);
    return false;
  }
  if (!detection->found) {
    report(tr("board %1 not found in the frame: sample not added (the whole board must be in view)")
               .arg(QString::fromStdString(board->toString())),
           true);
    return false;
  }
  // A partial (ChArUco) view is kept with its point ids, if it can fix the board pose.
  if (!detection->point_ids.empty() && (static_cast<int>(detection->point_ids.size()) < kMinPartialBoardPoints ||
                                        boardPointsCollinear(board->objectPointsOf(detection->point_ids)))) {
    report(tr("only %1 of the %2 board points seen, or all on one line: sample not added (at least %3 not on a "
              "line are needed)")
               .arg(detection->image_points.size())
               .arg(board->pointCount())
               .arg(kMinPartialBoardPoints),
           true);
    return false;
  }
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) {
    report(tr("%1: cannot create the folder: %2")
               .arg(QString::fromStdString(dir.string()), QString::fromStdString(error.message())),
           true);
    return false;
  }
  std::string name;
  for (std::size_t index = collected_.samples.size();; ++index) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "sample_%03zu.png", index);
    name = buffer;
    if (!fs::exists(dir / name, error)) break;
  }
  const fs::path image_file = dir / name;
  Status written = writeFileAtomically(image_file, [&](const fs::path& temporary) -> Status {
    if (!cv::imwrite(temporary.string(), frame)) return Status::error(image_file.string() + ": cannot write the image");
    return Status::ok();
  });
  if (!written) {
    report(QString::fromStdString(written.message()), true);
    return false;
  }
  collected_.board = board->toString();
  collected_.samples.push_back({name, *world_from_flange, detection->image_points, detection->point_ids});
  if (Status s = writeCollected(); !s) {
    collected_.samples.pop_back();
    fs::remove(image_file, error);
    report(QString::fromStdString(s.message()), true);
    return false;
  }
  showCollected();
  report(tr("sample %1 captured: %2 of %3 board corners, %4")
             .arg(collected_.samples.size())
             .arg(detection->image_points.size())
             .arg(board->pointCount())
             .arg(QString::fromStdString(image_file.string())),
         false);
  return true;
}

bool HandEyePage::removeLastSample() {
  if (collected_.samples.empty()) {
    report(tr("no collected sample to remove"), true);
    return false;
  }
  const HandEyeSample last = collected_.samples.back();
  collected_.samples.pop_back();
  if (Status s = writeCollected(); !s) {
    collected_.samples.push_back(last);
    report(QString::fromStdString(s.message()), true);
    return false;
  }
  std::error_code error;
  if (!last.image.empty()) fs::remove(collect_dir_ / last.image, error);
  showCollected();
  report(tr("removed %1: %2 samples left").arg(QString::fromStdString(last.image)).arg(collected_.samples.size()),
         false);
  return true;
}

bool HandEyePage::loadSamples() {
  const QString file = samples_edit_->text().trimmed();
  if (file.isEmpty()) {
    report(tr("choose the samples / pose file"), true);
    return false;
  }
  // A few hundred lines of YAML: read here, so the score shows while the samples are collected.
  auto set = readHandEyeSamples(file.toStdString());
  if (!set) {
    diversity_.reset();
    diversity_label_->setText(tr("(no samples)"));
    report(QString::fromStdString(set.message()), true);
    return false;
  }
  std::vector<Isometry3> poses;
  int with_points = 0;
  for (const auto& sample : set->samples) {
    poses.push_back(sample.world_from_flange);
    if (!sample.image_points.empty()) ++with_points;
  }
  diversity_ = assessPoseDiversity(poses);
  showDiversity(*diversity_, with_points, static_cast<int>(set->samples.size()));
  report(tr("%1: %2 samples (%3 with detections)").arg(file).arg(set->samples.size()).arg(with_points), false);
  return true;
}

void HandEyePage::showDiversity(const PoseDiversity& d, int samples_with_points, int sample_count) {
  const char* colour = d.score >= kGoodDiversity ? "#1b7f2a" : d.score >= kBadDiversity ? "#a86a00" : "#b00020";
  QString text = tr("<b style=\"color:%1\">Pose diversity %2</b> (0..1): %3 poses, largest rotation %4 deg, "
                    "axis spread %5 deg, translation range %6 mm, %7 of %8 pairs degenerate")
                     .arg(QString::fromLatin1(colour))
                     .arg(d.score, 0, 'f', 2)
                     .arg(d.pose_count)
                     .arg(d.max_rotation_deg, 0, 'f', 1)
                     .arg(d.axis_spread_deg, 0, 'f', 1)
                     .arg(d.translation_range_mm, 0, 'f', 0)
                     .arg(d.degenerate_pairs)
                     .arg(d.pair_count);
  if (sample_count >= 0) text += tr("; %1 of %2 samples with detections").arg(samples_with_points).arg(sample_count);
  for (const auto& warning : d.warnings) {
    text += QStringLiteral("<br><span style=\"color:#a86a00\">⚠ ") + QString::fromStdString(warning).toHtmlEscaped() +
            QStringLiteral("</span>");
  }
  diversity_label_->setText(text);
}

CalibrationPage::Job HandEyePage::prepare() {
  const QString samples_file = samples_edit_->text().trimmed();
  const QString camera_file = camera_edit_->text().trimmed();
  const QStringList images = splitFileList(images_edit_->text());
  const QString board_text = board_edit_->text().trimmed();
  if (samples_file.isEmpty()) {
    report(tr("choose the samples / pose file"), true);
    return {};
  }
  if (camera_file.isEmpty()) {
    report(tr("choose the camera file (the hand-eye solve needs the camera's intrinsics)"), true);
    return {};
  }
  if (!board_text.isEmpty()) {
    if (auto board = parseBoardSpec(board_text.toStdString()); !board) {
      report(tr("board: %1").arg(QString::fromStdString(board.message())), true);
      return {};
    }
  }
  report(tr("reading the samples and detecting the board…"), false);
  return [samples_file, camera_file, images, board_text](PageJob& job) -> PageOutcomePtr {
    auto outcome = std::make_shared<HandEyeOutcome>();
    auto set = readHandEyeSamples(samples_file.toStdString());
    if (!set) {
      outcome->error = QString::fromStdString(set.message());
      return outcome;
    }
    QString error;
    const QStringList image_files = expandImagePatterns(images, QObject::tr("target images"), error);
    if (!error.isEmpty()) {
      outcome->error = error;
      return outcome;
    }
    if (!image_files.isEmpty() && image_files.size() != static_cast<int>(set->samples.size())) {
      outcome->error = QObject::tr("%1 target images for the %2 samples of %3: one image per sample, in order")
                           .arg(image_files.size())
                           .arg(set->samples.size())
                           .arg(samples_file);
      return outcome;
    }
    auto camera = readCameraFile(camera_file.toStdString());
    if (!camera) {
      outcome->error = QString::fromStdString(camera.message());
      return outcome;
    }
    const std::string spec = board_text.isEmpty() ? set->board : board_text.toStdString();
    if (spec.empty()) {
      outcome->error =
          QObject::tr("%1 does not name the board (key 'board'): type it in the Board field").arg(samples_file);
      return outcome;
    }
    auto board = parseBoardSpec(spec);
    if (!board) {
      outcome->error = QObject::tr("%1: board: %2").arg(samples_file, QString::fromStdString(board.message()));
      return outcome;
    }
    const fs::path source_dir = fs::absolute(fs::path(samples_file.toStdString())).parent_path();
    const int count = static_cast<int>(set->samples.size());
    job.setProgressRange(0, count + 1);
    outcome->samples.board = board->toString();
    for (int i = 0; i < count; ++i) {
      if (job.cancelled()) {
        outcome->cancelled = true;
        return outcome;
      }
      HandEyeSample sample = set->samples[static_cast<std::size_t>(i)];
      if (!image_files.isEmpty()) {
        sample.image = image_files[i].toStdString();
        sample.image_points.clear();  // images given: detect in them
        sample.point_ids.clear();
      }
      if (!sample.image.empty()) {
        const fs::path path = fs::path(sample.image).is_absolute() ? fs::path(sample.image) : source_dir / sample.image;
        sample.image = path.string();
        if (sample.image_points.empty()) {
          const auto image_file = readImageFile(path, cv::IMREAD_GRAYSCALE);
          if (!image_file) {
            outcome->error = QObject::tr("%1 (sample %2 of %3)")
                                 .arg(QString::fromStdString(image_file.message()))
                                 .arg(i)
                                 .arg(samples_file);
            return outcome;
          }
          auto detection = detectBoard(*image_file, *board);
          if (!detection) {
            outcome->error = QString::fromStdString(path.string() + ": " + detection.message());
            return outcome;
          }
          if (detection->found) {
            sample.image_points = detection->image_points;
            sample.point_ids = detection->point_ids;  // a partial ChArUco view
          }
        }
      }
      outcome->samples.samples.push_back(std::move(sample));
      job.setProgress(i + 1);
    }
    auto result = calibrateHandEye(*camera, *board, outcome->samples.samples);
    if (!result) {
      outcome->error = QString::fromStdString(result.message());
      return outcome;
    }
    outcome->result = std::move(*result);
    job.setProgress(count + 1);
    return outcome;
  };
}

bool HandEyePage::accept(PageOutcomePtr outcome) {
  auto* hand_eye = dynamic_cast<HandEyeOutcome*>(outcome.get());
  if (!hand_eye || !hand_eye->error.isEmpty() || !hand_eye->result) {
    result_.reset();
    showResult();
    report(outcome->error.isEmpty() ? tr("no result") : outcome->error, true);
    return false;
  }
  result_ = std::move(hand_eye->result);
  solved_samples_ = std::move(hand_eye->samples);
  diversity_ = result_->diversity;
  int with_points = 0;
  for (const auto& sample : solved_samples_.samples) with_points += sample.image_points.empty() ? 0 : 1;
  showDiversity(*diversity_, with_points, static_cast<int>(solved_samples_.samples.size()));
  showResult();
  report(tr("solved on %1 poses (best OpenCV method: %2)")
             .arg(result_->per_pose.size())
             .arg(QString::fromStdString(result_->best_method)),
         false);
  return true;
}

void HandEyePage::showResult() {
  methods_->setRowCount(0);
  if (!result_) {
    summary_->clear();
    clearVerdict();
    updateChart();
    return;
  }
  std::vector<const HandEyeEstimate*> rows;
  for (const auto& method : result_->methods) rows.push_back(&method);
  rows.push_back(&result_->refined);
  methods_->setRowCount(static_cast<int>(rows.size()));
  for (int r = 0; r < static_cast<int>(rows.size()); ++r) {
    const HandEyeEstimate& e = *rows[static_cast<std::size_t>(r)];
    const bool refined = r + 1 == static_cast<int>(rows.size());
    const bool best = e.method == result_->best_method;
    QString status = e.ok ? (best ? tr("ok, best of five") : tr("ok")) : QString::fromStdString(e.failure);
    methods_->setItem(r, 0, cell(QString::fromStdString(e.method), refined));
    methods_->setItem(r, 1, cell(status, refined));
    if (e.ok) {
      const auto [rotation, translation] = difference(e.flange_from_camera, result_->refined.flange_from_camera);
      methods_->setItem(r, 2, cell(number(e.reprojection_rms_px, 4), refined));
      methods_->setItem(r, 3, cell(number(e.rotation_residual_deg, 4), refined));
      methods_->setItem(r, 4, cell(number(e.translation_residual_mm, 3), refined));
      methods_->setItem(r, 5, cell(number(rotation, 4), refined));
      methods_->setItem(r, 6, cell(number(translation, 3), refined));
    }
  }
  const Isometry3& x = result_->refined.flange_from_camera;
  const Eigen::AngleAxisd rotation(x.rotation());
  summary_->setText(tr("F_T_C: translation (%1, %2, %3) mm ± %4 mm, rotation %5 deg about (%6, %7, %8) ± %9 deg "
                       "(1 sigma); reprojection %10 px")
                        .arg(x.translation().x(), 0, 'f', 2)
                        .arg(x.translation().y(), 0, 'f', 2)
                        .arg(x.translation().z(), 0, 'f', 2)
                        .arg(result_->translation_sigma_mm, 0, 'f', 3)
                        .arg(radToDeg(rotation.angle()), 0, 'f', 3)
                        .arg(rotation.axis().x(), 0, 'f', 3)
                        .arg(rotation.axis().y(), 0, 'f', 3)
                        .arg(rotation.axis().z(), 0, 'f', 3)
                        .arg(result_->rotation_sigma_deg, 0, 'f', 4)
                        .arg(result_->refined.reprojection_rms_px, 0, 'f', 3));
  showVerdict(judgeHandEye(*result_));
  setReportText(QString::fromStdString(handEyeReportText(*result_)));
  updateChart();
}

void HandEyePage::updateChart() {
  QChart* chart = chart_view_->chart();
  clearChart(chart);
  if (!result_ || result_->per_pose.empty()) return;
  auto* translation = new QBarSet(tr("translation mm"));
  translation->setColor(QColor(60, 110, 190));
  auto* rotation = new QLineSeries();
  rotation->setName(tr("rotation deg"));
  rotation->setPointsVisible(true);
  rotation->setColor(QColor(200, 80, 30));
  QStringList categories;
  double most_mm = 0.0, most_deg = 0.0;
  for (std::size_t i = 0; i < result_->per_pose.size(); ++i) {
    const auto& pose = result_->per_pose[i];
    *translation << pose.translation_mm;
    rotation->append(static_cast<double>(i), pose.rotation_deg);
    categories << QString::number(i + 1);
    most_mm = std::max(most_mm, pose.translation_mm);
    most_deg = std::max(most_deg, pose.rotation_deg);
  }
  auto* bars = new QBarSeries();
  bars->append(translation);
  chart->addSeries(bars);
  chart->addSeries(rotation);
  auto* x_axis = new QBarCategoryAxis();
  x_axis->append(categories);
  x_axis->setTitleText(tr("pose (sample order)"));
  auto* mm_axis = new QValueAxis();
  mm_axis->setRange(0.0, most_mm * 1.15 + 1e-6);
  mm_axis->setTitleText(tr("translation mm"));
  mm_axis->setLabelFormat(QStringLiteral("%.3f"));
  auto* deg_axis = new QValueAxis();
  deg_axis->setRange(0.0, most_deg * 1.15 + 1e-6);
  deg_axis->setTitleText(tr("rotation deg"));
  deg_axis->setLabelFormat(QStringLiteral("%.4f"));
  chart->addAxis(x_axis, Qt::AlignBottom);
  chart->addAxis(mm_axis, Qt::AlignLeft);
  chart->addAxis(deg_axis, Qt::AlignRight);
  bars->attachAxis(x_axis);
  bars->attachAxis(mm_axis);
  rotation->attachAxis(x_axis);
  rotation->attachAxis(deg_axis);
  chart->setTitle(tr("Residual per pose: each image's board pose against the predicted one"));
}

bool HandEyePage::save(const QString& dir) {
  const HandEyeSampleSet samples = solved_samples_;
  return saveInto(
      dir,
      [this, samples](const fs::path& out) -> Status {
        // As seampilot-cli calibrate handeye: the images are copied next to samples.yml, which
        // keeps the detections, so the folder re-solves without the robot.
        const fs::path samples_dir = out / "samples";
        std::error_code error;
        fs::create_directories(samples_dir, error);
        if (error) return Status::error(samples_dir.string() + ": cannot create the folder: " + error.message());
        HandEyeSampleSet saved{samples.board, {}};
        for (HandEyeSample sample : samples.samples) {
          if (!sample.image.empty()) {
            const fs::path image(sample.image);
            if (fs::exists(image, error)) {
              const fs::path copy = samples_dir / image.filename();
              if (fs::absolute(copy, error) != fs::absolute(image, error)) {
                Status copied = writeFileAtomically(copy, [&](const fs::path& temporary) -> Status {
                  std::error_code copy_error;
                  fs::copy_file(image, temporary, fs::copy_options::overwrite_existing, copy_error);
                  if (copy_error)
                    return Status::error(copy.string() + ": cannot copy the image: " + copy_error.message());
                  return Status::ok();
                });
                if (!copied) return copied;
              }
              sample.image = image.filename().string();
            }
          }
          saved.samples.push_back(std::move(sample));
        }
        if (Status s = writeHandEyeSamples(samples_dir / "samples.yml", saved); !s) return s;
        if (Status s = writeHandEye(out / "handeye.yml", result_->refined.flange_from_camera); !s) return s;
        if (Status s = writeTextFileAtomically(out / "report.json", handEyeReportJson(*result_)); !s) return s;
        return writeTextFileAtomically(out / "report.txt", handEyeReportText(*result_));
      },
      QStringLiteral("handeye.yml, report.json, report.txt, samples/samples.yml"));
}

}  // namespace seampilot::gui
