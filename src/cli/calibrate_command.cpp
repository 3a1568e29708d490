// `seampilot-cli calibrate intrinsics|stereo|handeye|dlt|psvs` (docs/calibration.md): each
// writes its calibration files, report.json and report.txt into --out.
#include <glob.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "commands.h"
#include "seampilot/core/atomic_file.h"
#include "seampilot/core/calibration.h"
#include "seampilot/core/dlt_rig.h"
#include "seampilot/core/hand_eye.h"
#include "seampilot/core/image_file.h"
#include "seampilot/core/psvs_calibration.h"
#include "seampilot/core/rig_io.h"
#include "seampilot/core/yaml_io.h"

namespace seampilot::cli {
namespace {

namespace fs = std::filesystem;

// Shell-style patterns (and plain file names) to a sorted list of files; a pattern that
// matches nothing is an error naming it.
Result<std::vector<std::string>> expandPatterns(const std::vector<std::string>& patterns, const std::string& option) {
  std::vector<std::string> files;
  for (const auto& pattern : patterns) {
    glob_t matches{};
    const int code = ::glob(pattern.c_str(), 0, nullptr, &matches);
    std::vector<std::string> found;
    if (code == 0) {
      for (size_t i = 0; i < matches.gl_pathc; ++i) found.emplace_back(matches.gl_pathv[i]);
    }
    globfree(&matches);
    if (found.empty()) return Status::error(option + " '" + pattern + "' matches no file");
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

Result<cv::Mat> readGrey(const std::string& file) {
  return readImageFile(file, cv::IMREAD_GRAYSCALE);
}

Result<BoardDetection> detectIn(const std::string& file, const BoardSpec& board) {
  auto image = readGrey(file);
  if (!image) return image.status();
  auto detection = detectBoard(*image, board);
  if (!detection) return Status::error(file + ": " + detection.message());
  return detection;
}

BoardSpec boardOrUsage(const std::string& text) {
  auto board = parseBoardSpec(text);
  if (!board) throw UsageError("--board: " + board.message());
  return *board;
}

Status makeFolder(const fs::path& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) return Status::error(dir.string() + ": cannot create the folder: " + error.message());
  return Status::ok();
}

// ---- intrinsics ----

struct IntrinsicsArguments {
  std::vector<std::string> images;
  std::string board;
  std::string out;
  std::vector<std::string> drop;
  bool rational = false;
};

Status runIntrinsics(const IntrinsicsArguments& a, std::ostream& out) {
  const BoardSpec board = boardOrUsage(a.board);
  auto files = expandPatterns(a.images, "--images");
  if (!files) return files.status();
  std::vector<CalibrationView> views;
  for (const auto& file : *files) {
    auto detection = detectIn(file, board);
    if (!detection) return detection.status();
    views.push_back({fs::path(file).filename().string(), *detection});
  }
  IntrinsicsOptions options;
  if (a.rational) options.flags |= cv::CALIB_RATIONAL_MODEL;
  auto calibration = recalibrateWithout(board, views, a.drop, options);
  if (!calibration) return calibration.status();
  if (Status status = makeFolder(a.out); !status) return status;
  const fs::path dir(a.out);
  if (Status s = writeOpenCvCameraFile(dir / "camera.yml", *calibration); !s) return s;
  if (Status s = writeRosCameraInfo(dir / "camera_info.yaml", calibration->camera, "camera"); !s) return s;
  if (Status s = writeTextFileAtomically(dir / "report.json", intrinsicsReportJson(*calibration)); !s) return s;
  const std::string text = intrinsicsReportText(*calibration);
  if (Status s = writeTextFileAtomically(dir / "report.txt", text); !s) return s;
  out << text << "wrote " << (dir / "camera.yml").string() << ", camera_info.yaml, report.json, report.txt\n";
  return Status::ok();
}

// ---- stereo ----

struct StereoArguments {
  std::vector<std::string> left, right;
  std::string board;
  std::string out;
  bool fix_intrinsics = false;
};

Status runStereo(const StereoArguments& a, std::ostream& out) {
  const BoardSpec board = boardOrUsage(a.board);
  auto left = expandPatterns(a.left, "--left");
  if (!left) return left.status();
  auto right = expandPatterns(a.right, "--right");
  if (!right) return right.status();
  if (left->size() != right->size()) {
    return Status::error("--left gives " + std::to_string(left->size()) + " images but --right " +
                         std::to_string(right->size()) +
                         ": pairs are formed in sorted order, so the counts must match");
  }
  std::vector<StereoView> views;
  for (size_t i = 0; i < left->size(); ++i) {
    auto l = detectIn((*left)[i], board);
    if (!l) return l.status();
    auto r = detectIn((*right)[i], board);
    if (!r) return r.status();
    views.push_back(
        {fs::path((*left)[i]).filename().string() + " | " + fs::path((*right)[i]).filename().string(), *l, *r});
  }
  StereoOptions options;
  options.refine_intrinsics = !a.fix_intrinsics;
  auto calibration = calibrateStereo(board, views, options);
  if (!calibration) return calibration.status();
  if (Status s = writeStereoCalibration(a.out, *calibration); !s) return s;
  out << stereoReportText(*calibration) << "wrote " << (fs::path(a.out) / "intrinsics.yml").string()
      << ", extrinsics.yml, left.yml, right.yml, report.json, report.txt\n";
  return Status::ok();
}

// ---- hand-eye ----

struct HandEyeArguments {
  bool diversity_only = false;
  std::string poses;
  std::string camera;
  std::string board;
  std::string out;
};

Status runHandEye(const HandEyeArguments& a, std::ostream& out) {
  auto set = readHandEyeSamples(a.poses);
  if (!set) return set.status();
  if (a.diversity_only) {
    // While collecting: how well the robot poses so far constrain F_T_C, before any solve.
    std::vector<Isometry3> poses;
    for (const auto& s : set->samples) poses.push_back(s.world_from_flange);
    const PoseDiversity d = assessPoseDiversity(poses);
    out << "pose diversity " << d.score << " (" << d.pose_count << " poses, largest rotation " << d.max_rotation_deg
        << " deg, axis spread " << d.axis_spread_deg << " deg, " << d.degenerate_pairs << " degenerate pairs)\n";
    for (const auto& w : d.warnings) out << "warning: " << w << "\n";
    return Status::ok();
  }
  if (a.camera.empty()) throw UsageError("--camera is required (except with --diversity-only)");
  if (a.out.empty()) throw UsageError("--out is required (except with --diversity-only)");
  auto camera = readCameraFile(a.camera);
  if (!camera) return camera.status();
  std::string board_text = a.board.empty() ? set->board : a.board;
  if (board_text.empty()) throw UsageError("--board is needed: " + a.poses + " does not name the board");
  const BoardSpec board = boardOrUsage(board_text);
  const fs::path source_dir = fs::path(a.poses).parent_path();
  const fs::path out_dir(a.out);
  const fs::path samples_dir = out_dir / "samples";
  if (Status s = makeFolder(samples_dir); !s) return s;
  // Detect where the file has no detection; keep a copy of every image next to the samples.
  HandEyeSampleSet saved{board.toString(), {}};
  for (auto sample : set->samples) {
    if (!sample.image.empty()) {
      const fs::path image_path =
          fs::path(sample.image).is_absolute() ? fs::path(sample.image) : source_dir / sample.image;
      if (sample.image_points.empty()) {
        auto detection = detectIn(image_path.string(), board);
        if (!detection) return detection.status();
        if (detection->found) {
          sample.image_points = detection->image_points;
          sample.point_ids = detection->point_ids;  // a partial ChArUco view
        }
      }
      std::error_code error;
      if (fs::exists(image_path, error)) {
        const fs::path copy = samples_dir / image_path.filename();
        if (fs::absolute(copy, error) != fs::absolute(image_path, error)) {
          Status copied = writeFileAtomically(copy, [&](const fs::path& temporary) -> Status {
            std::error_code copy_error;
            fs::copy_file(image_path, temporary, fs::copy_options::overwrite_existing, copy_error);
            if (copy_error) return Status::error(copy.string() + ": cannot copy the image: " + copy_error.message());
            return Status::ok();
          });
          if (!copied) return copied;
        }
        sample.image = image_path.filename().string();
      }
    }
    saved.samples.push_back(sample);
  }
  if (Status s = writeHandEyeSamples(samples_dir / "samples.yml", saved); !s) return s;
  auto result = calibrateHandEye(*camera, board, saved.samples);
  if (!result) return result.status();
  if (Status s = writeHandEye(out_dir / "handeye.yml", result->refined.flange_from_camera); !s) return s;
  if (Status s = writeTextFileAtomically(out_dir / "report.json", handEyeReportJson(*result)); !s) return s;
  const std::string text = handEyeReportText(*result);
  if (Status s = writeTextFileAtomically(out_dir / "report.txt", text); !s) return s;
  out << text << "wrote " << (out_dir / "handeye.yml").string()
      << ", report.json, report.txt and samples/ (re-solve: --poses " << (samples_dir / "samples.yml").string()
      << ")\n";
  return Status::ok();
}

// ---- DLT rig ----

struct DltArguments {
  std::string rig;
  std::string left, right;
  double radius_px = 5.0;
  bool dark = false;
  double match_px = 10.0;
  std::string out;
};

Status runDlt(const DltArguments& a, std::ostream& out) {
  auto layout = readDltRigLayout(a.rig);
  if (!layout) return layout.status();
  if (layout->left_guess_px.empty() || layout->right_guess_px.empty()) {
    return Status::error(a.rig + ": left_guess_px and right_guess_px are needed to number the detected targets");
  }
  LogTargetOptions options;
  options.target_radius_px = a.radius_px;
  options.bright_targets = !a.dark;
  std::vector<std::optional<Eigen::Vector2d>> pixels[2];
  for (int c = 0; c < 2; ++c) {
    const std::string& file = c == 0 ? a.left : a.right;
    auto image = readGrey(file);
    if (!image) return image.status();
    auto detections = detectLogTargets(*image, options);
    if (!detections) return Status::error(file + ": " + detections.message());
    pixels[c] = matchTargets(*detections, c == 0 ? layout->left_guess_px : layout->right_guess_px, a.match_px);
  }
  auto calibration = calibrateDltRig(*layout, pixels[0], pixels[1]);
  if (!calibration) return calibration.status();
  const fs::path dir(a.out);
  if (Status s = makeFolder(dir); !s) return s;
  Status written = writeYamlFile(dir / "dlt.yml", [&](cv::FileStorage& fs) -> Status {
    fs << "P_left" << toCvMat(calibration->left.projection) << "P_right" << toCvMat(calibration->right.projection);
    fs << "rms_left_px" << calibration->left.rms_reprojection_px << "rms_right_px"
       << calibration->right.rms_reprojection_px;
    return Status::ok();
  });
  if (!written) return written;
  if (Status s = writeTextFileAtomically(dir / "report.json", dltReportJson(*calibration)); !s) return s;
  const std::string text = dltReportText(*calibration);
  if (Status s = writeTextFileAtomically(dir / "report.txt", text); !s) return s;
  if (Status s = writeDltAccuracyPlot(dir / "accuracy.png", *calibration); !s) return s;
  out << text << "wrote " << (dir / "dlt.yml").string() << ", report.json, report.txt, accuracy.png\n";
  return Status::ok();
}

// ---- PSVS ----

struct PsvsArguments {
  std::vector<std::string> left, right;
  std::vector<double> distances;
  std::string board;
  std::string out;
};

Status runPsvs(const PsvsArguments& a, std::ostream& out) {
  const BoardSpec board = boardOrUsage(a.board);
  auto left = expandPatterns(a.left, "--left-view");
  if (!left) return left.status();
  auto right = expandPatterns(a.right, "--right-view");
  if (!right) return right.status();
  if (left->size() != right->size())
    return Status::error("--left-view gives " + std::to_string(left->size()) + " images but --right-view " +
                         std::to_string(right->size()) + ": one of each per board pose");
  if (a.distances.size() != left->size())
    return Status::error("--distances gives " + std::to_string(a.distances.size()) + " values for " +
                         std::to_string(left->size()) + " board poses");
  std::vector<PsvsBoardPose> poses;
  for (size_t i = 0; i < left->size(); ++i) {
    auto l = detectIn((*left)[i], board);
    if (!l) return l.status();
    auto r = detectIn((*right)[i], board);
    if (!r) return r.status();
    poses.push_back({fs::path((*left)[i]).filename().string(), *l, *r, a.distances[i]});
  }
  auto calibration = calibratePsvs(board, poses);
  if (!calibration) return calibration.status();
  const fs::path dir(a.out);
  if (Status s = makeFolder(dir); !s) return s;
  if (Status s = writePsvsRig(dir / "psvs.yml", calibration->parameters); !s) return s;
  if (Status s = writeTextFileAtomically(dir / "report.json", psvsReportJson(*calibration)); !s) return s;
  const std::string text = psvsReportText(*calibration);
  if (Status s = writeTextFileAtomically(dir / "report.txt", text); !s) return s;
  out << text << "wrote " << (dir / "psvs.yml").string() << ", report.json, report.txt\n";
  return Status::ok();
}

constexpr const char* kBoardHelp =
    "board: chessboard:COLSxROWS:SQUARE_MM (inner corners), circles:COLSxROWS:SPACING_MM, "
    "acircles:COLSxROWS:SPACING_MM, charuco:COLSxROWS:SQUARE_MM[:MARKER_MM[:DICT]] (inner corners; marker "
    "0.75 of the square and the smallest DICT_4X4_* by default)";

}  // namespace

void addCalibrateCommand(CLI::App& app, Action& action) {
  auto* calibrate = app.add_subcommand(
      "calibrate",
      "Calibrate a camera, a two-camera rig, a PSVS, the hand-eye F_T_C or the DLT target rig; each writes its "
      "files plus report.json and report.txt into --out. See docs/calibration.md.");
  calibrate->require_subcommand(1);

  auto intrinsics = std::make_shared<IntrinsicsArguments>();
  auto* c1 =
      calibrate->add_subcommand("intrinsics", "one camera (Zhang): camera.yml (OpenCV sample), camera_info.yaml (ROS)");
  c1->add_option("--images", intrinsics->images, "image files or shell patterns ('cal/*.png'; quote them)")
      ->required()
      ->expected(1, -1);
  c1->add_option("--board", intrinsics->board, kBoardHelp)->required();
  c1->add_option("--out", intrinsics->out, "output folder")->required();
  c1->add_option("--drop", intrinsics->drop, "view file names to leave out (recalibrate without them)")
      ->expected(1, -1);
  c1->add_flag("--rational", intrinsics->rational, "rational distortion model (k1..k6)");
  c1->callback(
      [&action, intrinsics] { action = [intrinsics](std::ostream& out) { return runIntrinsics(*intrinsics, out); }; });

  auto stereo = std::make_shared<StereoArguments>();
  auto* c2 = calibrate->add_subcommand("stereo",
                                       "two cameras: intrinsics.yml, extrinsics.yml (with rectification), left.yml, "
                                       "right.yml; pairs without the board in both images are listed and skipped");
  c2->add_option("--left", stereo->left, "left images (files or patterns), paired with --right in sorted order")
      ->required()
      ->expected(1, -1);
  c2->add_option("--right", stereo->right, "right images (files or patterns)")->required()->expected(1, -1);
  c2->add_option("--board", stereo->board, kBoardHelp)->required();
  c2->add_option("--out", stereo->out, "output folder")->required();
  c2->add_flag("--fix-intrinsics", stereo->fix_intrinsics, "keep the mono intrinsics (CALIB_FIX_INTRINSIC)");
  c2->callback([&action, stereo] { action = [stereo](std::ostream& out) { return runStereo(*stereo, out); }; });

  auto handeye = std::make_shared<HandEyeArguments>();
  auto* c3 = calibrate->add_subcommand(
      "handeye",
      "eye in hand F_T_C: the five OpenCV methods and a joint refinement; handeye.yml, samples/ (images, poses, "
      "detections: give samples/samples.yml as --poses to re-solve without the robot)");
  c3->add_option("--poses", handeye->poses,
                 "samples file: sample_count, sample_i_image, sample_i_world_from_flange (4x4 mm), optional "
                 "sample_i_image_points")
      ->required();
  c3->add_option("--camera", handeye->camera, "camera file (OpenCV sample YAML or ROS camera_info)");
  c3->add_option("--board", handeye->board, std::string(kBoardHelp) + " (default: the samples file's)");
  c3->add_option("--out", handeye->out, "output folder");
  c3->add_flag("--diversity-only", handeye->diversity_only,
               "only score the robot poses of --poses (while collecting) and print the warnings");
  c3->callback([&action, handeye] { action = [handeye](std::ostream& out) { return runHandEye(*handeye, out); }; });

  auto dlt = std::make_shared<DltArguments>();
  auto* c4 = calibrate->add_subcommand(
      "dlt", "DLT target rig (seed 001): dlt.yml (P_left, P_right), accuracy.png (3D error against distance)");
  c4->add_option("--rig", dlt->rig, "rig layout YAML (targets, target_diameters_mm, left/right_guess_px)")->required();
  c4->add_option("--left", dlt->left, "left image")->required();
  c4->add_option("--right", dlt->right, "right image")->required();
  c4->add_option("--target-radius", dlt->radius_px, "target radius in the images, px")->capture_default_str();
  c4->add_flag("--dark-targets", dlt->dark, "dark targets on a bright ground");
  c4->add_option("--match-distance", dlt->match_px, "max distance from a guess to its detection, px")
      ->capture_default_str();
  c4->add_option("--out", dlt->out, "output folder")->required();
  c4->callback([&action, dlt] { action = [dlt](std::ostream& out) { return runDlt(*dlt, out); }; });

  auto psvs = std::make_shared<PsvsArguments>();
  auto* c5 = calibrate->add_subcommand(
      "psvs",
      "PSVS a_u a_v u_l0 u_r0 v_0 b l m: per board pose one image with the left path covered (--right-view) and "
      "one with the right path covered (--left-view), and the board's distance from the camera; psvs.yml");
  c5->add_option("--left-view", psvs->left, "images of the left virtual view (files or patterns, sorted)")
      ->required()
      ->expected(1, -1);
  c5->add_option("--right-view", psvs->right, "images of the right virtual view, same poses")
      ->required()
      ->expected(1, -1);
  c5->add_option("--distances", psvs->distances,
                 "per pose: depth of the board's first corner in the real camera frame, mm")
      ->required()
      ->delimiter(',')
      ->expected(1, -1);
  c5->add_option("--board", psvs->board, kBoardHelp)->required();
  c5->add_option("--out", psvs->out, "output folder")->required();
  c5->callback([&action, psvs] { action = [psvs](std::ostream& out) { return runPsvs(*psvs, out); }; });
}

}  // namespace seampilot::cli
