#include "seampilot/gui/system_panel.h"

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFont>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPlainTextEdit>
#include <QPushButton>
#include <QSpinBox>
#include <QStackedWidget>
#include <QVBoxLayout>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <opencv2/core.hpp>

#include "seampilot/core/euler.h"
#include "seampilot/core/rig_io.h"

namespace seampilot::gui {
namespace {

std::filesystem::path toPath(const QString& path) {
  return std::filesystem::path(path.toStdString());
}

QString matrixText(const Isometry3& pose) {
  QString text;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) text += QString::number(pose(r, c), 'f', c == 3 ? 3 : 6).rightJustified(11);
    text += QLatin1Char('\n');
  }
  return text.trimmed();
}

QString cameraText(const char* name, const PinholeCamera& camera) {
  QString text = QString::fromLatin1("%1: %2 x %3 px, fx %4 fy %5 cx %6 cy %7 skew %8\n  distortion")
                     .arg(QString::fromLatin1(name))
                     .arg(camera.width)
                     .arg(camera.height)
                     .arg(camera.fx, 0, 'f', 3)
                     .arg(camera.fy, 0, 'f', 3)
                     .arg(camera.cx, 0, 'f', 3)
                     .arg(camera.cy, 0, 'f', 3)
                     .arg(camera.skew, 0, 'g', 4);
  for (double k : camera.distortion) text += QLatin1Char(' ') + QString::number(k, 'g', 5);
  return text + QLatin1Char('\n');
}

double maxAbsDifference(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || b.empty() || a.size() != b.size()) return std::numeric_limits<double>::infinity();
  cv::Mat a64, b64;
  a.convertTo(a64, CV_64F);
  b.convertTo(b64, CV_64F);
  return cv::norm(a64, b64, cv::NORM_INF);
}

}  // namespace

// ---- PoseEditor ----

PoseEditor::PoseEditor(const QString& name, QWidget* parent) : QWidget(parent) {
  auto* layout = new QGridLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  const char* labels[6] = {"x", "y", "z", "yaw", "pitch", "roll"};
  for (int i = 0; i < 6; ++i) {
    auto* field = new QDoubleSpinBox(this);
    field->setDecimals(4);
    field->setRange(i < 3 ? -1e5 : -180.0, i < 3 ? 1e5 : 180.0);
    field->setSuffix(i < 3 ? tr(" mm") : tr(" °"));
    field->setKeyboardTracking(false);
    field->setToolTip(i < 3 ? tr("%1: translation %2 in mm").arg(name, QString::fromLatin1(labels[i]))
                            : tr("%1: %2 in degrees (seed 000: R = Rz(roll) Ry(pitch) Rx(yaw))")
                                  .arg(name, QString::fromLatin1(labels[i])));
    fields_[static_cast<std::size_t>(i)] = field;
    layout->addWidget(new QLabel(QString::fromLatin1(labels[i]), this), i / 3 * 2, i % 3);
    layout->addWidget(field, i / 3 * 2 + 1, i % 3);
    connect(field, &QDoubleSpinBox::valueChanged, this, [this] { onEdited(); });
  }
  matrix_ = new QLabel(this);
  matrix_->setFont(QFont(QStringLiteral("monospace")));
  matrix_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  matrix_->setToolTip(tr("%1 as a matrix (rotation | translation mm)").arg(name));
  layout->addWidget(matrix_, 4, 0, 1, 3);
  setPose(std::nullopt);
}

void PoseEditor::setPose(const std::optional<Isometry3>& pose) {
  pose_ = pose;
  updating_ = true;
  const Isometry3 shown = pose.value_or(Isometry3::Identity());
  const SeedEuler angles = seedEulerFromRotation(shown.linear());
  const double values[6] = {shown.translation().x(), shown.translation().y(), shown.translation().z(),
                            radToDeg(angles.yaw),    radToDeg(angles.pitch),  radToDeg(angles.roll)};
  for (int i = 0; i < 6; ++i) fields_[static_cast<std::size_t>(i)]->setValue(values[i]);
  matrix_->setText(pose ? matrixText(*pose) : tr("(not loaded)"));
  updating_ = false;
}

void PoseEditor::onEdited() {
  if (updating_) return;
  SeedEuler angles;
  angles.yaw = degToRad(fields_[3]->value());
  angles.pitch = degToRad(fields_[4]->value());
  angles.roll = degToRad(fields_[5]->value());
  const Isometry3 pose = makeIsometry(rotationFromSeedEuler(angles),
                                      Eigen::Vector3d(fields_[0]->value(), fields_[1]->value(), fields_[2]->value()));
  pose_ = pose;
  matrix_->setText(matrixText(pose));
  Q_EMIT editedByUser(pose);
}

// ---- SystemPanel ----

SystemPanel::SystemPanel(QWidget* parent) : QWidget(parent) {
  buildUi();
  revalidate();
}

void SystemPanel::buildUi() {
  auto* layout = new QVBoxLayout(this);

  // Camera model.
  auto* camera_box = new QGroupBox(tr("Camera / PSVS"), this);
  auto* camera_layout = new QVBoxLayout(camera_box);
  auto* camera_buttons = new QHBoxLayout();
  rig_label_ = new QLabel(camera_box);
  rig_label_->setWordWrap(true);
  auto* load_rig = new QPushButton(tr("Load…"), camera_box);
  load_rig->setToolTip(tr("Load psvs.yml, or a stereo rig (intrinsics.yml + extrinsics.yml)"));
  auto* save_rig = new QPushButton(tr("Save…"), camera_box);
  save_rig->setToolTip(tr("Save the camera model (psvs.yml, or a folder for a stereo rig)"));
  save_rig->setObjectName(QStringLiteral("saveRig"));
  camera_buttons->addWidget(rig_label_, 1);
  camera_buttons->addWidget(load_rig);
  camera_buttons->addWidget(save_rig);
  camera_layout->addLayout(camera_buttons);
  rig_pages_ = new QStackedWidget(camera_box);
  rig_pages_->addWidget(new QLabel(tr("No camera model loaded."), rig_pages_));
  auto* psvs_page = new QWidget(rig_pages_);
  auto* psvs_form = new QFormLayout(psvs_page);
  psvs_width_ = new QSpinBox(psvs_page);
  psvs_height_ = new QSpinBox(psvs_page);
  for (QSpinBox* box : {psvs_width_, psvs_height_}) {
    box->setRange(1, 100000);
    box->setSuffix(tr(" px"));
    box->setKeyboardTracking(false);
  }
  psvs_width_->setToolTip(tr("Width of the complex image"));
  psvs_height_->setToolTip(tr("Height of the complex image"));
  psvs_form->addRow(tr("image width"), psvs_width_);
  psvs_form->addRow(tr("image height"), psvs_height_);
  const char* names[8] = {"a_u", "a_v", "u_l0", "u_r0", "v_0", "b", "l", "m"};
  const char* tips[8] = {"scale factor along u (px)",
                         "scale factor along v (px)",
                         "left view's principal point column (px)",
                         "right view's principal point column (px)",
                         "principal point row shared by both views (px)",
                         "baseline (mm)",
                         "beam-splitter refraction term l (mm)",
                         "beam-splitter refraction term m (mm)"};
  for (int i = 0; i < 8; ++i) {
    auto* field = new QDoubleSpinBox(psvs_page);
    field->setDecimals(4);
    field->setRange(-1e6, 1e6);
    field->setSuffix(i < 5 ? tr(" px") : tr(" mm"));
    field->setKeyboardTracking(false);
    field->setToolTip(tr("PSVS %1 (seed 000 eqs. 7-9)").arg(tr(tips[i])));
    psvs_fields_[static_cast<std::size_t>(i)] = field;
    psvs_form->addRow(QString::fromLatin1(names[i]), field);
    connect(field, &QDoubleSpinBox::valueChanged, this, [this] { onPsvsEdited(); });
  }
  connect(psvs_width_, &QSpinBox::valueChanged, this, [this] { onPsvsEdited(); });
  connect(psvs_height_, &QSpinBox::valueChanged, this, [this] { onPsvsEdited(); });
  rig_pages_->addWidget(psvs_page);
  stereo_text_ = new QPlainTextEdit(rig_pages_);
  stereo_text_->setReadOnly(true);
  stereo_text_->setFont(QFont(QStringLiteral("monospace")));
  stereo_text_->setToolTip(tr("The two-camera rig as read (OpenCV stereo_calib conventions: x_right = R x_left + T)"));
  rig_pages_->addWidget(stereo_text_);
  camera_layout->addWidget(rig_pages_);
  layout->addWidget(camera_box);

  // Hand-eye and flange.
  auto pose_box = [this, layout](const QString& title, const QString& tip, PoseEditor*& editor,
                                 const std::function<void()>& load, const std::function<void()>& save) {
    auto* box = new QGroupBox(title, this);
    box->setToolTip(tip);
    auto* box_layout = new QVBoxLayout(box);
    auto* buttons = new QHBoxLayout();
    auto* load_button = new QPushButton(tr("Load…"), box);
    load_button->setToolTip(tr("Load %1 from a YAML file").arg(title));
    auto* save_button = new QPushButton(tr("Save…"), box);
    save_button->setToolTip(tr("Save %1 to a YAML file").arg(title));
    buttons->addStretch(1);
    buttons->addWidget(load_button);
    buttons->addWidget(save_button);
    box_layout->addLayout(buttons);
    editor = new PoseEditor(title, box);
    box_layout->addWidget(editor);
    connect(load_button, &QPushButton::clicked, this, load);
    connect(save_button, &QPushButton::clicked, this, save);
    layout->addWidget(box);
  };
  pose_box(
      tr("Hand-eye F_T_C"), tr("flange_from_camera: x_flange = F_T_C x_camera"), hand_eye_editor_,
      [this] {
        const QString file = askOpen(tr("Load hand-eye"), tr("YAML (*.yml *.yaml)"));
        if (!file.isEmpty()) loadHandEye(file);
      },
      [this] {
        const QString file = askSave(tr("Save hand-eye"), tr("YAML (*.yml *.yaml)"));
        if (!file.isEmpty()) saveHandEye(file);
      });
  pose_box(
      tr("Flange W_T_F"), tr("world_from_flange: the robot's flange pose when the images were taken"), flange_editor_,
      [this] {
        const QString file = askOpen(tr("Load flange pose"), tr("YAML (*.yml *.yaml)"));
        if (!file.isEmpty()) loadFlange(file);
      },
      [this] {
        const QString file = askSave(tr("Save flange pose"), tr("YAML (*.yml *.yaml)"));
        if (!file.isEmpty()) saveFlange(file);
      });
  connect(hand_eye_editor_, &PoseEditor::editedByUser, this, [this](const Isometry3& pose) {
    flange_from_camera_ = pose;
    revalidate();
    Q_EMIT rigChanged();
  });
  connect(flange_editor_, &PoseEditor::editedByUser, this, [this](const Isometry3& pose) {
    world_from_flange_ = pose;
    revalidate();
    Q_EMIT rigChanged();
  });

  message_label_ = new QLabel(this);
  message_label_->setWordWrap(true);
  message_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  layout->addWidget(message_label_);
  problem_list_ = new QListWidget(this);
  problem_list_->setToolTip(tr("Problems found in the loaded camera model, hand-eye and flange pose"));
  problem_list_->setMaximumHeight(110);
  layout->addWidget(problem_list_);
  layout->addStretch(1);

  connect(load_rig, &QPushButton::clicked, this, [this] {
    const QString file =
        askOpen(tr("Load camera model"), tr("Rig files (psvs.yml intrinsics.yml extrinsics.yml *.yml *.yaml)"));
    if (!file.isEmpty()) loadRig(file);
  });
  connect(save_rig, &QPushButton::clicked, this, [this] {
    QString target;
    if (kind_ == RigKind::kStereo) {
      target = QFileDialog::getExistingDirectory(this, tr("Save stereo rig into folder"));
    } else {
      target = askSave(tr("Save PSVS parameters"), tr("YAML (*.yml *.yaml)"));
    }
    if (!target.isEmpty()) saveRig(target);
  });
}

QString SystemPanel::askOpen(const QString& title, const QString& filter) {
  return QFileDialog::getOpenFileName(this, title, QString(), filter);
}

QString SystemPanel::askSave(const QString& title, const QString& filter) {
  return QFileDialog::getSaveFileName(this, title, QString(), filter);
}

bool SystemPanel::loadRig(const QString& path) {
  const QFileInfo info(path);
  const QString name = info.fileName();
  const bool stereo = info.isDir()
                          ? !QFileInfo::exists(info.filePath() + QStringLiteral("/psvs.yml"))
                          : (name == QStringLiteral("intrinsics.yml") || name == QStringLiteral("extrinsics.yml"));
  if (stereo) {
    const QString dir = info.isDir() ? info.filePath() : info.path();
    auto rig = readStereoRig(toPath(dir));
    if (!rig) {
      report(QString::fromStdString(rig.message()), true);
      return false;
    }
    setStereoRig(*rig);
    rig_path_ = dir;
  } else {
    const QString file = info.isDir() ? info.filePath() + QStringLiteral("/psvs.yml") : path;
    auto parameters = readPsvsRig(toPath(file));
    if (!parameters) {
      report(QString::fromStdString(parameters.message()), true);
      return false;
    }
    setPsvs(*parameters);
    rig_path_ = file;
  }
  report(tr("Loaded %1").arg(rig_path_), false);
  return true;
}

bool SystemPanel::saveRig(const QString& path) {
  Status written = Status::error("no camera model to save");
  if (kind_ == RigKind::kPsvs) written = writePsvsRig(toPath(path), *psvs_);
  if (kind_ == RigKind::kStereo) written = writeStereoRig(toPath(path), *stereo_);
  if (!written) {
    report(QString::fromStdString(written.message()), true);
    return false;
  }
  rig_path_ = path;
  report(tr("Saved %1").arg(path), false);
  return true;
}

bool SystemPanel::loadHandEye(const QString& file) {
  auto pose = readHandEye(toPath(file));
  if (!pose) {
    report(QString::fromStdString(pose.message()), true);
    return false;
  }
  hand_eye_path_ = file;
  setFlangeFromCamera(*pose);
  report(tr("Loaded %1").arg(file), false);
  return true;
}

bool SystemPanel::saveHandEye(const QString& file) {
  const Status written = flange_from_camera_ ? writeHandEye(toPath(file), *flange_from_camera_)
                                             : Status::error("no hand-eye F_T_C to save");
  if (!written) {
    report(QString::fromStdString(written.message()), true);
    return false;
  }
  hand_eye_path_ = file;
  report(tr("Saved %1").arg(file), false);
  return true;
}

bool SystemPanel::loadFlange(const QString& file) {
  auto pose = readFlangePose(toPath(file));
  if (!pose) {
    report(QString::fromStdString(pose.message()), true);
    return false;
  }
  flange_path_ = file;
  setWorldFromFlange(*pose);
  report(tr("Loaded %1").arg(file), false);
  return true;
}

bool SystemPanel::saveFlange(const QString& file) {
  const Status written = world_from_flange_ ? writeFlangePose(toPath(file), *world_from_flange_)
                                            : Status::error("no flange pose W_T_F to save");
  if (!written) {
    report(QString::fromStdString(written.message()), true);
    return false;
  }
  flange_path_ = file;
  report(tr("Saved %1").arg(file), false);
  return true;
}

void SystemPanel::setPsvs(const PsvsParameters& parameters) {
  kind_ = RigKind::kPsvs;
  psvs_ = parameters;
  stereo_.reset();
  showPsvs();
  revalidate();
  Q_EMIT rigChanged();
}

void SystemPanel::setStereoRig(const StereoRig& rig) {
  kind_ = RigKind::kStereo;
  stereo_ = rig;
  psvs_.reset();
  showStereo();
  revalidate();
  Q_EMIT rigChanged();
}

void SystemPanel::setFlangeFromCamera(const Isometry3& flange_from_camera) {
  flange_from_camera_ = flange_from_camera;
  hand_eye_editor_->setPose(flange_from_camera);
  revalidate();
  Q_EMIT rigChanged();
}

void SystemPanel::setWorldFromFlange(const Isometry3& world_from_flange) {
  world_from_flange_ = world_from_flange;
  flange_editor_->setPose(world_from_flange);
  revalidate();
  Q_EMIT rigChanged();
}

void SystemPanel::showPsvs() {
  updating_ = true;
  const PsvsParameters& p = *psvs_;
  psvs_width_->setValue(p.image_width);
  psvs_height_->setValue(p.image_height);
  const double values[8] = {p.a_u, p.a_v, p.u_l0, p.u_r0, p.v_0, p.b, p.l, p.m};
  for (int i = 0; i < 8; ++i) psvs_fields_[static_cast<std::size_t>(i)]->setValue(values[i]);
  rig_pages_->setCurrentIndex(1);
  rig_label_->setText(tr("PSVS (one camera, mirrors)"));
  updating_ = false;
}

void SystemPanel::showStereo() {
  const StereoRig& rig = *stereo_;
  QString text = cameraText("left (M1 D1)", rig.left) + cameraText("right (M2 D2)", rig.right);
  text += tr("right_from_left (R | T mm), baseline %1 mm:\n").arg(rig.baseline(), 0, 'f', 3);
  text += matrixText(rig.right_from_left);
  text += rig.rectification ? tr("\nrectification R1 R2 P1 P2 Q: stored") : tr("\nrectification: not stored");
  stereo_text_->setPlainText(text);
  rig_pages_->setCurrentIndex(2);
  rig_label_->setText(tr("Two-camera rig"));
}

void SystemPanel::onPsvsEdited() {
  if (updating_ || !psvs_) return;
  // Only the field the user changed is taken, so the others keep their full precision.
  PsvsParameters& p = *psvs_;
  auto take = [](double& member, const QDoubleSpinBox* field) {
    if (std::abs(field->value() - member) > 0.5 * std::pow(10.0, -field->decimals())) member = field->value();
  };
  double* members[8] = {&p.a_u, &p.a_v, &p.u_l0, &p.u_r0, &p.v_0, &p.b, &p.l, &p.m};
  for (int i = 0; i < 8; ++i) take(*members[i], psvs_fields_[static_cast<std::size_t>(i)]);
  p.image_width = psvs_width_->value();
  p.image_height = psvs_height_->value();
  revalidate();
  Q_EMIT rigChanged();
}

void SystemPanel::revalidate() {
  problems_.clear();
  switch (kind_) {
    case RigKind::kNone:
      problems_ << tr("no camera model loaded");
      break;
    case RigKind::kPsvs: {
      const PsvsParameters& p = *psvs_;
      if (Status valid = p.validate(); !valid) {
        problems_ << tr("PSVS: %1").arg(QString::fromStdString(valid.message()));
        break;
      }
      const std::pair<const char*, double> columns[2] = {{"u_l0", p.u_l0}, {"u_r0", p.u_r0}};
      for (const auto& [name, value] : columns) {
        if (value < 0 || value >= p.image_width) {
          problems_ << tr("PSVS: %1 = %2 px lies outside the %3 px wide image")
                           .arg(QString::fromLatin1(name))
                           .arg(value)
                           .arg(p.image_width);
        }
      }
      if (p.v_0 < 0 || p.v_0 >= p.image_height) {
        problems_ << tr("PSVS: v_0 = %1 px lies outside the %2 px high image").arg(p.v_0).arg(p.image_height);
      }
      if (std::abs(p.a_u - p.a_v) > 0.2 * std::max(p.a_u, p.a_v)) {
        problems_ << tr("PSVS: a_u %1 and a_v %2 differ by more than 20 % (pixel aspect?)").arg(p.a_u).arg(p.a_v);
      }
      break;
    }
    case RigKind::kStereo: {
      const StereoRig& rig = *stereo_;
      if (Status valid = rig.validate(); !valid) {
        problems_ << tr("stereo rig: %1").arg(QString::fromStdString(valid.message()));
        break;
      }
      const bool size_known = rig.left.width > 0 && rig.left.height > 0;
      if (!size_known) problems_ << tr("stereo rig: image size not stored (taken from the images)");
      if (rig.rectification && size_known) {
        const StereoRectification fresh = rig.computeRectification();
        const double drift = std::max(maxAbsDifference(fresh.R1, rig.rectification->R1),
                                      maxAbsDifference(fresh.R2, rig.rectification->R2));
        if (drift > 1e-4) {
          problems_ << tr("stereo rig: stored R1/R2 differ from those of R, T by %1 (stale rectification?)")
                           .arg(drift, 0, 'g', 3);
        }
      }
      break;
    }
  }
  if (flange_from_camera_ && !isRotation(flange_from_camera_->linear(), 1e-6)) {
    problems_ << tr("hand-eye F_T_C: rotation is not orthonormal");
  }
  if (world_from_flange_ && !isRotation(world_from_flange_->linear(), 1e-6)) {
    problems_ << tr("flange W_T_F: rotation is not orthonormal");
  }
  if (!flange_from_camera_ && !world_from_flange_) {
    problems_ << tr("no hand-eye F_T_C and no flange W_T_F: paths stay in the camera frame");
  } else if (!flange_from_camera_) {
    problems_ << tr("flange W_T_F without hand-eye F_T_C: paths stay in the camera frame");
  } else if (!world_from_flange_) {
    problems_ << tr("hand-eye F_T_C without flange W_T_F: paths stay in the camera frame");
  }
  problem_list_->clear();
  problem_list_->addItems(problems_);
  if (problems_.isEmpty()) problem_list_->addItem(tr("no problems found"));
}

void SystemPanel::report(const QString& message, bool failed) {
  last_message_ = message;
  last_failed_ = failed;
  message_label_->setText(failed ? tr("<b>Error:</b> %1").arg(message.toHtmlEscaped()) : message.toHtmlEscaped());
  message_label_->setStyleSheet(failed ? QStringLiteral("color: #b00020;") : QString());
}

}  // namespace seampilot::gui
