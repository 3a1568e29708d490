// The system panel (seed 000 Fig. 5): the camera model (PSVS parameters or a two-camera
// rig), the hand-eye F_T_C and the flange pose W_T_F, each loadable and saveable through
// the core's rig_io readers and writers (atomic writes). Whatever is loaded is validated
// and the problems are listed in the panel. A file that fails to load leaves the previous
// values untouched and shows the reader's message (it names the file and the key).
//
// The PSVS parameters and both poses are editable (poses as x y z mm and seed 000 yaw
// pitch roll degrees); a loaded pose keeps its exact matrix until the user edits it.
#pragma once

#include <QString>
#include <QStringList>
#include <QWidget>
#include <array>
#include <optional>

#include "seampilot/core/psvs.h"
#include "seampilot/core/stereo_rig.h"
#include "seampilot/core/transform.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QListWidget;
class QPlainTextEdit;
class QSpinBox;
class QStackedWidget;

namespace seampilot::gui {

// x y z (mm) yaw pitch roll (deg, R = Rz(roll) Ry(pitch) Rx(yaw)) editors for one pose.
class PoseEditor : public QWidget {
  Q_OBJECT

 public:
  explicit PoseEditor(const QString& name, QWidget* parent = nullptr);
  void setPose(const std::optional<seampilot::Isometry3>& pose);
  [[nodiscard]] const std::optional<seampilot::Isometry3>& pose() const { return pose_; }

 Q_SIGNALS:
  void editedByUser(const seampilot::Isometry3& pose);

 private:
  void onEdited();
  std::array<QDoubleSpinBox*, 6> fields_{};
  QLabel* matrix_ = nullptr;
  std::optional<seampilot::Isometry3> pose_;
  bool updating_ = false;
};

class SystemPanel : public QWidget {
  Q_OBJECT

 public:
  enum class RigKind { kNone, kPsvs, kStereo };

  explicit SystemPanel(QWidget* parent = nullptr);

  // Loading: a psvs.yml file; a stereo rig as its folder or either of its files
  // (intrinsics.yml / extrinsics.yml). False (values unchanged, message shown) on failure.
  bool loadRig(const QString& path);
  bool saveRig(const QString& path);  // psvs.yml for PSVS, a folder for a stereo rig
  bool loadHandEye(const QString& file);
  bool saveHandEye(const QString& file);
  bool loadFlange(const QString& file);
  bool saveFlange(const QString& file);

  void setPsvs(const seampilot::PsvsParameters& parameters);
  void setStereoRig(const seampilot::StereoRig& rig);
  void setFlangeFromCamera(const seampilot::Isometry3& flange_from_camera);
  void setWorldFromFlange(const seampilot::Isometry3& world_from_flange);  // e.g. from RobotPanel::poseChanged

  [[nodiscard]] RigKind rigKind() const { return kind_; }
  [[nodiscard]] const std::optional<seampilot::PsvsParameters>& psvs() const { return psvs_; }
  [[nodiscard]] const std::optional<seampilot::StereoRig>& stereoRig() const { return stereo_; }
  [[nodiscard]] const std::optional<seampilot::Isometry3>& flangeFromCamera() const { return flange_from_camera_; }
  [[nodiscard]] const std::optional<seampilot::Isometry3>& worldFromFlange() const { return world_from_flange_; }
  [[nodiscard]] const QString& rigPath() const { return rig_path_; }
  [[nodiscard]] const QString& handEyePath() const { return hand_eye_path_; }
  [[nodiscard]] const QString& flangePath() const { return flange_path_; }

  // The current problems (validation of what is loaded; empty when all is well) and the
  // last load/save message (an error names the file and the key).
  [[nodiscard]] QStringList problems() const { return problems_; }
  [[nodiscard]] const QString& lastMessage() const { return last_message_; }
  [[nodiscard]] bool lastOperationFailed() const { return last_failed_; }

 Q_SIGNALS:
  // The camera model, the hand-eye or the flange pose changed (loaded, set or edited).
  void rigChanged();

 private:
  void buildUi();
  void showPsvs();
  void showStereo();
  void onPsvsEdited();
  void revalidate();
  void report(const QString& message, bool failed);
  QString askOpen(const QString& title, const QString& filter);
  QString askSave(const QString& title, const QString& filter);

  RigKind kind_ = RigKind::kNone;
  std::optional<seampilot::PsvsParameters> psvs_;
  std::optional<seampilot::StereoRig> stereo_;
  std::optional<seampilot::Isometry3> flange_from_camera_;
  std::optional<seampilot::Isometry3> world_from_flange_;
  QString rig_path_, hand_eye_path_, flange_path_;
  QStringList problems_;
  QString last_message_;
  bool last_failed_ = false;
  bool updating_ = false;

  QLabel* rig_label_ = nullptr;
  QStackedWidget* rig_pages_ = nullptr;
  std::array<QDoubleSpinBox*, 8> psvs_fields_{};  // a_u a_v u_l0 u_r0 v_0 b l m
  QSpinBox* psvs_width_ = nullptr;
  QSpinBox* psvs_height_ = nullptr;
  QPlainTextEdit* stereo_text_ = nullptr;
  PoseEditor* hand_eye_editor_ = nullptr;
  PoseEditor* flange_editor_ = nullptr;
  QLabel* message_label_ = nullptr;
  QListWidget* problem_list_ = nullptr;
};

}  // namespace seampilot::gui
